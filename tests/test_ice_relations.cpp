// The published sea-ice relations (datasets/ice_relations.h), their combination
// (datasets/ice_targets.h), the synthetic pairs file and the `icedem ice` command. Every expected
// value is computed by hand in the comment above it, from the formula as the paper prints it.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "datasets/errors.h"
#include "datasets/ice_relations.h"
#include "datasets/ice_targets.h"
#include "datasets/synthetic_pairs.h"
#include "tests/cli.h"

namespace {

using datasets::BrineFormula;
using datasets::IceType;
using datasets::RangeError;
using datasets::RangePolicy;

// Relative tolerance: the hand values below carry 6 to 7 significant digits.
constexpr double kRel = 1e-6;

// Expects a RangeError whose message names the variable, the value and the range.
template <class F>
void expect_refusal(F f, const std::string& variable, const std::string& value,
                    const std::string& range, bool overridable) {
  try {
    f();
    ADD_FAILURE() << "no RangeError for " << variable << " = " << value;
  } catch (const RangeError& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.variable, variable);
    EXPECT_NE(m.find(variable + " = " + value), std::string::npos) << m;
    EXPECT_NE(m.find(range), std::string::npos) << m;
    EXPECT_EQ(e.overridable, overridable) << m;
  }
}

// ---- Frankenstein & Garner (1967): nu_b = S (49.185 / |T| + 0.532) --------------------------

TEST(FrankensteinGarner, HandValues) {
  // T = -5 C, S = 4 ppt: 49.185 / 5 = 9.837; + 0.532 = 10.369; x 4 = 41.476 ppt.
  EXPECT_NEAR(datasets::brine_volume_frankenstein_garner_ppt(-5.0, 4.0), 41.476, 41.476 * kRel);
  // T = -10 C, S = 5 ppt: 4.9185 + 0.532 = 5.4505; x 5 = 27.2525 ppt.
  EXPECT_NEAR(datasets::brine_volume_frankenstein_garner_ppt(-10.0, 5.0), 27.2525, 27.2525 * kRel);
  // Both ends of the range are inside it: T = -22.9 and T = -0.5 C.
  EXPECT_NO_THROW(datasets::brine_volume_frankenstein_garner_ppt(-22.9, 4.0));
  EXPECT_NO_THROW(datasets::brine_volume_frankenstein_garner_ppt(-0.5, 4.0));
  // Fresh ice has no brine.
  EXPECT_EQ(datasets::brine_volume_frankenstein_garner_ppt(-5.0, 0.0), 0.0);
}

TEST(FrankensteinGarner, RefusesOutsideItsRangeUnlessExtrapolating) {
  expect_refusal([] { datasets::brine_volume_frankenstein_garner_ppt(-25.0, 4.0); },
                 "temperature_C", "-25", "-22.9 <= temperature_C <= -0.5", true);
  expect_refusal([] { datasets::brine_volume_frankenstein_garner_ppt(-0.4, 4.0); }, "temperature_C",
                 "-0.4", "-22.9 <= temperature_C <= -0.5", true);
  // Extrapolated: T = -25 C, S = 4: 49.185 / 25 = 1.9674; + 0.532 = 2.4994; x 4 = 9.9976 ppt,
  // and the extrapolation is recorded.
  std::vector<std::string> notes;
  const double nu =
      datasets::brine_volume_frankenstein_garner_ppt(-25.0, 4.0, RangePolicy{true, &notes});
  EXPECT_NEAR(nu, 9.9976, 9.9976 * kRel);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("temperature_C = -25"), std::string::npos) << notes[0];
}

TEST(FrankensteinGarner, RefusesThePhysicalDomainEvenWhenExtrapolating) {
  const RangePolicy anyway{true, nullptr};
  expect_refusal([&] { datasets::brine_volume_frankenstein_garner_ppt(0.0, 4.0, anyway); },
                 "temperature_C", "0", "temperature_C < 0", false);
  expect_refusal([&] { datasets::brine_volume_frankenstein_garner_ppt(-5.0, -1.0, anyway); },
                 "salinity_ppt", "-1", "salinity_ppt >= 0", false);
  // T = -0.5 C, S = 12: 12 (98.37 + 0.532) = 1186.8 ppt > 1000: melted, not a brine volume.
  expect_refusal([&] { datasets::brine_volume_frankenstein_garner_ppt(-0.5, 12.0, anyway); },
                 "brine_volume_ppt", "1186.82", "0 <= brine_volume_ppt <= 1000", false);
}

