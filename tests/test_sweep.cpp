// Sweeps: axis expansion (lists, linear and log ranges, products, run order), bad sweep files
// rejected before any run, the fingerprint, determinism across worker counts, resume after a
// SIGKILL compared bit for bit with an uninterrupted sweep, and refusal of a mismatched resume.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "io/table_file.h"
#include "study/sweep.h"
#include "study/sweep_runner.h"
#include "tests/test_dir.h"

namespace fs = std::filesystem;
using study::AxisValue;

namespace {

class Sweep : public TestDir {
 protected:
  Sweep() : TestDir("icedem_sweep_") {}
};

// Small, fast scenes: 32-particle compression, 48-particle beam (about 0.1 s a run).
const std::string kTinyBase = R"(
[base.compression]
compression = { diameter_mm = 40.0 }
[base.bending]
bending = { diameter_mm = 30.0, length_mm = 250.0, span_mm = 200.0 }
)";

std::string tiny_sweep(const std::string& mu_values = "[0.0, 0.1, 0.2, 0.3]") {
  return "[sweep]\nname = \"tiny\"\nscenes = [\"compression\", \"bending\"]\n" + kTinyBase +
         "[axes]\n\"material.mu_b\" = " + mu_values +
         "\n\"material.sigma_n_MPa\" = [0.5, 1.0]\n\"material.sigma_s_MPa\" = [0.5, 1.0]\n";
}

study::Sweep parse(const std::string& text, const std::string& file = "test.toml") {
  return study::parse_sweep(toml::parse(text, std::string_view(file)), file, text);
}

