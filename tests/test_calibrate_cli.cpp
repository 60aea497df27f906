// The calibrate, validate and invert commands end to end (the built icedem binary) on a small
// fast scene: the JSON contract's keys, run_overrides that reproduce the fitted runs through
// `icedem run`, exit statuses (0 reached, 2 bad input, 4 not reached), the output files, and the
// library call (cal::calibrate) building the document the CLI prints.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <regex>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_result.h"
#include "tests/cli.h"
#include "tests/small_scenes.h"

namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kSmall = {"compression.diameter_mm=40", "bending.diameter_mm=24",
                                         "bending.length_mm=300", "bending.span_mm=240",
                                         "bending.loading_speed_m_s=0.0125"};

using cli::Output;
using cli::read_file;

fs::path temp_dir() {
  return cli::temp_dir("test_calibrate_cli");
}

Output icedem(const std::string& args) {
  return cli::icedem(args, temp_dir());
}

std::string small_sets() {
  std::string s;
  for (const std::string& o : kSmall) s += " --set " + o;
  return s;
}

using cli::json_number;

// The string after "key": (its first occurrence).
std::string json_string(const std::string& j, const std::string& key) {
  const size_t k = j.find("\"" + key + "\": \"");
  if (k == std::string::npos) return "";
  const size_t from = k + key.size() + 5;
  return j.substr(from, j.find('"', from) - from);
}

std::vector<std::string> json_strings(const std::string& j, const std::string& key) {
  std::vector<std::string> out;
  size_t k = j.find("\"" + key + "\": [");
  if (k == std::string::npos) return out;
  k += key.size() + 5;
  const size_t end = j.find(']', k);
  for (size_t q; (q = j.find('"', k)) < end;) {
    const size_t e = j.find('"', q + 1);
    out.push_back(j.substr(q + 1, e - q - 1));
    k = e + 1;
  }
  return out;
}

struct Truth {
  double c, f;
};
const Truth& truth() {
  static const Truth t = [] {
    const cal::DemForward f({cal::default_compression_path(), kSmall},
                            {cal::default_bending_path(), kSmall});
    const cal::Strengths s = f({0.5, 0.5, 0.25}, true, true);
    return Truth{s.sigma_c_MPa, s.sigma_f_MPa};
  }();
  return t;
}

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