// ---- Cox & Weeks (1983), Lepparanta & Manninen (1988) -----------------------------------------
// nu_b = (1 - nu_a) rho_i S / (F1 - rho_i S F2), rho_i = 0.917 - 1.403e-4 T.

TEST(CoxWeeks, HandValueBetweenMinus22_9AndMinus2) {
  // T = -5, S = 4, Cox & Weeks coefficients:
  //   F1 = -4.732 + 112.25 - 15.9925 + 1.3425 = 92.868
  //   F2 = 0.08903 + 0.08815 - 0.013325 + 0.001100125 = 0.164955125
  //   rho_i = 0.9177015; rho_i S = 3.670806; rho_i S F2 = 0.6055183
  //   nu_b = 3.670806 / (92.868 - 0.6055183) = 0.03978655 -> 39.78655 ppt.
  EXPECT_NEAR(datasets::brine_volume_cox_weeks_ppt(-5.0, 4.0), 39.78655, 39.78655 * kRel);
}

TEST(CoxWeeks, HandValueAboveMinus2UsesLepparantaManninen) {
  // T = -1.5, S = 2, Lepparanta & Manninen coefficients:
  //   F1 = -0.041221 + 27.6105 + 1.314045 - 0.7240725 = 28.1592515
  //   F2 = 0.090312 + 0.0241665 + 0.00027654750 - 0.00045910125 = 0.11429594625
  //   rho_i = 0.91721045; rho_i S = 1.8344209; rho_i S F2 = 0.2096669
  //   nu_b = 1.8344209 / (28.1592515 - 0.2096669) = 0.06563321 -> 65.63321 ppt.
  EXPECT_NEAR(datasets::brine_volume_cox_weeks_ppt(-1.5, 2.0), 65.63321, 65.63321 * kRel);
}

TEST(CoxWeeks, HandValueBelowMinus22_9UsesTheColdCoefficients) {
  // T = -25, S = 4:
  //   F1 = 9899 - 32725 + 34543.75 - 11187.5 = 530.25
  //   F2 = 8.547 - 27.225 + 28.2375 - 9.0921875 = 0.4673125
  //   rho_i = 0.9205075; rho_i S = 3.68203; rho_i S F2 = 1.7206586
  //   nu_b = 3.68203 / (530.25 - 1.7206586) = 0.006966557 -> 6.966557 ppt.
  EXPECT_NEAR(datasets::brine_volume_cox_weeks_ppt(-25.0, 4.0), 6.966557, 6.966557 * kRel);
}

TEST(CoxWeeks, AirVolumeScalesTheBrineVolume) {
  // 20 ppt of air: 39.78655 x (1 - 0.020) = 38.99082 ppt.
  EXPECT_NEAR(datasets::brine_volume_cox_weeks_ppt(-5.0, 4.0, 20.0), 38.99082, 38.99082 * kRel);
}

TEST(CoxWeeks, RefusalsAndExtrapolation) {
  expect_refusal([] { datasets::brine_volume_cox_weeks_ppt(-35.0, 4.0); }, "temperature_C", "-35",
                 "-30 <= temperature_C < 0", true);
  EXPECT_NO_THROW(datasets::brine_volume_cox_weeks_ppt(-35.0, 4.0, 0.0, RangePolicy{true}));
  // Just below 0 C the warm F1 changes sign: melted ice, refused whatever the flag.
  expect_refusal([] { datasets::brine_volume_cox_weeks_ppt(-0.001, 4.0, 0.0, RangePolicy{true}); },
                 "brine_volume_ppt", "inf", "0 <= brine_volume_ppt <= 1000", false);
}

