// `icedem run` end to end (the built binary): the JSON contract, the HDF5 + XDMF output, and
// bad input / divergence: exit 2 or 3 with a message naming the file, key or step, and no
// result file left behind.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "tests/cli.h"

namespace {

namespace fs = std::filesystem;

const fs::path kExamples = fs::path(ICEDEM_SOURCE_DIR) / "examples";
const std::string kSmall = " --set compression.diameter_mm=40";

fs::path dir() {
  static const fs::path d = cli::temp_dir("test_run_cli");
  return d;
}

fs::path write(const std::string& name, const std::string& text) {
  const fs::path p = dir() / name;
  std::ofstream(p) << text;
  return p;
}

TEST(RunCli, JsonHasTheContractKeys) {
  const cli::Output o =
      cli::icedem("run " + (kExamples / "compression.toml").string() + kSmall + " --json", dir());
  ASSERT_EQ(o.code, 0) << o.err;
  for (const char* key :
       {"scene", "peak_stress_MPa", "strain_at_peak", "deflection_at_peak_mm", "modulus_GPa",
        "sample_modulus_GPa", "particles", "bonds", "broken_tension", "broken_shear", "steps",
        "dt_s", "wall_s", "status", "section", "section_width_mm", "section_height_mm",
        "loading_speed_m_s", "approach_speed_m_s"})
    EXPECT_NE(o.out.find(std::string("\"") + key + "\":"), std::string::npos)
        << key << " in " << o.out;
  // Exactly one JSON object on stdout.
  EXPECT_EQ(o.out.find('{'), 0u);
  EXPECT_EQ(o.out.find('{', 1), std::string::npos);
  EXPECT_EQ(o.out.find("nan"), std::string::npos);
}

// examples/confined.toml runs a confined prism (docs/model.md 5.8): the JSON reports the side
// stress reached at the peak, its target R sigma_1 and the servo's error; the unconfined run has
// them null.
TEST(RunCli, ConfinedExampleReportsTheSideStressAndTheServoError) {
  const cli::Output o = cli::icedem(
      "run " + (kExamples / "confined.toml").string() + kSmall + " --json --quiet", dir());
  ASSERT_EQ(o.code, 0) << o.err;
  for (const char* key :
       {"confining_stress_at_peak_MPa", "confining_target_at_peak_MPa", "servo_error"}) {
    const size_t at = o.out.find(std::string("\"") + key + "\": ");
    ASSERT_NE(at, std::string::npos) << key << " in " << o.out;
    EXPECT_NE(o.out.compare(at + std::string(key).size() + 4, 4, "null"), 0) << key << o.out;
  }
  const cli::Output u =
      cli::icedem("run " + (kExamples / "compression.toml").string() + kSmall + " --json", dir());
  ASSERT_EQ(u.code, 0) << u.err;
  EXPECT_NE(u.out.find("\"servo_error\": null"), std::string::npos) << u.out;
}

// --section puts one rule in both scenes; the JSON names it with the two sides it divided by.
TEST(RunCli, SectionOptionReachesTheRunAndItsJson) {
  for (const char* scene : {"compression", "bending"}) {
    const cli::Output o =
        cli::icedem("run " + (kExamples / (std::string(scene) + ".toml")).string() + kSmall +
                        " --set bending.diameter_mm=30 --set bending.length_mm=250"
                        " --set bending.span_mm=200 --section nominal --json --quiet",
                    dir());
    ASSERT_EQ(o.code, 0) << o.err;
    EXPECT_NE(o.out.find("\"section\": \"nominal\""), std::string::npos) << o.out;
    const bool comp = std::string(scene) == "compression";
    EXPECT_NE(o.out.find(comp ? "\"section_width_mm\": 100," : "\"section_width_mm\": 52,"),
              std::string::npos)
        << o.out;
    EXPECT_NE(o.out.find(comp ? "\"section_height_mm\": 75," : "\"section_height_mm\": 60,"),
              std::string::npos)
        << o.out;
  }
  EXPECT_EQ(
      cli::icedem("run " + (kExamples / "compression.toml").string() + " --section middle", dir())
          .code,
      2);
}

// --realizations N: N random packings (seeds seed ... seed + N - 1); the JSON's strength is their
// mean, with the standard deviation and the standard error of the mean beside it, and the
// packing's porosity and coordination of the first one.
TEST(RunCli, RealizationsReportTheEnsembleMeanAndItsErrors) {
  const std::string tiny =
      " --set compression.lattice=\"random\" --set compression.diameter_mm=12"
      " --set compression.a1_mm=48 --set compression.a2_mm=48 --set compression.height_mm=72";
  const std::string base =
      "run " + (kExamples / "compression.toml").string() + tiny + " --json --quiet";
  const cli::Output o = cli::icedem(base + " --realizations 3", dir());
  ASSERT_EQ(o.code, 0) << o.err;
  const double mean = cli::json_number(o.out, "peak_stress_MPa");
  const double sd = cli::json_number(o.out, "peak_stress_sd_MPa");
  EXPECT_EQ(cli::json_number(o.out, "realizations"), 3);
  EXPECT_NEAR(cli::json_number(o.out, "peak_stress_sem_MPa"), sd / std::sqrt(3.0),
              1e-9 * sd + 1e-12);
  EXPECT_GT(sd, 0);  // different packings, different strengths
  for (const char* key : {"porosity", "coordination", "fabric_anisotropy"})
    EXPECT_NE(o.out.find(std::string("\"") + key + "\":"), std::string::npos) << key;
  // The packing's fill and its bisection: dense, and reached in a handful of quenches.
  EXPECT_NEAR(cli::json_number(o.out, "solid_fraction"), 1 - cli::json_number(o.out, "porosity"),
              1e-12);
  EXPECT_GT(cli::json_number(o.out, "packing_draw_fraction"), 0.5);
  EXPECT_GE(cli::json_number(o.out, "packing_trials"), 5);
  EXPECT_GT(cli::json_number(o.out, "packing_fire_iterations"), 0);
  // The mean is that of the three single runs.
  double sum = 0;
  for (int seed : {1, 2, 3})
    sum += cli::json_number(
        cli::icedem(base + " --set imperfections.seed=" + std::to_string(seed), dir()).out,
        "peak_stress_MPa");
  EXPECT_NEAR(mean, sum / 3, 1e-9 * mean);
  // A perfect lattice repeats itself: refused, naming the remedy.
  const cli::Output lattice = cli::icedem(
      "run " + (kExamples / "compression.toml").string() + kSmall + " --realizations 2", dir());
  EXPECT_EQ(lattice.code, 2);
  EXPECT_NE(lattice.err.find("random"), std::string::npos) << lattice.err;
}

// A random sample's packing prints its trials on stderr (apps/common.h): the first, and the last
// with the draw fraction the JSON reports; --quiet prints none.
TEST(RunCli, RandomPackingTrialsOnStderr) {
  const std::string tiny =
      " --set compression.lattice=\"random\" --set compression.diameter_mm=12"
      " --set compression.a1_mm=48 --set compression.a2_mm=48 --set compression.height_mm=72"
      " --set run.max_steps=200";
  const std::string base = "run " + (kExamples / "compression.toml").string() + tiny + " --json";
  const cli::Output o = cli::icedem(base, dir());
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.err.find("run compression: packing trial 1: draw 0.5000, relaxed in "),
            std::string::npos)
      << o.err;
  char packed[64];
  std::snprintf(packed, sizeof packed, "; packed at draw %.4f\n",
                cli::json_number(o.out, "packing_draw_fraction"));
  EXPECT_NE(o.err.find(packed), std::string::npos) << packed << " in " << o.err;
  EXPECT_EQ(o.err.find("so far; packed"), std::string::npos) << o.err;  // only at the end
  EXPECT_EQ(cli::icedem(base + " --quiet", dir()).err.find("packing"), std::string::npos);
}