TEST(CalibrateCli, JsonContractAndRunOverridesReproduceTheFit) {
  const fs::path dir = temp_dir();
  const std::string out = (dir / "fit.h5").string();
  const Output o = icedem("calibrate --sigma-c " + num(truth().c) + " --sigma-f " + num(truth().f) +
                          small_sets() + " --json --validate --out " + out + " --restart");
  ASSERT_EQ(o.code, 0) << o.err << o.out;
  const std::string& j = o.out;
  // Exactly one JSON object on stdout; progress on stderr.
  ASSERT_EQ(j.front(), '{');
  EXPECT_EQ(std::count(j.begin(), j.end(), '\n'), 1);
  EXPECT_NE(o.err.find("calibrate: [scaling] #0"), std::string::npos) << o.err;
  for (const char* key : {"\"feasible\": true",
                          "\"parameters\": {",
                          "\"sigma_n_MPa\"",
                          "\"alpha\"",
                          "\"mu_b\"",
                          "\"achieved\": {",
                          "\"sigma_c_MPa\"",
                          "\"sigma_f_MPa\"",
                          "\"ratio\"",
                          "\"relative_error\": {",
                          "\"evaluations\"",
                          "\"wall_s\"",
                          "\"run_overrides\"",
                          "\"sensitivity\"",
                          "\"jacobian_physical\"",
                          "\"condition_number\"",
                          "\"uncertainty\"",
                          "\"parameter_sigma\"",
                          "\"identifiability\"",
                          "\"validation\"",
                          "\"constraint\""})
    EXPECT_NE(j.find(key), std::string::npos) << key << " missing in " << j;
  EXPECT_LT(std::abs(json_number(j, "sigma_c", "relative_error")), 0.01);
  EXPECT_LT(std::abs(json_number(j, "sigma_f", "relative_error")), 0.01);
  EXPECT_GE(json_number(j, "evaluations"), 1);
  EXPECT_EQ(json_number(j, "alpha", "parameters"), 1.0);

  // `icedem run examples/<scene>.toml --set <run_overrides>` reproduces the fitted runs.
  const std::vector<std::string> overrides = json_strings(j, "run_overrides");
  ASSERT_EQ(overrides.size(),
            kSmall.size() + 2 + 3);  // --set, the section rule of both scenes, the point
  std::string sets;
  for (const std::string& x : overrides) sets += " --set " + x;
  const double c = json_number(j, "sigma_c_MPa", "achieved"),
               f = json_number(j, "sigma_f_MPa", "achieved");
  const Output rc = icedem("run " + std::string(ICEDEM_SOURCE_DIR) + "/examples/compression.toml" +
                           sets + " --json --quiet");
  const Output rb = icedem("run " + std::string(ICEDEM_SOURCE_DIR) + "/examples/bending.toml" +
                           sets + " --json --quiet");
  ASSERT_EQ(rc.code, 0) << rc.err;
  ASSERT_EQ(rb.code, 0) << rb.err;
  EXPECT_NEAR(json_number(rc.out, "peak_stress_MPa"), c, 1e-8 * c);
  EXPECT_NEAR(json_number(rb.out, "peak_stress_MPa"), f, 1e-8 * f);

  // validate reads the result file and reruns.
  const Output v = icedem("validate " + out + " --dt-fractions 0.7 --json --quiet");
  ASSERT_EQ(v.code, 0) << v.err;
  EXPECT_NE(v.out.find("\"validation\""), std::string::npos);
  EXPECT_NE(v.out.find("dt_fraction 0.7"), std::string::npos) << v.out;
  const Output vt = icedem("validate " + out + " --dt-fractions 0.7 --quiet");
  EXPECT_NE(vt.out.find("as fitted"), std::string::npos) << vt.out;

  // A rerun with the same --out is a resume: nothing runs again.
  const Output again = icedem("calibrate --sigma-c " + num(truth().c) + " --sigma-f " +
                              num(truth().f) + small_sets() + " --json --out " + out);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(json_number(again.out, "evaluations"), 0);
  EXPECT_EQ(json_number(again.out, "sensitivity_evaluations"), 0);
  EXPECT_NE(again.err.find("resuming"), std::string::npos) << again.err;
  fs::remove_all(dir);
}