TEST(BrineVolume, FormulasAgreeWhereTheyOverlap) {
  // At -2 C the auto choice switches from Frankenstein & Garner (100.498 ppt at S = 4) to
  // Lepparanta & Manninen (99.31 ppt); at -5 C Cox & Weeks gives 39.79 against 41.48.
  const double fg = datasets::brine_volume_frankenstein_garner_ppt(-2.0, 4.0);
  const double lm = datasets::brine_volume_cox_weeks_ppt(-2.0, 4.0);
  const double lm_above = datasets::brine_volume_cox_weeks_ppt(-1.999, 4.0);
  EXPECT_NEAR(fg, 100.498, 100.498 * kRel);
  EXPECT_NEAR(lm / fg, 1.0, 0.02);
  EXPECT_NEAR(lm_above / fg, 1.0, 0.02);
}

TEST(BrineVolume, AutoPicksByTemperatureAndSaysWhich) {
  const datasets::BrineVolume cold = datasets::brine_volume(-25.0, 4.0);
  EXPECT_EQ(cold.formula, BrineFormula::CoxWeeks);
  EXPECT_EQ(cold.id, "cox-weeks-1983");
  EXPECT_NEAR(cold.ppt, 6.966557, 6.966557 * kRel);

  const datasets::BrineVolume mid = datasets::brine_volume(-5.0, 4.0);
  EXPECT_EQ(mid.formula, BrineFormula::FrankensteinGarner);
  EXPECT_EQ(mid.id, "frankenstein-garner-1967");
  EXPECT_EQ(mid.source, "Frankenstein & Garner (1967)");
  EXPECT_NEAR(mid.ppt, 41.476, 41.476 * kRel);
  EXPECT_FALSE(mid.reason.empty());

  const datasets::BrineVolume boundary = datasets::brine_volume(-2.0, 4.0);
  EXPECT_EQ(boundary.formula, BrineFormula::FrankensteinGarner);

  const datasets::BrineVolume warm = datasets::brine_volume(-1.5, 2.0);
  EXPECT_EQ(warm.formula, BrineFormula::CoxWeeks);
  EXPECT_EQ(warm.id, "lepparanta-manninen-1988");
  EXPECT_NE(warm.source.find("Lepparanta & Manninen (1988)"), std::string::npos);
  EXPECT_NEAR(warm.ppt, 65.63321, 65.63321 * kRel);

  // Explicit choice overrides the temperature rule.
  const datasets::BrineVolume forced = datasets::brine_volume(-5.0, 4.0, BrineFormula::CoxWeeks);
  EXPECT_EQ(forced.id, "cox-weeks-1983");
  EXPECT_NEAR(forced.ppt, 39.78655, 39.78655 * kRel);

  expect_refusal([] { datasets::brine_volume(-35.0, 4.0); }, "temperature_C", "-35",
                 "-30 <= temperature_C < 0", true);
}

TEST(BrineVolume, NamesRoundTrip) {
  for (BrineFormula f :
       {BrineFormula::Auto, BrineFormula::FrankensteinGarner, BrineFormula::CoxWeeks}) {
    EXPECT_EQ(datasets::parse_brine_formula(datasets::to_string(f)), f);
  }
  EXPECT_THROW(datasets::parse_brine_formula("cox"), std::invalid_argument);
}

// ---- Timco & O'Brien (1994): sigma_f = 1.76 exp(-5.88 sqrt(nu_b / 1000)) ----------------------

TEST(TimcoOBrien, HandValues) {
  // nu_b = 0: 1.76 MPa.
  EXPECT_DOUBLE_EQ(datasets::flexural_strength_timco_obrien_MPa(0.0), 1.76);
  // nu_b = 100 ppt: sqrt(0.1) = 0.3162278; x 5.88 = 1.859419; exp(-) = 0.1557631;
  // x 1.76 = 0.2741430 MPa.
  EXPECT_NEAR(datasets::flexural_strength_timco_obrien_MPa(100.0), 0.2741430, 0.2741430 * kRel);
  // nu_b = 41.476 ppt: sqrt(0.041476) = 0.2036566; x 5.88 = 1.197501; exp(-) = 0.3019479;
  // x 1.76 = 0.5314284 MPa.
  EXPECT_NEAR(datasets::flexural_strength_timco_obrien_MPa(41.476), 0.5314284, 0.5314284 * kRel);
}

