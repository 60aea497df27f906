// The response table (calibrate/workflow/response_table.h) and its HDF5 file
// (calibrate/workflow/response_table_file.h): a round trip bit for bit, damaged and foreign files
// refused naming the file and what is wrong, `invert` from a stored table giving the rows of
// `invert` building its own, and a calibration started at the table's answer converging in fewer
// forward pairs than one started from the paper's equations (the small lattice of
// test_calibrate_dem.cpp). The CLI: `icedem table`, `invert --table --check none` without a run,
// and a table of other scenes refused with exit 2.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "calibrate/problem/executor.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_problem.h"
#include "calibrate/workflow/invert.h"
#include "calibrate/workflow/response_table_file.h"
#include "io/file_seal.h"
#include "io/hdf5_file.h"
#include "tests/analytic_strengths.h"
#include "tests/cli.h"

namespace {

namespace fs = std::filesystem;

using testing_forward::analytic;

const cal::Forward kAnalytic = [](const cal::Point& p, bool, bool) { return analytic(p); };

// A table of the analytic model with the provenance a command fills.
cal::ResponseTable analytic_table(int realizations = 1) {
  cal::TableGrid g;
  g.points = 7;
  cal::ResponseTable t =
      cal::build_response_table(cal::thread_executor(kAnalytic), g, 0.6, /*threads=*/2);
  t.realizations = realizations;
  if (realizations > 1)
    for (size_t i = 0; i < t.t.size(); ++i)
      t.c_over_sn_sem[i] = 0.01 * t.c_over_sn[i], t.f_over_sn_sem[i] = 0.02 * t.f_over_sn[i];
  t.seed_c = 11, t.seed_f = 12;
  t.fingerprint = "0123456789abcdef";
  return t;
}

fs::path dir() {
  static const fs::path d = cli::temp_dir("test_response_table");
  return d;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (std::bit_cast<std::uint64_t>(a[i]) != std::bit_cast<std::uint64_t>(b[i])) return false;
  return true;
}

TEST(ResponseTableFile, RoundTripIsBitForBit) {
  for (int realizations : {1, 6}) {
    const cal::ResponseTable t = analytic_table(realizations);
    const std::string path = (dir() / "round.h5").string();
    cal::write_response_table(path, t, "scenes", {{"points", "7"}});
    const cal::ResponseTable r = cal::read_response_table(path);
    EXPECT_EQ(r.grid.shape, t.grid.shape);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(r.grid.fixed_value),
              std::bit_cast<std::uint64_t>(t.grid.fixed_value));
    EXPECT_EQ(r.grid.lower, t.grid.lower);
    EXPECT_EQ(r.grid.upper, t.grid.upper);
    EXPECT_EQ(r.grid.points, t.grid.points);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(r.sigma_n_ref), std::bit_cast<std::uint64_t>(0.6));
    EXPECT_EQ(r.realizations, realizations);
    EXPECT_EQ(r.seed_c, 11u);
    EXPECT_EQ(r.seed_f, 12u);
    EXPECT_EQ(r.fingerprint, t.fingerprint);
    EXPECT_TRUE(same_bits(r.t, t.t));
    EXPECT_TRUE(same_bits(r.c_over_sn, t.c_over_sn));
    EXPECT_TRUE(same_bits(r.c_over_sn_sem, t.c_over_sn_sem));
    EXPECT_TRUE(same_bits(r.f_over_sn, t.f_over_sn));
    EXPECT_TRUE(same_bits(r.f_over_sn_sem, t.f_over_sn_sem));
    EXPECT_TRUE(same_bits(r.ratio, t.ratio));
  }
}

// Edits a written table with the HDF5 library, then seals it again (as a user's tool would leave
// a consistent file), and returns the reader's message.
std::string refusal(const std::function<void(hid_t)>& edit, bool reseal = true) {
  const std::string path = (dir() / "edited.h5").string();
  cal::write_response_table(path, analytic_table(), "scenes", {});
  {
    io::h5::Quiet quiet;
    io::h5::Handle f = io::h5::open_file(path, /*writable=*/true);
    edit(f);
    f.close();
  }
  if (reseal) io::seal_file(path);
  try {
    cal::read_response_table(path);
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(e.file, path);
    return e.what();
  }
  ADD_FAILURE() << "the edited table was read";
  return "";
}