// --realizations N: every point the mean over N seeds, achieved with its standard errors and
// CVs beside it; validate of the result runs the fit's parameters on seeds the fit never ran and
// says whether they agree within max(3 %, 2 sem), the fit's sem and the fresh one in quadrature.
TEST(CalibrateCli, RealizationsReportStandardErrorsAndValidateOnFreshSeeds) {
  const fs::path dir = temp_dir();
  const std::string out = (dir / "ensemble.h5").string();
  const std::string jitter = " --set imperfections.position_jitter=0.0005";
  const Output o = icedem("calibrate --sigma-c " + num(truth().c) + " --sigma-f " + num(truth().f) +
                          small_sets() + jitter +
                          " --realizations 2 --max-evaluations 2 --no-sensitivity --json --out " +
                          out + " --restart");
  ASSERT_TRUE(o.code == 0 || o.code == 4) << o.err << o.out;
  for (const char* key : {"sigma_c_sem_MPa", "sigma_f_sem_MPa", "sigma_c_cv", "sigma_f_cv"})
    EXPECT_GT(json_number(o.out, key, "achieved"), 0) << key << " in " << o.out;
  EXPECT_EQ(json_number(o.out, "realizations", "achieved"), 2);
  EXPECT_NE(o.out.find("\"packings\": {"), std::string::npos) << o.out;
  const Output v = icedem("validate " + out + " --json --quiet");
  ASSERT_EQ(v.code, 0) << v.err;
  EXPECT_EQ(json_number(v.out, "seed_offset", "fresh_seeds"), 2);
  EXPECT_EQ(json_number(v.out, "first_seed_compression", "fresh_seeds"), 3);  // seeds 1, 2 fitted
  EXPECT_NE(v.out.find("\"agrees\": "), std::string::npos) << v.out;
  EXPECT_NE(json_number(v.out, "sigma_c_MPa", "fresh_seeds"),
            json_number(o.out, "sigma_c_MPa", "achieved"));
  // The result file carries the fit's standard errors to validate's allowance ([fitted]).
  EXPECT_EQ(json_number(v.out, "sigma_c", "fit_sem_MPa"),
            json_number(o.out, "sigma_c_sem_MPa", "achieved"));
  EXPECT_EQ(json_number(v.out, "sigma_f", "fit_sem_MPa"),
            json_number(o.out, "sigma_f_sem_MPa", "achieved"));
  // calibrate --validate (resumed: no point runs again) makes the same fresh-seed check, without
  // the time-step rows, and its reproduce lines run the same ensemble.
  const std::string again = "calibrate --sigma-c " + num(truth().c) + " --sigma-f " +
                            num(truth().f) + small_sets() + jitter +
                            " --realizations 2 --max-evaluations 2 --no-sensitivity --validate"
                            " --out " +
                            out;
  const Output cv = icedem(again + " --json");
  ASSERT_TRUE(cv.code == 0 || cv.code == 4) << cv.err << cv.out;
  EXPECT_EQ(json_number(cv.out, "sigma_c_MPa", "fresh_seeds"),
            json_number(v.out, "sigma_c_MPa", "fresh_seeds"));
  EXPECT_EQ(json_number(cv.out, "sigma_f_MPa", "fresh_seeds"),
            json_number(v.out, "sigma_f_MPa", "fresh_seeds"));
  EXPECT_EQ(json_number(cv.out, "sigma_f", "fit_sem_MPa"),
            json_number(v.out, "sigma_f", "fit_sem_MPa"));
  EXPECT_EQ(cv.out.find("dt_fraction 0."), std::string::npos) << cv.out;
  const Output ct = icedem(again);
  EXPECT_NE(ct.out.find("fresh seeds 3.."), std::string::npos) << ct.out;
  EXPECT_NE(ct.out.find("--realizations 2\n"), std::string::npos) << ct.out;
  // A perfect lattice cannot make an ensemble: bad input naming the key.
  const Output lattice = icedem("calibrate --sigma-c 1 --sigma-f 0.5" + small_sets() +
                                " --realizations 2 --json --out \"\"");
  EXPECT_EQ(lattice.code, 2);
  EXPECT_NE(lattice.err.find("realizations"), std::string::npos) << lattice.err;
  fs::remove_all(dir);
}

// A random sample's packing prints its trials on stderr while the first evaluation builds it,
// labelled with the scene and the seed (apps/common.h): its first trial and its last, with the
// draw kept; the lattice beam packs nothing; --quiet prints none.
TEST(CalibrateCli, RandomPackingTrialsOnStderrWithTheirSceneAndSeed) {
  std::string tiny;
  for (const std::string& o : small_scenes::kTinyRandom) tiny += " --set " + o;
  const std::string args = "calibrate --sigma-c 3 --sigma-f 1" + tiny +
                           " --realizations 2 --max-evaluations 1 --no-sensitivity --out \"\"";
  const Output o = icedem(args);
  ASSERT_TRUE(o.code == 0 || o.code == 4) << o.err << o.out;
  for (const char* seed : {"1", "2"}) {
    const std::string head =
        std::string("\ncalibrate: compression seed ") + seed + ": packing trial ";
    EXPECT_NE(o.err.find(head + "1: draw 0.5000, relaxed in "), std::string::npos) << o.err;
    const size_t from = o.err.rfind(head);
    ASSERT_NE(from, std::string::npos) << o.err;
    const std::string last = o.err.substr(from + 1, o.err.find('\n', from + 1) - from - 1);
    EXPECT_NE(last.find("; packed at draw 0."), std::string::npos) << last;
  }
  EXPECT_EQ(o.err.find("bending seed 1: packing"), std::string::npos) << o.err;
  const Output quiet = icedem(args + " --quiet");
  ASSERT_TRUE(quiet.code == 0 || quiet.code == 4) << quiet.err;
  EXPECT_EQ(quiet.err.find("packing trial"), std::string::npos) << quiet.err;
}