TEST(TimcoOBrien, Refusals) {
  expect_refusal([] { datasets::flexural_strength_timco_obrien_MPa(350.0); }, "brine_volume_ppt",
                 "350", "0 <= brine_volume_ppt <= 300", true);
  EXPECT_NO_THROW(datasets::flexural_strength_timco_obrien_MPa(350.0, RangePolicy{true}));
  expect_refusal([] { datasets::flexural_strength_timco_obrien_MPa(-1.0, RangePolicy{true}); },
                 "brine_volume_ppt", "-1", "0 <= brine_volume_ppt <= 1000", false);
}

// ---- Timco & Frederking (1990): sigma_c = A eps^0.22 (1 - sqrt(nu_T / B)) -----------------------

TEST(TimcoFrederking, HandValuesForEachIceType) {
  // eps = 1e-3: eps^0.22 = 10^-0.66 = 0.2187762; nu_T = 100 ppt.
  // granular (49, 280): 49 x 0.2187762 = 10.72003; 1 - sqrt(100/280) = 1 - 0.5976143 =
  //   0.4023857; sigma_c = 4.313587 MPa.
  EXPECT_NEAR(datasets::compressive_strength_timco_frederking_MPa(1e-3, 100.0, IceType::Granular),
              4.313587, 4.313587 * kRel);
  // horizontal columnar (37, 270): 37 x 0.2187762 = 8.094718; 1 - sqrt(100/270) = 0.3914194;
  //   sigma_c = 3.168430 MPa.
  EXPECT_NEAR(
      datasets::compressive_strength_timco_frederking_MPa(1e-3, 100.0, IceType::HorizontalColumnar),
      3.168430, 3.168430 * kRel);
  // vertical columnar (160, 200): 160 x 0.2187762 = 35.00419; 1 - sqrt(0.5) = 0.2928932;
  //   sigma_c = 10.25249 MPa.
  EXPECT_NEAR(
      datasets::compressive_strength_timco_frederking_MPa(1e-3, 100.0, IceType::VerticalColumnar),
      10.25249, 10.25249 * kRel);
  // eps = 1e-5, granular, nu_T = 50: 10^-1.1 = 0.07943282; x 49 = 3.892208;
  //   1 - sqrt(50/280) = 0.5774229; sigma_c = 2.247450 MPa.
  EXPECT_NEAR(datasets::compressive_strength_timco_frederking_MPa(1e-5, 50.0, IceType::Granular),
              2.247450, 2.247450 * kRel);
}

TEST(TimcoFrederking, Coefficients) {
  EXPECT_EQ(datasets::timco_frederking_coefficients(IceType::Granular).A, 49.0);
  EXPECT_EQ(datasets::timco_frederking_coefficients(IceType::Granular).B_ppt, 280.0);
  EXPECT_EQ(datasets::timco_frederking_coefficients(IceType::HorizontalColumnar).A, 37.0);
  EXPECT_EQ(datasets::timco_frederking_coefficients(IceType::HorizontalColumnar).B_ppt, 270.0);
  EXPECT_EQ(datasets::timco_frederking_coefficients(IceType::VerticalColumnar).A, 160.0);
  EXPECT_EQ(datasets::timco_frederking_coefficients(IceType::VerticalColumnar).B_ppt, 200.0);
}

TEST(TimcoFrederking, StrainRateRangeAndExtrapolation) {
  const auto at = [](double rate, RangePolicy p = {}) {
    return datasets::compressive_strength_timco_frederking_MPa(rate, 100.0, IceType::Granular, p);
  };
  EXPECT_NO_THROW(at(1e-7));
  EXPECT_NO_THROW(at(1e-3));
  expect_refusal([&] { at(1e-2); }, "strain_rate_1_s", "0.01", "1e-07 <= strain_rate_1_s <= 0.001",
                 true);
  expect_refusal([&] { at(1e-8); }, "strain_rate_1_s", "1e-08", "1e-07 <= strain_rate_1_s <= 0.001",
                 true);
  // Extrapolated to 1e-2: 10^-0.44 = 0.3630781; x 49 = 17.79083; x 0.4023857 = 7.158773 MPa.
  EXPECT_NEAR(at(1e-2, RangePolicy{true}), 7.158773, 7.158773 * kRel);
  expect_refusal([&] { at(0.0, RangePolicy{true}); }, "strain_rate_1_s", "0", "strain_rate_1_s > 0",
                 false);
}