TEST(ResponseTableFile, DamagedTablesAreRefusedNamingFileAndObject) {
  const auto has = [](const std::string& m, const std::string& part) {
    return m.find(part) != std::string::npos;
  };
  std::string m = refusal([](hid_t f) { H5Ldelete(f, "ratio", H5P_DEFAULT); });
  EXPECT_TRUE(has(m, "/ratio") && has(m, "no such dataset")) << m;
  m = refusal([](hid_t f) {
    H5Ldelete(f, "sigma_f_over_sigma_n", H5P_DEFAULT);
    io::h5::write(f, "sigma_f_over_sigma_n", std::vector<double>{1, 2, 3});
  });
  EXPECT_TRUE(has(m, "/sigma_f_over_sigma_n") && has(m, "3 values, /t has 7")) << m;
  m = refusal([](hid_t f) {
    std::vector<double> c = io::h5::read_f64(f, "sigma_c_over_sigma_n");
    c[2] = NAN;
    H5Ldelete(f, "sigma_c_over_sigma_n", H5P_DEFAULT);
    io::h5::write(f, "sigma_c_over_sigma_n", c);
  });
  EXPECT_TRUE(has(m, "/sigma_c_over_sigma_n") && has(m, "value 2") && has(m, "finite")) << m;
  m = refusal([](hid_t f) { H5Adelete(f, "fingerprint"); });
  EXPECT_TRUE(has(m, "fingerprint") && has(m, "no such root attribute")) << m;
  m = refusal([](hid_t f) {
    std::vector<double> r = io::h5::read_f64(f, "ratio");
    r[0] *= 1.01;
    H5Ldelete(f, "ratio", H5P_DEFAULT);
    io::h5::write(f, "ratio", r);
  });
  EXPECT_TRUE(has(m, "/ratio") && has(m, "is not sigma_c / sigma_f")) << m;
  // An edit without a new seal: the seal no longer holds.
  m = refusal([](hid_t f) { io::h5::write_attr_str(f, "note", "edited"); }, /*reseal=*/false);
  EXPECT_TRUE(has(m, "seal")) << m;
}

TEST(ResponseTableFile, ATableOfOtherScenesIsRefused) {
  cal::CalibrationConfig c;
  const cal::DemForward lattice = cal::make_forward(c);
  cal::ResponseTable t = analytic_table();
  t.fingerprint = cal::scenes_fingerprint(lattice);
  EXPECT_NO_THROW(cal::check_table_scenes(t, "t.h5", lattice));
  c.set = {"bending.loading_speed_m_s=0.0125"};
  try {
    cal::check_table_scenes(t, "t.h5", cal::make_forward(c));
    FAIL() << "a table of other scenes was accepted";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(e.file, "t.h5");
    EXPECT_EQ(e.key, "fingerprint");
  }
}

TEST(InvertFromTable, AStoredTableGivesTheRowsOfInvertBuildingItsOwn) {
  const std::vector<cal::MeasuredPair> pairs = {
      {"a", 3.0, 1.2, 0}, {"b", 6.0, 1.5, 0}, {"c", 1.0, 1.0, 0}, {"d", 9.0, 2.4, 0}};
  cal::InvertOptions o;
  o.table_points = 7;
  o.reference_sigma_n = 0.6;
  const cal::InvertReport own = cal::invert(kAnalytic, pairs, o);
  const std::string path = (dir() / "invert.h5").string();
  cal::ResponseTable stored = own.table;
  stored.fingerprint = "0123456789abcdef";
  cal::write_response_table(path, stored, "scenes", {});
  const cal::ResponseTable table = cal::read_response_table(path);
  std::atomic<int> calls{0};
  const cal::Forward counted = [&](const cal::Point& p, bool, bool) {
    ++calls;
    return analytic(p);
  };
  const cal::InvertReport from = cal::invert(counted, pairs, o, {}, {}, &table);
  EXPECT_TRUE(same_bits(from.table.t, own.table.t));
  ASSERT_EQ(from.rows.size(), own.rows.size());
  for (size_t i = 0; i < pairs.size(); ++i) {
    const cal::InvertRow &x = from.rows[i], &y = own.rows[i];
    EXPECT_EQ(x.point, y.point) << x.pair.id;
    EXPECT_EQ(x.feasible, y.feasible) << x.pair.id;
    EXPECT_EQ(x.checks, y.checks) << x.pair.id;
    EXPECT_EQ(x.within_tolerance, y.within_tolerance) << x.pair.id;
    EXPECT_EQ(x.reason, y.reason) << x.pair.id;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(x.err_c), std::bit_cast<std::uint64_t>(y.err_c));
  }
  // The runs saved: the table's, nothing else.
  EXPECT_EQ(from.evaluations, calls.load());
  EXPECT_EQ(own.evaluations - from.evaluations, o.table_points);
  // --check none: no forward run at all.
  o.check = 0;
  calls = 0;
  const cal::InvertReport none = cal::invert(counted, pairs, o, {}, {}, &table);
  EXPECT_EQ(calls.load(), 0);
  EXPECT_EQ(none.evaluations, 0);
  for (size_t i = 0; i < pairs.size(); ++i)
    EXPECT_EQ(none.rows[i].point,
              cal::table_answer(table, pairs[i].sigma_c_MPa, pairs[i].sigma_f_MPa, o.sigma_n_lower,
                                o.sigma_n_upper)
                  .point);
}