// Without --out the result file is named after the targets and the constraint: a calibration of
// other targets gets its own file instead of stopping on the first one's, a repeat resumes its own
// file, and the same targets with other run settings (another problem) do not touch it.
TEST(CalibrateCli, DefaultResultFileIsNamedAfterTheTargets) {
  const fs::path cwd = temp_dir() / "default_names";
  fs::remove_all(cwd);
  fs::create_directories(cwd);
  auto calibrate = [&](const std::string& args) {
    const Output o = cli::icedem(
        "calibrate " + args + small_sets() + " --max-evaluations 1 --no-sensitivity --json",
        temp_dir(), cwd);
    EXPECT_TRUE(o.code == 0 || o.code == 4) << args << ": exit " << o.code << "\n" << o.err;
    return o;
  };
  const std::string first = "--sigma-c 1.5 --sigma-f 0.8";
  const Output a = calibrate(first);
  EXPECT_EQ(json_string(a.out, "out"), "calibration_sigma_c1.5_sigma_f0.8.h5");
  EXPECT_EQ(json_number(a.out, "reused_evaluations"), 0);
  const Output b = calibrate("--sigma-c 2 --sigma-f 0.8");
  EXPECT_EQ(json_string(b.out, "out"), "calibration_sigma_c2_sigma_f0.8.h5");
  const Output c = calibrate("--target bohai-mean --constraint mu_b=0.2");
  EXPECT_EQ(json_string(c.out, "out"), "calibration_bohai-mean_mu_b0.2.h5");
  const Output d = calibrate("--ratio 2.5 --sigma-f 1 --constraint alpha=0.5");
  EXPECT_EQ(json_string(d.out, "out"), "calibration_sigma_f1_ratio2.5_alpha0.5.h5");
  for (const Output* o : {&a, &b, &c, &d})
    EXPECT_TRUE(fs::exists(cwd / json_string(o->out, "out")));

  const Output other = calibrate(first + " --set run.dt_fraction=0.7");
  const std::string other_out = json_string(other.out, "out");
  EXPECT_EQ(other_out.rfind("calibration_sigma_c1.5_sigma_f0.8_", 0), 0u) << other_out;
  EXPECT_NE(other_out, json_string(a.out, "out"));
  EXPECT_EQ(json_number(other.out, "reused_evaluations"), 0);

  const Output again = calibrate(first);
  EXPECT_EQ(json_string(again.out, "out"), json_string(a.out, "out"));
  EXPECT_EQ(json_number(again.out, "reused_evaluations"), 1);
  EXPECT_EQ(json_number(calibrate(first + " --set run.dt_fraction=0.7").out, "reused_evaluations"),
            1);

  const Output named = calibrate(first + " --out mine.h5");
  EXPECT_EQ(json_string(named.out, "out"), "mine.h5");
  EXPECT_TRUE(fs::exists(cwd / "mine.h5"));
  fs::remove_all(cwd);
}

TEST(CalibrateCli, SectionOptionSetsTheCalibrationsOneRule) {
  const Output o = icedem("calibrate --print-config --section nominal");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("\nsection = \"nominal\"\n"), std::string::npos) << o.out;
  EXPECT_EQ(icedem("calibrate --print-config --section middle").code, 2);
}