TEST(RunCli, OutWritesHdf5AndXdmf) {
  const fs::path out = dir() / "run.h5";
  const cli::Output o =
      cli::icedem("run " + (kExamples / "compression.toml").string() + kSmall +
                      " --set output.snapshot_every=500 --out " + out.string() + " --quiet",
                  dir());
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_TRUE(fs::exists(out));
  fs::path xmf = out;
  xmf.replace_extension(".xmf");
  EXPECT_TRUE(fs::exists(xmf));
  EXPECT_NE(cli::read_file(xmf).find("run.h5:/snapshots"), std::string::npos);
}

struct BadInput {
  std::string name, text, set, expect;  // expect: a phrase the message must hold
};

TEST(RunCli, BadInputExits2NamingTheProblemAndWritesNothing) {
  const std::vector<BadInput> cases = {
      {"missing", "", "", "missing.toml"},
      {"malformed", "[material\nE_GPa = 1", "", "malformed.toml"},
      {"unknown_key", "[material]\nE_GPA = 1.0\n", "", "material.E_GPA"},
      {"wrong_type", "[material]\nE_GPa = \"one\"\n", "", "material.E_GPa"},
      {"out_of_range", "[material]\nmu_b = -1\n", "",
       "material.mu_b = -1 is out of range (allowed: [0, 10])"},
      {"bad_set", "", " --set material.nope=1", "material.nope"},
      {"bad_set_value", "", " --set run.dt_fraction=2", "run.dt_fraction"},
  };
  for (const BadInput& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path file = c.name == "missing" ? dir() / "missing.toml"
                          : c.text.empty()    ? kExamples / "compression.toml"
                                              : write(c.name + ".toml", c.text);
    const fs::path out = dir() / (c.name + ".h5");
    const cli::Output o =
        cli::icedem("run " + file.string() + c.set + " --out " + out.string(), dir());
    EXPECT_EQ(o.code, 2) << o.err;
    EXPECT_NE(o.err.find(c.expect), std::string::npos) << o.err;
    EXPECT_FALSE(fs::exists(out));
  }
}

TEST(RunCli, DivergedRunExits3NamingTheStepAndWritesNothing) {
  const fs::path out = dir() / "diverged.h5";
  const cli::Output o =
      cli::icedem("run " + (kExamples / "compression.toml").string() + kSmall +
                      " --set run.allow_overcritical=true --set run.dt_fraction=1.5 --json --out " +
                      out.string(),
                  dir());
  EXPECT_EQ(o.code, 3) << o.err;
  EXPECT_NE(o.out.find("\"status\": \"diverged\""), std::string::npos) << o.out;
  EXPECT_EQ(o.out.find("nan"), std::string::npos) << o.out;
  EXPECT_NE(o.err.find("diverged at step"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(out));
  fs::path xmf = out;
  EXPECT_FALSE(fs::exists(xmf.replace_extension(".xmf")));
}

}  // namespace