TEST(TimcoFrederking, PorosityAtOrBeyondBIsRefusedAlways) {
  const RangePolicy anyway{true, nullptr};
  expect_refusal(
      [&] {
        datasets::compressive_strength_timco_frederking_MPa(1e-3, 200.0, IceType::VerticalColumnar,
                                                            anyway);
      },
      "total_porosity_ppt", "200", "0 <= total_porosity_ppt < 200", false);
  EXPECT_NO_THROW(
      datasets::compressive_strength_timco_frederking_MPa(1e-3, 199.0, IceType::VerticalColumnar));
}

TEST(IceType, NamesRoundTrip) {
  for (IceType t : {IceType::Granular, IceType::HorizontalColumnar, IceType::VerticalColumnar}) {
    EXPECT_EQ(datasets::parse_ice_type(datasets::to_string(t)), t);
  }
  EXPECT_THROW(datasets::parse_ice_type("columnar"), std::invalid_argument);
}

// ---- ice_targets: the combination used by `icedem ice` and `icedem calibrate --ice` ------------

TEST(IceTargets, DefaultDescriptionByHand) {
  // T = -5, S = 4, 1e-3 1/s, granular, no air: nu_b = nu_T = 41.476 ppt (Frankenstein & Garner);
  // sigma_c = 10.72003 x (1 - sqrt(41.476 / 280) = 0.6151253) = 6.594162 MPa;
  // sigma_f = 0.5314284 MPa (above); ratio = 12.40837.
  const datasets::IceTargets t = datasets::ice_targets(datasets::IceDescription{});
  EXPECT_NEAR(t.brine_volume_ppt, 41.476, 41.476 * kRel);
  EXPECT_EQ(t.total_porosity_ppt, t.brine_volume_ppt);
  EXPECT_NEAR(t.sigma_c_MPa, 6.594162, 6.594162 * kRel);
  EXPECT_NEAR(t.sigma_f_MPa, 0.5314284, 0.5314284 * kRel);
  EXPECT_NEAR(t.ratio, 12.40837, 12.40837 * kRel);
  EXPECT_EQ(t.ratio, t.sigma_c_MPa / t.sigma_f_MPa);
  EXPECT_EQ(t.brine_formula, "frankenstein-garner-1967");
  EXPECT_FALSE(t.extrapolated);
  std::string all;
  for (const std::string& n : t.notes) all += n + "\n";
  EXPECT_NE(all.find("not fits to Bohai Sea ice"), std::string::npos) << all;
  EXPECT_NE(all.find("total porosity nu_T taken equal to the brine volume"), std::string::npos)
      << all;
}

TEST(IceTargets, AirVolumeAddsToTheTotalPorosity) {
  datasets::IceDescription d;
  d.air_volume_ppt = 20.0;
  const datasets::IceTargets t = datasets::ice_targets(d);
  // Frankenstein & Garner ignores air: nu_b = 41.476, nu_T = 61.476 ppt.
  EXPECT_NEAR(t.total_porosity_ppt, 61.476, 61.476 * kRel);
  for (const std::string& n : t.notes) EXPECT_EQ(n.find("no air volume"), std::string::npos);
}

TEST(IceTargets, ExtrapolationIsRefusedOrNoted) {
  datasets::IceDescription d;
  d.temperature_C = -35.0;
  expect_refusal([&] { datasets::ice_targets(d); }, "temperature_C", "-35",
                 "-30 <= temperature_C < 0", true);
  d.extrapolate = true;
  const datasets::IceTargets t = datasets::ice_targets(d);
  EXPECT_TRUE(t.extrapolated);
  EXPECT_GT(t.sigma_c_MPa, 0.0);
}

TEST(IceTargets, ValidateNamesTheField) {
  datasets::IceDescription d;
  d.salinity_ppt = -2.0;
  d.extrapolate = true;
  expect_refusal([&] { d.validate(); }, "salinity_ppt", "-2", "salinity_ppt >= 0", false);
  d = {};
  d.temperature_C = 1.0;
  expect_refusal([&] { datasets::ice_targets(d); }, "temperature_C", "1", "temperature_C < 0",
                 false);
}

// ---- datasets/examples/pairs_synthetic.csv ------------------------------------------------------