TEST(CalibrateCli, UnreachableTargetPrintsItsJsonAndExits4) {
  const Output o =
      icedem("calibrate --sigma-c " + num(0.5 * truth().f) + " --sigma-f " + num(truth().f) +
             small_sets() + " --json --quiet --no-sensitivity --out \"\"");
  EXPECT_EQ(o.code, 4) << o.err;
  EXPECT_NE(o.out.find("\"feasible\": false"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("\"status\": \"unreachable\""), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("\"nearest_reachable\""), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("out of reach"), std::string::npos) << o.out;

  // The library call (cal::calibrate) builds the document the CLI prints, wall times aside.
  cal::CalibrationConfig c;
  c.sigma_c_MPa = 0.5 * truth().f;
  c.sigma_f_MPa = truth().f;
  c.set = kSmall;
  c.sensitivity = false;
  const cal::CalibrationResult r = cal::calibrate(c, cal::make_forward(c), nullptr, false);
  const std::regex wall("(\"(wall_s|wall_to_tolerance_s|total_wall_s)\": )[^,]+");
  EXPECT_EQ(std::regex_replace(cal::result_json(r).str() + "\n", wall, "$1W"),
            std::regex_replace(o.out, wall, "$1W"));
}

TEST(CalibrateCli, BadInputExits2NamingFileAndKey) {
  const fs::path dir = temp_dir();
  const fs::path bad = dir / "bad.toml";
  std::ofstream(bad) << "[targets]\ndataset = \"bohai-mean\"\n[method]\nmax_evals = 3\n";
  Output o = icedem("calibrate " + bad.string() + " --json");
  EXPECT_EQ(o.code, 2);
  EXPECT_TRUE(o.out.empty()) << o.out;
  EXPECT_NE(o.err.find(bad.string()), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("method.max_evals"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("max_evaluations"), std::string::npos) << o.err;  // suggested

  std::ofstream(bad) << "[targets]\nsigma_c_MPa = -1\n";
  o = icedem("calibrate " + bad.string());
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("targets.sigma_c_MPa"), std::string::npos) << o.err;

  o = icedem("calibrate --out \"\"");  // no targets at all
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("no targets"), std::string::npos) << o.err;

  o = icedem("calibrate --target bohai-mean --constraint beta=2 --out \"\"");
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("--constraint"), std::string::npos) << o.err;

  o = icedem("calibrate --target bohai-mean --set material.sigma_x=1 --out \"\"");
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("material.sigma_x"), std::string::npos) << o.err;

  // Three unknowns, two targets: refused before any run, with the reason.
  o = icedem("calibrate --target bohai-mean --constraint none --json --out \"\"");
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("NOT IDENTIFIABLE"), std::string::npos) << o.err;
  EXPECT_NE(o.out.find("\"status\": \"not_identifiable\""), std::string::npos) << o.out;

  std::ofstream(bad) << "[targets]\ndataset = \"bohai-mean\"\n";
  o = icedem("validate " + bad.string());
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("fitted"), std::string::npos) << o.err;
  fs::remove_all(dir);
}

TEST(InvertCli, WritesOneRowPerPair) {
  const fs::path dir = temp_dir();
  const fs::path pairs = dir / "pairs.csv";
  std::ofstream(pairs) << "id,sigma_c_MPa,sigma_f_MPa\nok," << num(truth().c) << ","
                       << num(truth().f) << "\nlow," << num(0.5 * truth().f) << ","
                       << num(truth().f) << "\n";
  const fs::path fitted = dir / "fitted.csv";
  const Output o =
      icedem("invert " + pairs.string() + " --out " + fitted.string() +
             " --table-points 4 --range 0,0.6 --check none --json --quiet" + small_sets());
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("\"pairs\": 2"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("\"feasible\": 1"), std::string::npos) << o.out;
  const std::string csv = read_file(fitted);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3);
  EXPECT_NE(csv.find("\nok,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",false,"), std::string::npos) << csv;  // the low-ratio pair

  std::ofstream(pairs) << "id,sigma_c\nx,1\n";
  const Output bad = icedem("invert " + pairs.string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("sigma_c_MPa"), std::string::npos) << bad.err;
  fs::remove_all(dir);
}

}  // namespace