std::string parse_error(const std::string& text) {
  try {
    parse(text);
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

std::vector<double> doubles(const std::vector<AxisValue>& v) {
  std::vector<double> out;
  for (const AxisValue& x : v)
    out.push_back(std::holds_alternative<double>(x)
                      ? std::get<double>(x)
                      : static_cast<double>(std::get<std::int64_t>(x)));
  return out;
}

std::vector<AxisValue> axis(const std::string& value) {
  const toml::table t = toml::parse("v = " + value);
  return study::expand_axis(*t.get("v"), "test.toml", "axes.k");
}

// Every cell of two tables equal bit for bit, except the wall-time columns.
void expect_same_table(const std::string& a_path, const std::string& b_path) {
  const io::TableFile a = io::TableFile::open(a_path), b = io::TableFile::open(b_path);
  EXPECT_EQ(a.fingerprint(), b.fingerprint());
  EXPECT_EQ(a.spec().kind, b.spec().kind);
  ASSERT_EQ(a.columns(), b.columns());
  ASSERT_EQ(a.rows(), b.rows());
  const auto& skip = study::nondeterministic_columns();
  for (std::size_t c = 0; c < a.columns().size(); ++c) {
    const std::string& name = a.columns()[c].name;
    if (std::find(skip.begin(), skip.end(), name) != skip.end()) continue;
    for (std::size_t r = 0; r < a.rows(); ++r) {
      const io::Cell &x = a.row(r)[c], &y = b.row(r)[c];
      ASSERT_EQ(x.index(), y.index());
      if (const double* d = std::get_if<double>(&x))
        EXPECT_EQ(std::bit_cast<std::uint64_t>(*d),
                  std::bit_cast<std::uint64_t>(std::get<double>(y)))
            << name << " row " << r << ": " << *d << " vs " << std::get<double>(y);
      else
        EXPECT_EQ(x, y) << name << " row " << r;
    }
  }
}

// Runs the icedem binary with args; returns its pid (not waited for).
pid_t spawn(const std::vector<std::string>& args) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> argv;
    std::string bin = ICEDEM_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (std::string& s : copy) argv.push_back(s.data());
    argv.push_back(nullptr);
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, STDOUT_FILENO);
    ::dup2(null, STDERR_FILENO);
    ::execv(bin.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

int wait_exit(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

int run_icedem(const std::vector<std::string>& args) {
  return wait_exit(spawn(args));
}

std::size_t table_rows(const std::string& p) {
  try {
    return io::TableFile::open(p).rows();
  } catch (const std::exception&) {
    return 0;
  }
}

}  // namespace

TEST(SweepAxis, ListKeepsValuesAndTypes) {
  const auto v = axis("[0.1, 2, \"x\", true]");
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(std::get<double>(v[0]), 0.1);
  EXPECT_EQ(std::get<std::int64_t>(v[1]), 2);
  EXPECT_EQ(std::get<std::string>(v[2]), "x");
  EXPECT_EQ(std::get<bool>(v[3]), true);
}

TEST(SweepAxis, LinearRangeWithStepsIncludesBothEnds) {
  EXPECT_EQ(doubles(axis("{ from = 0.0, to = 0.3, steps = 4 }")),
            (std::vector<double>{0.0, 0.1, 0.2, 0.3}));
  EXPECT_EQ(doubles(axis("{ from = 1.0, to = 0.0, steps = 3 }")),
            (std::vector<double>{1.0, 0.5, 0.0}));
  EXPECT_EQ(doubles(axis("{ from = 0.7, to = 0.7, steps = 1 }")), (std::vector<double>{0.7}));
}

TEST(SweepAxis, LinearRangeWithStep) {
  EXPECT_EQ(doubles(axis("{ from = 0.1, to = 0.5, step = 0.1 }")),
            (std::vector<double>{0.1, 0.2, 0.3, 0.4, 0.5}));
}

TEST(SweepAxis, IntegerRangeGivesIntegers) {
  const auto v = axis("{ from = 1, to = 5, step = 2 }");
  ASSERT_EQ(v.size(), 3u);
  for (std::int64_t i = 0; i < 3; ++i) EXPECT_EQ(std::get<std::int64_t>(v[i]), 1 + 2 * i);
}

TEST(SweepAxis, LogRange) {
  const auto v = doubles(axis("{ from = 0.01, to = 100.0, steps = 5, scale = \"log\" }"));
  EXPECT_EQ(v, (std::vector<double>{0.01, 0.1, 1.0, 10.0, 100.0}));
  const auto w = doubles(axis("{ from = 0.1, to = 2.0, steps = 4, scale = \"log\" }"));
  ASSERT_EQ(w.size(), 4u);
  EXPECT_EQ(w.front(), 0.1);
  EXPECT_EQ(w.back(), 2.0);
  EXPECT_NEAR(w[1] / w[0], w[2] / w[1], 1e-9);
}

TEST(SweepAxis, BadAxesAreRejected) {
  const auto message = [](const std::string& value) {
    try {
      axis(value);
    } catch (const io::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(message("[]").find("empty"), std::string::npos);
  EXPECT_NE(message("[1.0, 1]").find("appears twice"), std::string::npos);
  EXPECT_NE(message("[[1.0]]").find("numbers, booleans or strings"), std::string::npos);
  EXPECT_NE(message("{ from = 0.0, to = 1.0 }").find("exactly one of"), std::string::npos);
  EXPECT_NE(message("{ from = 0.0, to = 1.0, steps = 0 }").find("steps"), std::string::npos);
  EXPECT_NE(message("{ from = 0.0, to = 1.0, step = 0.3 }").find("whole number"),
            std::string::npos);
  EXPECT_NE(message("{ from = 0.0, to = 1.0, steps = 3, scale = \"log\" }").find("from > 0"),
            std::string::npos);
  EXPECT_NE(message("{ from = 0.0, to = 1.0, stesp = 3 }").find("axes.k.stesp"), std::string::npos);
  EXPECT_NE(message("3.0").find("expected a list"), std::string::npos);
}

TEST(SweepExpand, ProductInFileOrderWithScenesInnermost) {
  const study::Sweep s = parse(R"(
[sweep]
scenes = ["compression", "bending"]
[axes]
"material.sigma_n_MPa" = [0.5, 1.0, 2.0]
material.mu_b = { from = 0.0, to = 0.1, steps = 2 }
)");
  ASSERT_EQ(s.axes.size(), 2u);
  EXPECT_EQ(s.axes[0].key, "material.sigma_n_MPa");  // file order, not alphabetical
  EXPECT_EQ(s.axes[1].key, "material.mu_b");
  ASSERT_EQ(s.runs.size(), 12u);
  EXPECT_EQ(s.points(), 6u);
  for (std::size_t i = 0; i < s.runs.size(); ++i) {
    const study::RunPoint& r = s.runs[i];
    EXPECT_EQ(r.index, i);
    EXPECT_EQ(r.point, i / 2);
    EXPECT_EQ(r.scene, i % 2);
    EXPECT_EQ(r.config.scene_name, s.scenes[i % 2]);
    // The first axis varies slowest.
    EXPECT_EQ(r.choice[0], r.point / 2);
    EXPECT_EQ(r.choice[1], r.point % 2);
    const std::vector<double> sigma_n = {0.5e6, 1e6, 2e6};
    EXPECT_DOUBLE_EQ(r.config.material.sigma_n, sigma_n[r.choice[0]]);
    EXPECT_DOUBLE_EQ(r.config.material.mu_b, 0.1 * static_cast<double>(r.choice[1]));
  }
}

// sweep.realizations = N: a last axis of N consecutive seeds from the first base's, so a point's
// samples run side by side; perfect lattices and a seed axis of the user's are refused.
TEST(SweepExpand, RealizationsAreALastSeedAxis) {
  const study::Sweep s = parse(R"(
[sweep]
scenes = ["compression", "bending"]
realizations = 3
[set]
"compression.lattice" = "random"
"bending.lattice" = "random"
"imperfections.seed" = 5
[axes]
"material.mu_b" = [0.0, 0.2]
)");
  EXPECT_EQ(s.realizations, 3);
  ASSERT_EQ(s.axes.size(), 2u);
  EXPECT_EQ(s.axes[1].key, "imperfections.seed");
  ASSERT_EQ(s.runs.size(), 12u);
  for (const study::RunPoint& r : s.runs) {
    EXPECT_EQ(r.config.material.seed, 5u + r.choice[1]);
    EXPECT_DOUBLE_EQ(r.config.material.mu_b, 0.2 * static_cast<double>(r.choice[0]));
  }
  EXPECT_EQ(s.runs[2].config.material.seed, 6u);  // the next realization of point 0

  EXPECT_NE(parse_error("[sweep]\nscenes = [\"compression\"]\nrealizations = 2\n")
                .find("sweep.realizations"),
            std::string::npos);  // a perfect lattice repeats itself
  const std::string both = parse_error(
      "[sweep]\nscenes = [\"compression\"]\nrealizations = 2\n[set]\n"
      "\"compression.lattice\" = \"random\"\n[axes]\n\"imperfections.seed\" = [1, 2]\n");
  EXPECT_NE(both.find("give one"), std::string::npos) << both;
  EXPECT_NE(
      parse_error("[sweep]\nscenes = [\"compression\"]\nrealizations = 0\n").find("realizations"),
      std::string::npos);
}

TEST(SweepExpand, NoAxesIsOnePointPerScene) {
  const study::Sweep s = parse("[sweep]\nscenes = [\"bending\"]\n");
  ASSERT_EQ(s.runs.size(), 1u);
  EXPECT_EQ(s.runs[0].config.scene_name, "bending");
}

TEST_F(Sweep, BaseFilesInlineTablesAndSetCombine) {
  write("comp.toml", "[compression]\ndiameter_mm = 40.0\n[run]\ndt_fraction = 0.5\n");
  const std::string file = write("s.toml", R"(
[sweep]
scenes = ["compression", "bending"]
[base]
compression = "comp.toml"
[base.bending]
bending = { length_mm = 250.0, span_mm = 200.0 }
[set]
"material.E_GPa" = 2.0
[set.imperfections]
seed = 7
)");
  const study::Sweep s = study::load_sweep(file);
  ASSERT_EQ(s.runs.size(), 2u);
  const io::RunConfig& c = s.runs[0].config;
  EXPECT_DOUBLE_EQ(std::get<dem::CompressionScene>(c.scene).diameter, 0.040);
  EXPECT_DOUBLE_EQ(c.run.dt_fraction, 0.5);
  EXPECT_DOUBLE_EQ(c.material.youngs_modulus, 2e9);
  EXPECT_EQ(c.material.seed, 7u);
  const io::RunConfig& b = s.runs[1].config;
  EXPECT_DOUBLE_EQ(std::get<dem::BendingScene>(b.scene).length, 0.250);
  EXPECT_DOUBLE_EQ(b.material.youngs_modulus, 2e9);
  EXPECT_DOUBLE_EQ(b.run.dt_fraction, dem::RunOptions{}.dt_fraction);
  EXPECT_FALSE(s.text.empty());
}

// --section puts one rule in both scenes, over the file's own [set], and changes the fingerprint
// (a sweep table of another rule is not resumed).
TEST_F(Sweep, SectionRuleReachesBothScenes) {
  const std::string file = write("sec.toml", R"(
[sweep]
scenes = ["compression", "bending"]
[set]
"bending.section" = "nominal"
[set.compression]
section = "nominal"
)");
  const study::Sweep s = study::load_sweep(file, "envelope");
  ASSERT_EQ(s.runs.size(), 2u);
  EXPECT_EQ(std::get<dem::CompressionScene>(s.runs[0].config.scene).section,
            dem::SectionRule::Envelope);
  EXPECT_EQ(std::get<dem::BendingScene>(s.runs[1].config.scene).section,
            dem::SectionRule::Envelope);
  EXPECT_NE(s.fingerprint, study::load_sweep(file).fingerprint);
}

TEST(SweepValidate, BadFilesNameFileAndKey) {
  const std::string head = "[sweep]\nscenes = [\"compression\"]\n";
  const auto has = [](const std::string& msg, const std::string& part) {
    return msg.find(part) != std::string::npos;
  };
  // Unknown configuration key on an axis, with the suggestion of the config module.
  std::string m = parse_error(head + "[axes]\n\"material.sigma_nn_MPa\" = [1.0]\n");
  EXPECT_TRUE(has(m, "test.toml:4:")) << m;
  EXPECT_TRUE(has(m, "axes.material.sigma_nn_MPa")) << m;
  EXPECT_TRUE(has(m, "did you mean material.sigma_n_MPa")) << m;
  // Unknown key in [set] and in the sweep file itself.
  m = parse_error(head + "[set]\nrun.dt_fractio = 0.5\n");
  EXPECT_TRUE(has(m, "set.run.dt_fractio")) << m;
  m = parse_error(head + "[axis]\n\"material.mu_b\" = [0.1]\n");
  EXPECT_TRUE(has(m, "test.toml:3:")) << m;
  EXPECT_TRUE(has(m, "axis: unknown key")) << m;
  m = parse_error("[sweep]\nscenes = [\"compression\"]\nscene = \"x\"\n");
  EXPECT_TRUE(has(m, "sweep.scene")) << m;
  // Empty axis.
  m = parse_error(head + "[axes]\n\"material.mu_b\" = []\n");
  EXPECT_TRUE(has(m, "axes.material.mu_b")) << m;
  EXPECT_TRUE(has(m, "empty")) << m;
  // Wrong type and out of range, checked through the run configuration.
  m = parse_error(head + "[axes]\n\"material.mu_b\" = [0.1, \"high\"]\n");
  EXPECT_TRUE(has(m, "test.toml:4:")) << m;
  EXPECT_TRUE(has(m, "material.mu_b: expected a number")) << m;
  m = parse_error(head + "[axes]\n\"run.gravity\" = [1.5]\n");
  EXPECT_TRUE(has(m, "expected a boolean")) << m;
  m = parse_error(head + "[axes]\n\"material.mu_b\" = { from = 0.0, to = 20.0, steps = 3 }\n");
  EXPECT_TRUE(has(m, "out of range")) << m;
  EXPECT_TRUE(has(m, "material.mu_b = 20")) << m;
  // The scene is not an axis; scenes must be known and unique.
  m = parse_error(head + "[axes]\nscene = [\"bending\"]\n");
  EXPECT_TRUE(has(m, "sweep.scenes")) << m;
  EXPECT_TRUE(has(parse_error("[sweep]\nscenes = [\"compresion\"]\n"), "\"compresion\""));
  EXPECT_TRUE(has(parse_error("[sweep]\nscenes = []\n"), "non-empty"));
  EXPECT_TRUE(has(parse_error("[sweep]\nscenes = [\"bending\", \"bending\"]\n"), "twice"));
  EXPECT_TRUE(has(parse_error("[axes]\n\"material.mu_b\" = [0.1]\n"), "[sweep]"));
  // The same key given dotted and nested.
  m = parse_error(head + "[axes]\n\"material.mu_b\" = [0.1]\nmaterial.mu_b = [0.2]\n");
  EXPECT_TRUE(has(m, "twice")) << m;
}

TEST_F(Sweep, BadBaseFilesAreNamed) {
  const std::string missing = write("s.toml",
                                    "[sweep]\nscenes = [\"compression\"]\n[base]\n"
                                    "compression = \"nofile.toml\"\n");
  try {
    study::load_sweep(missing);
    FAIL() << "no error";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("nofile.toml: cannot open"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("scene compression"), std::string::npos) << e.what();
  }
  write("bad.toml", "[material]\nmu_b = -1.0\n");
  const std::string bad = write("t.toml",
                                "[sweep]\nscenes = [\"compression\"]\n[base]\n"
                                "compression = \"bad.toml\"\n");
  try {
    study::load_sweep(bad);
    FAIL() << "no error";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.toml:2:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("material.mu_b"), std::string::npos) << e.what();
  }
}

TEST_F(Sweep, CommandRejectsBadFileBeforeAnyRun) {
  const std::string file = write("s.toml", tiny_sweep("[0.0, 0.1, \"x\"]"));
  const std::string out = path("out.h5");
  EXPECT_EQ(run_icedem({"sweep", file, "--out", out, "--quiet"}), 2);
  EXPECT_FALSE(fs::exists(out));
}

TEST(SweepFingerprint, FollowsTheRunsNotTheLayout) {
  const std::string a = tiny_sweep();
  const study::Sweep s1 = parse(a);
  EXPECT_EQ(s1.fingerprint.rfind("sweep1-", 0), 0u);
  EXPECT_EQ(parse("# a comment\n" + a + "\n\n").fingerprint, s1.fingerprint);
  EXPECT_NE(parse(tiny_sweep("[0.0, 0.1, 0.2, 0.31]")).fingerprint, s1.fingerprint);
  EXPECT_NE(parse(tiny_sweep("[0.0, 0.1, 0.2]")).fingerprint, s1.fingerprint);
  std::string other_base = a;
  other_base.replace(other_base.find("40.0"), 4, "41.0");
  EXPECT_NE(parse(other_base).fingerprint, s1.fingerprint);
}

TEST_F(Sweep, ResultsDoNotDependOnJobs) {
  const study::Sweep s = parse(tiny_sweep("[0.3]"));
  const std::string one = path("jobs1.h5"), two = path("jobs2.h5");
  study::SweepOptions o;
  o.jobs = 1;
  const study::SweepSummary a = study::run_sweep(s, one, o);
  o.jobs = 2;
  const study::SweepSummary b = study::run_sweep(s, two, o);
  EXPECT_TRUE(a.complete);
  EXPECT_TRUE(b.complete);
  EXPECT_EQ(a.ran, s.runs.size());
  EXPECT_EQ(b.ran, s.runs.size());
  expect_same_table(one, two);
  // Rows are in run order, one per run, with the axis columns and resolved strengths.
  const io::TableFile t = io::TableFile::open(two);
  ASSERT_EQ(t.rows(), s.runs.size());
  const auto index = t.column_doubles("index");
  const auto mu = t.column_doubles("material.mu_b");
  const auto sn = t.column_doubles("sigma_n_b_MPa");
  const auto status = t.column_strings("status");
  const auto sigma = t.column_doubles("sigma_MPa");
  for (std::size_t i = 0; i < t.rows(); ++i) {
    EXPECT_EQ(index[i], static_cast<double>(i));
    EXPECT_EQ(status[i], "ok");
    EXPECT_GT(sigma[i], 0.0);
    EXPECT_EQ(mu[i], s.runs[i].config.material.mu_b);
    EXPECT_DOUBLE_EQ(sn[i], s.runs[i].config.material.sigma_n / 1e6);
  }
  EXPECT_EQ(t.columns()[t.column_index("sigma_MPa")].unit, "MPa");
  EXPECT_EQ(t.columns()[t.column_index("material.sigma_n_MPa")].unit, "MPa");
  EXPECT_EQ(t.spec().texts.at("sweep_toml"), s.text);
  // A second call finds everything done.
  const study::SweepSummary again = study::run_sweep(s, two, o);
  EXPECT_EQ(again.resumed, s.runs.size());
  EXPECT_EQ(again.ran, 0u);
  expect_same_table(one, two);
}

TEST_F(Sweep, KilledSweepResumesToTheSameTable) {
  const std::string text = tiny_sweep("[0.0, 0.2]");
  const std::string file = write("s.toml", text);
  const std::string reference = path("reference.h5"), out = path("killed.h5");
  const std::size_t total = parse(text).runs.size();
  ASSERT_EQ(run_icedem({"sweep", file, "--out", reference, "--jobs", "2", "--quiet"}), 0);
  ASSERT_EQ(table_rows(reference), total);

  // Kill once a few runs are in the table (polling while the sweep writes it).
  const pid_t pid = spawn({"sweep", file, "--out", out, "--jobs", "1", "--quiet"});
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  std::size_t rows = 0;
  while ((rows = table_rows(out)) < 3 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGKILL);
  EXPECT_EQ(wait_exit(pid), -SIGKILL);
  rows = table_rows(out);
  EXPECT_GE(rows, 3u);
  EXPECT_LT(rows, total) << "the sweep finished before it was killed; make it longer";

  // The runs finished before the kill, wall time included: a resume must keep them as they are.
  const io::TableFile partial = io::TableFile::open(out);
  std::vector<io::Row> kept;
  for (std::size_t i = 0; i < partial.rows(); ++i) kept.push_back(partial.row(i));

  // The same command again, with another worker count: it skips the finished runs.
  ASSERT_EQ(run_icedem({"sweep", file, "--out", out, "--jobs", "2", "--quiet"}), 0);
  const io::TableFile resumed = io::TableFile::open(out);
  ASSERT_EQ(resumed.rows(), total);
  const std::size_t ci = resumed.column_index("index");
  for (const io::Row& row : kept) {
    const auto k = static_cast<std::size_t>(std::get<std::int64_t>(row[ci]));
    EXPECT_EQ(resumed.row(k), row) << "run " << k << " was run again";
  }
  expect_same_table(reference, out);
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
}

TEST_F(Sweep, MismatchedResumeIsRefusedUnlessRestart) {
  const std::string file = write("s.toml", tiny_sweep("[0.0]"));
  const std::string out = path("out.h5");
  ASSERT_EQ(run_icedem({"sweep", file, "--out", out, "--quiet"}), 0);
  const std::size_t before = table_rows(out);

  // The same file with a changed axis: refused, the table untouched.
  write("s.toml", tiny_sweep("[0.1]"));
  const study::Sweep changed = study::load_sweep(file);
  try {
    study::run_sweep(changed, out);
    FAIL() << "a changed sweep resumed";
  } catch (const io::TableMismatch& e) {
    EXPECT_NE(std::string(e.what()).find("--restart"), std::string::npos) << e.what();
  }
  EXPECT_EQ(run_icedem({"sweep", file, "--out", out, "--quiet"}), 2);
  EXPECT_EQ(table_rows(out), before);
  EXPECT_EQ(io::TableFile::open(out).column_doubles("mu_b").front(), 0.0);

  // --restart discards it and runs the new sweep.
  EXPECT_EQ(run_icedem({"sweep", file, "--out", out, "--quiet", "--restart"}), 0);
  const io::TableFile t = io::TableFile::open(out);
  EXPECT_EQ(t.fingerprint(), changed.fingerprint);
  EXPECT_EQ(t.column_doubles("mu_b").front(), 0.1);
}

TEST_F(Sweep, AnalyzeCommandPrintsOneJsonObject) {
  const std::string file = write("s.toml", tiny_sweep("[0.0, 0.2]"));
  const std::string out = path("out.h5"), json = path("out.json");
  ASSERT_EQ(run_icedem({"sweep", file, "--out", out, "--quiet"}), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(json.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, STDOUT_FILENO);
    ::execl(ICEDEM_BINARY, ICEDEM_BINARY, "analyze", out.c_str(), "--json", nullptr);
    ::_exit(127);
  }
  ASSERT_EQ(wait_exit(pid), 0);
  std::ifstream in(json);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.front(), '{');
  EXPECT_EQ(text.find('\n'), text.size() - 1);  // one line, one object
  for (const char* key :
       {"\"eq12\": {\"slope\": ", "\"eq13\": {\"slope\": ", "\"eq14\": {\"slope\": ",
        "\"intercept\"", "\"r2\"", "\"runs\": 16", "\"failed\": 0"})
    EXPECT_NE(text.find(key), std::string::npos) << key << " in " << text;
  EXPECT_EQ(run_icedem({"analyze", file}), 2);  // not a table
}