// A calibration of both strengths of target with one shape parameter fixed, no sensitivity.
cal::CalibrationConfig calibrating(const cal::Strengths& target, cal::Fix fix, double value) {
  cal::CalibrationConfig c;
  c.fix = fix;
  c.fix_value = value;
  c.sensitivity = false;
  c.sigma_c_MPa = target.sigma_c_MPa;
  c.sigma_f_MPa = target.sigma_f_MPa;
  return c;
}

// The other methods start at the table's answer too: --start paper and initial take it in place
// of Eqs. 12-14 or the [parameters] initial values, and their first forward pair is there.
TEST(CalibrateFromTable, TheOtherMethodsStartAtTheTablesAnswer) {
  const cal::ResponseTable table = analytic_table();
  const cal::Strengths target = analytic(cal::Point{0.5, 0.5, 0.3});
  const cal::TableAnswer a =
      cal::table_answer(table, target.sigma_c_MPa, target.sigma_f_MPa, 0.05, 5.0);
  for (const cal::StartRule start : {cal::StartRule::Paper, cal::StartRule::Initial}) {
    cal::CalibrationConfig c = calibrating(target, cal::Fix::Alpha, 1.0);
    c.method = cal::Method::Bobyqa;
    c.start = start;
    c.max_evaluations = 3;
    c.table_start = std::make_shared<const cal::ResponseTable>(table);
    const cal::CalibrationOutcome r = cal::run_calibration(c, kAnalytic, nullptr);
    ASSERT_FALSE(r.history.empty());
    EXPECT_NEAR(r.history.front().point.sigma_n_MPa, a.sigma_n_MPa, 1e-12) << to_string(start);
    EXPECT_NEAR(r.history.front().point.mu_b, a.t, 1e-12) << to_string(start);
  }
}

// A start with slopes (CalibrationConfig::start_log_slopes, what `study resolution` hands a size
// from the previous size's fit): the scaling method's first step in alpha is a Newton step on
// them, where without them it is a blind probe (alpha x 1.58 on the log box [0.1, 10]). On the
// analytic model, started 10 % off in sigma_n^b and alpha 1.2 for a target at alpha 1.4, the
// second point lands next to the target and the fit takes fewer forward pairs.
TEST(CalibrateFromSlopes, TheStartsSlopesReplaceTheProbeStep) {
  const cal::Point truth{0.5, 0.7, 0.3};  // alpha 1.4
  cal::CalibrationConfig c = calibrating(analytic(truth), cal::Fix::MuB, 0.3);
  c.start = cal::StartRule::Initial;
  c.sigma_n.initial = 0.55;
  c.alpha.initial = 1.2;
  const cal::CalibrationOutcome probe = cal::run_calibration(c, kAnalytic, nullptr);
  // The model's own slopes at the start, by a central difference in alpha at fixed sigma_n^b.
  const auto per_sn = [](double alpha) {
    const cal::Strengths s = analytic(cal::Point{1.0, alpha, 0.3});
    return std::array<double, 2>{std::log(s.sigma_c_MPa), std::log(s.sigma_f_MPa)};
  };
  const std::array<double, 2> up = per_sn(1.2 + 1e-4), down = per_sn(1.2 - 1e-4);
  c.start_log_slopes = {(up[0] - down[0]) / 2e-4, (up[1] - down[1]) / 2e-4};
  const cal::CalibrationOutcome sloped = cal::run_calibration(c, kAnalytic, nullptr);
  ASSERT_GE(probe.history.size(), 2u);
  ASSERT_GE(sloped.history.size(), 2u);
  EXPECT_NEAR(probe.history[1].point.alpha(), 1.2 * std::pow(10.0, 0.2), 1e-9) << "the probe";
  EXPECT_NEAR(sloped.history[1].point.alpha(), 1.4, 0.05) << "the Newton step on the slopes";
  ASSERT_TRUE(sloped.feasible) << sloped.reason;
  ASSERT_TRUE(probe.feasible) << probe.reason;
  EXPECT_LT(sloped.evaluations, probe.evaluations);
}