TEST(SyntheticPairs, CheckedInFileMatchesTheRelations) {
  const std::string path = std::string(ICEDEM_DATASETS_DIR) + "/examples/pairs_synthetic.csv";
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << "missing " << path;
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), datasets::synthetic_pairs_csv())
      << path << " is stale: regenerate it with `icedem ice --pairs-csv " << path << "`";
}

TEST(SyntheticPairs, TwelveLabelledRowsInsideTheFittedRanges) {
  const std::string csv = datasets::synthetic_pairs_csv();
  std::istringstream lines(csv);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line.rfind("id,sigma_c_MPa,sigma_f_MPa,temperature_C,salinity_ppt,strain_rate_1_s,"
                       "ice_type",
                       0),
            0u);
  int rows = 0;
  while (std::getline(lines, line)) {
    ++rows;
    EXPECT_NE(line.find(",synthetic:"), std::string::npos) << line;
  }
  EXPECT_EQ(rows, 12);
  for (const datasets::IceDescription& d : datasets::synthetic_pair_grid()) {
    EXPECT_FALSE(d.extrapolate);
    EXPECT_FALSE(datasets::ice_targets(d).extrapolated);
  }
}

// ---- `icedem ice` ------------------------------------------------------------------------------

struct CommandRun {
  int status = -1;
  std::string out;
};

CommandRun run_icedem(const std::string& args) {
  const cli::Output o = cli::icedem(args, cli::temp_dir("test_ice_relations"));
  return {o.code, o.out};
}

// True if s is one JSON object: balanced braces outside strings, closing only at the end.
bool one_json_object(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  if (s.empty() || s.front() != '{' || s.back() != '}') return false;
  int depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    if (c == '{' || c == '[') ++depth;
    if (c == '}' || c == ']') --depth;
    if (depth == 0 && i + 1 != s.size()) return false;
  }
  return depth == 0 && !in_string;
}

class IceCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(ICEDEM_BINARY)) GTEST_SKIP() << "not built: " << ICEDEM_BINARY;
  }
};

TEST_F(IceCommand, JsonHasTheKeys) {
  const CommandRun r = run_icedem("ice --temperature -5 --salinity 4 --strain-rate 1e-3 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(one_json_object(r.out)) << r.out;
  for (const char* key : {"brine_volume_ppt", "sigma_c_MPa", "sigma_f_MPa", "ratio",
                          "brine_formula", "ice_type", "note"}) {
    EXPECT_NE(r.out.find(std::string("\"") + key + "\": "), std::string::npos) << key;
  }
  EXPECT_NE(r.out.find("\"sigma_c_MPa\": 6.594162"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("not fits to Bohai Sea ice"), std::string::npos) << r.out;
}

TEST_F(IceCommand, TextSaysTheRelationsAreGeneric) {
  const CommandRun r = run_icedem(
      "ice --temperature -5 --salinity 4 --strain-rate 1e-3 --ice-type horizontal-columnar");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("not fits to Bohai Sea ice"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("horizontal-columnar"), std::string::npos) << r.out;
}

TEST_F(IceCommand, OutOfRangeIsBadInputUnlessExtrapolating) {
  EXPECT_EQ(run_icedem("ice --temperature -35 --salinity 4 --strain-rate 1e-3 --json").status, 2);
  EXPECT_EQ(run_icedem("ice --temperature 2 --salinity 4 --strain-rate 1e-3").status, 2);
  EXPECT_EQ(run_icedem("ice --temperature -5 --salinity 4 --strain-rate 1e-2").status, 2);
  EXPECT_EQ(run_icedem("ice --salinity 4 --strain-rate 1e-3").status, 2);
  const CommandRun r =
      run_icedem("ice --temperature -35 --salinity 4 --strain-rate 1e-3 --extrapolate --json");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(one_json_object(r.out)) << r.out;
  EXPECT_NE(r.out.find("\"extrapolated\": true"), std::string::npos) << r.out;
}

TEST_F(IceCommand, PairsCsvOnStdout) {
  const CommandRun r = run_icedem("ice --pairs-csv -");
  ASSERT_EQ(r.status, 0);
  EXPECT_EQ(r.out, datasets::synthetic_pairs_csv());
}

}  // namespace