// The small lattice of test_calibrate_dem.cpp, as --set overrides of both example files.
const std::vector<std::string> kSmall = {"compression.diameter_mm=40", "bending.diameter_mm=24",
                                         "bending.length_mm=300", "bending.span_mm=240",
                                         "bending.loading_speed_m_s=0.0125"};

TEST(CalibrateFromTable, StartsAtTheTablesAnswerAndConvergesInFewerForwardPairs) {
  cal::CalibrationConfig c;
  c.set = kSmall;
  c.sensitivity = false;
  c.fix = cal::Fix::Alpha;
  c.fix_value = 1.0;
  cal::Problem p;
  p.c = c;
  p.forward.emplace(cal::make_forward(c));
  // The twin's targets: the strengths at a known point.
  const cal::Strengths truth = (*p.forward)(cal::Point{0.5, 0.5, 0.25}, true, true);
  ASSERT_TRUE(truth.ok) << truth.message;
  p.c.sigma_c_MPa = truth.sigma_c_MPa;
  p.c.sigma_f_MPa = truth.sigma_f_MPa;
  p.targets = cal::make_targets(p.c);
  cal::TableGrid g;
  g.upper = 0.6, g.points = 5;
  cal::ResponseTable table =
      cal::build_response_table(cal::thread_executor(p.forward->forward()), g, 0.5, 2);
  table.fingerprint = cal::scenes_fingerprint(*p.forward);
  const cal::CalibrationOutcome paper = cal::run_calibration(p.c, *p.forward, nullptr);
  cal::start_from_table(p, table, "table.h5");
  const cal::CalibrationOutcome tabled = cal::run_calibration(p.c, *p.forward, nullptr);
  ASSERT_TRUE(paper.feasible) << paper.reason;
  ASSERT_TRUE(tabled.feasible) << tabled.reason;
  const cal::TableAnswer a = cal::table_answer(table, truth.sigma_c_MPa, truth.sigma_f_MPa,
                                               c.sigma_n.lower, c.sigma_n.upper);
  EXPECT_NEAR(tabled.first_guess.sigma_n_MPa, a.sigma_n_MPa, 1e-12);
  EXPECT_NEAR(tabled.first_guess.mu_b, a.t, 1e-12);
  ASSERT_FALSE(tabled.history.empty());
  EXPECT_NEAR(tabled.history.front().point.mu_b, a.t, 1e-12);
  EXPECT_LT(tabled.evaluations, paper.evaluations);
  std::printf("[ table    ] scaling from the table: %d forward pairs; from Eqs. 12-14: %d\n",
              tabled.evaluations, paper.evaluations);
  // A table of another constraint is bad input naming the table.
  cal::Problem q = p;
  q.c.fix_value = 0.8;
  try {
    cal::start_from_table(q, table, "table.h5");
    ADD_FAILURE() << "a table of alpha = 1 started a calibration at alpha = 0.8";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(e.file, "table.h5");
  }
}

TEST(TableCli, BuildsAnswersWithoutRunsAndRefusesOtherScenes) {
  const fs::path d = dir();
  std::string scenes;
  for (const std::string& s : kSmall) scenes += " --set " + s;
  const std::string out = (d / "cli.h5").string();
  const cli::Output t = cli::icedem("table" + scenes +
                                        " --constraint alpha=1 --range 0,0.6 "
                                        "--points 3 --reference-sigma-n 0.5 --json --out " +
                                        out,
                                    d);
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_EQ(cli::json_number(t.out, "points"), 3);
  EXPECT_NE(t.err.find("table: mu_b 0.3: sigma_c"), std::string::npos) << t.err;
  const fs::path pairs = d / "pairs.csv";
  std::ofstream(pairs) << "id,sigma_c_MPa,sigma_f_MPa\na,3.0,1.2\nb,4.0,1.3\n";
  const cli::Output inv = cli::icedem(
      "invert " + pairs.string() + scenes + " --table " + out + " --check none --json", d);
  ASSERT_EQ(inv.code, 0) << inv.err;
  EXPECT_EQ(cli::json_number(inv.out, "evaluations"), 0);
  // calibrate --table: the JSON says where it started.
  const cli::Output cal =
      cli::icedem("calibrate --sigma-c 3.0 --sigma-f 1.2" + scenes + " --table " + out +
                      " --max-evaluations 2 --no-sensitivity --out '' --json",
                  d);
  EXPECT_TRUE(cal.code == 0 || cal.code == 4) << cal.err;
  EXPECT_NE(cal.out.find("\"start_table\": true"), std::string::npos) << cal.out;
  EXPECT_NE(cal.err.find("start: the response table answers"), std::string::npos) << cal.err;
  // Other scenes (another bending speed): bad input naming the table and its fingerprint.
  const cli::Output other =
      cli::icedem("invert " + pairs.string() + scenes +
                      " --set bending.loading_speed_m_s=0.02 --table " + out + " --check none",
                  d);
  EXPECT_EQ(other.code, 2) << other.err;
  EXPECT_NE(other.err.find(out), std::string::npos) << other.err;
  EXPECT_NE(other.err.find("fingerprint"), std::string::npos) << other.err;
  // A table that is no table: bad input too.
  std::ofstream(d / "junk.h5") << "not hdf5";
  const cli::Output junk = cli::icedem(
      "calibrate --sigma-c 3 --sigma-f 1.2" + scenes + " --table " + (d / "junk.h5").string(), d);
  EXPECT_EQ(junk.code, 2) << junk.err;
  EXPECT_NE(junk.err.find("junk.h5"), std::string::npos) << junk.err;
}

// An ensemble table: invert's checks from it run at seeds the table never saw (the table's
// realizations on), each run printed with its seed. The tiny random prism of test_ensemble.cpp.
TEST(TableCli, EnsembleChecksRunAtFreshSeeds) {
  const fs::path d = dir();
  const std::string tiny =
      " --set compression.lattice=random --set compression.diameter_mm=12 --set "
      "compression.a1_mm=48 --set compression.a2_mm=48 --set compression.height_mm=72 --set "
      "bending.diameter_mm=24 --set bending.length_mm=300 --set bending.span_mm=240 --set "
      "bending.loading_speed_m_s=0.0125 --set imperfections.position_jitter=0.0005 "
      "--constraint mu_b=0 --realizations 2";
  const std::string out = (d / "ensemble.h5").string();
  const cli::Output t =
      cli::icedem("table" + tiny + " --range 0.5,2 --points 3 --json --out " + out, d);
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_EQ(cli::json_number(t.out, "realizations"), 2);
  EXPECT_NE(t.err.find("compression seed 2"), std::string::npos) << t.err;
  EXPECT_EQ(t.err.find("compression seed 3"), std::string::npos) << t.err;
  const fs::path pairs = d / "pairs_ensemble.csv";
  std::ofstream(pairs) << "id,sigma_c_MPa,sigma_f_MPa\na,0.5,2.0\n";
  const cli::Output inv =
      cli::icedem("invert " + pairs.string() + tiny + " --table " + out + " --polish 0 --json", d);
  ASSERT_EQ(inv.code, 0) << inv.err;
  EXPECT_EQ(cli::json_number(inv.out, "evaluations"), 1);
  EXPECT_NE(inv.err.find("fresh seeds 3, 3"), std::string::npos) << inv.err;
  EXPECT_NE(inv.err.find("compression seed 3"), std::string::npos) << inv.err;
  EXPECT_NE(inv.err.find("bending seed 4"), std::string::npos) << inv.err;
  EXPECT_EQ(inv.err.find("compression seed 1:"), std::string::npos) << inv.err;
  // Checks at fresh seeds give each row a verdict; unpolished, none needs a validation run.
  EXPECT_NE(inv.out.find("\"validated\": "), std::string::npos) << inv.out;
  EXPECT_EQ(inv.err.find("validations of polished rows"), std::string::npos) << inv.err;
}

}  // namespace
