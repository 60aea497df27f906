// io/config: TOML run configuration. Defaults come from the dem structs, the example files
// cannot drift from the descriptor tables, to_toml round-trips exactly, and every bad input
// names its file (or --set), its key, its value and the allowed range.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <set>
#include <string>

#include "io/config.h"
#include "io/toml_text.h"

namespace {

const std::string kExamples = std::string(ICEDEM_SOURCE_DIR) + "/examples/";

toml::table parse(const std::string& text, const std::string& file = "test.toml") {
  return toml::parse(text, file);
}

io::RunConfig parse_text(const std::string& text) {
  return io::parse_config(parse(text), "test.toml");
}

// The ConfigError that parsing text throws (fails the test when none is thrown).
io::ConfigError error_of(const std::string& text) {
  try {
    parse_text(text);
  } catch (const io::ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no ConfigError for:\n" << text;
  return io::ConfigError("", "", "");
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

const dem::CompressionScene& compression(const io::RunConfig& c) {
  return std::get<dem::CompressionScene>(c.scene);
}
const dem::BendingScene& bending(const io::RunConfig& c) {
  return std::get<dem::BendingScene>(c.scene);
}

std::string temp_file(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("icedem_test_config_" + name);
  std::ofstream(path) << text;
  return path.string();
}

}  // namespace

TEST(Config, DescriptorTablesAgreeWithDemValidate) {
  const auto problems = io::detail::descriptor_problems();
  for (const auto& p : problems) ADD_FAILURE() << p;
}

TEST(Config, EmptyFileTakesTheStructDefaults) {
  const io::RunConfig c = parse_text("");
  EXPECT_EQ(c.scene_name, "compression");
  ASSERT_TRUE(std::holds_alternative<dem::CompressionScene>(c.scene));
  EXPECT_TRUE(c == io::default_config("compression"));
  const dem::Material m;
  EXPECT_EQ(c.material.youngs_modulus, m.youngs_modulus);
  EXPECT_EQ(c.material.sigma_n, m.sigma_n);
  EXPECT_EQ(c.material.seed, m.seed);
  EXPECT_EQ(c.run.max_steps, dem::RunOptions{}.max_steps);
  EXPECT_EQ(compression(c).height, dem::CompressionScene{}.height);

  const io::RunConfig b = parse_text("scene = \"bending\"");
  ASSERT_TRUE(std::holds_alternative<dem::BendingScene>(b.scene));
  EXPECT_EQ(b.scene_name, "bending");
  EXPECT_TRUE(b == io::default_config("bending"));
  EXPECT_FALSE(b == c);
}

TEST(Config, FileUnitsConvertToSiExactly) {
  // The decimal literal in mm or MPa gives the same double as the SI literal in C++.
  const io::RunConfig c = parse_text(
      "[compression]\nheight_mm = 228.6\ndiameter_mm = 20\n"
      "[material]\nsigma_n_MPa = 0.74\nE_GPa = 1.3\n[run]\nmax_displacement_mm = 0.1\n");
  EXPECT_EQ(compression(c).height, 0.2286);
  EXPECT_EQ(compression(c).diameter, 0.020);
  EXPECT_EQ(c.material.sigma_n, 0.74e6);
  EXPECT_EQ(c.material.youngs_modulus, 1.3e9);
  EXPECT_EQ(c.run.max_displacement, 1e-4);
}

TEST(Config, EachExampleParsesToTheDefaultsOfItsScene) {
  for (const std::string scene : {"compression", "bending"}) {
    SCOPED_TRACE(scene);
    const io::RunConfig c = io::load_config(kExamples + scene + ".toml");
    EXPECT_EQ(c.scene_name, scene);
    EXPECT_TRUE(c == io::default_config(scene));
  }
}

// Compares an example file with the text it must hold (or writes it, when updating).
void check_example(const std::string& path, const std::string& expected, bool update) {
  {
    if (update) std::ofstream(path, std::ios::binary) << expected;
    std::ifstream in(path, std::ios::binary);
    const std::string actual((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
    EXPECT_EQ(actual, expected) << path << " is stale; regenerate it with ICEDEM_UPDATE_EXAMPLES=1";
  }
}

// The examples are to_toml() of the defaults, comments included, so that no default, range or
// doc line can drift from the descriptor tables. After changing those, regenerate them with
//   ICEDEM_UPDATE_EXAMPLES=1 tests/test_config --gtest_filter=Config.ExamplesAreTheWrittenDefaults
TEST(Config, ExamplesAreTheWrittenDefaults) {
  const bool update = std::getenv("ICEDEM_UPDATE_EXAMPLES") != nullptr;
  for (const std::string scene : {"compression", "bending"}) {
    const std::string path = kExamples + scene + ".toml";
    const std::string expected = io::to_toml(io::default_config(scene));
    check_example(path, expected, update);
  }
  // The random-packing example: the compression defaults but for the packing, the protocol and
  // the stop. At the paper's loading speed under the two-speed protocol a random packing's
  // sigma_c is 4 % above its value at an eighth of it; the balanced loading with that speed as
  // its top is within 1 %. The paced approach at f = 2 up to the paper's approach speed keeps
  // the modulus, which a constant 0.05 m/s lowers by a quarter, and the run stops once the load
  // is down to 0.7 of the peak: 3.1 times fewer steps than the two-speed protocol at an eighth
  // of the paper's speeds for the same strength within 1 % (docs/model.md 5.7).
  io::RunConfig random = io::default_config("compression");
  auto& c = std::get<dem::CompressionScene>(random.scene);
  c.lattice = dem::Lattice::Random;
  c.diameter = 0.010;
  c.loading_protocol = dem::LoadingProtocol::Paced;
  c.rate_per_period = 2;
  random.run.stop_fraction = 0.7;
  check_example(kExamples + "compression_random.toml", io::to_toml(random), update);
  io::RunConfig beam = io::default_config("bending");
  auto& b = std::get<dem::BendingScene>(beam.scene);
  b.lattice = dem::Lattice::Random;
  b.diameter = 0.008;
  // No fast approach: the nose meets the rough top of a random packing at one sphere, and an
  // approach at 0.05 m/s breaks it there by impact (docs/model.md 5.5).
  b.approach_speed = b.loading_speed;
  // The random example: the balanced protocol with the lattice's loading speed as its top, the
  // nose slowed whenever the out-of-balance forces exceed 0.005 of the load: within 0.3 % of a
  // beam at an eighth of that speed, in 5 times fewer steps (docs/model.md 5.7).
  io::RunConfig beam_balanced = beam;
  auto& bb = std::get<dem::BendingScene>(beam_balanced.scene);
  bb.loading_protocol = dem::LoadingProtocol::Balanced;
  bb.unbalanced_ratio = 0.005;
  check_example(kExamples + "bending_random.toml", io::to_toml(beam_balanced), update);
  // At a constant speed a random beam needs a quarter of the lattice's: at the paper's its
  // sigma_f is 7-11 % above its value at a quarter of it, which is within 0.5 % of an eighth
  // (docs/performance.md section 5).
  io::RunConfig beam_slow = beam;
  auto& bs = std::get<dem::BendingScene>(beam_slow.scene);
  bs.loading_speed /= 4;
  bs.approach_speed /= 4;
  // The Bohai field specimens (docs/model.md 8): 100 x 100 x 250 mm prisms and 75 x 75 x 500 mm
  // beams on a 400 mm span, random packings at h / D = 10, at the random examples' speeds.
  io::RunConfig prism = random;
  auto& p = std::get<dem::CompressionScene>(prism.scene);
  p.a1 = p.a2 = 0.100;
  p.height = 0.250;
  p.spheres_across = 10;
  p.resolve_diameter();
  check_example(kExamples + "compression_bohai.toml", io::to_toml(prism), update);
  io::RunConfig field_beam = beam_slow;
  auto& f = std::get<dem::BendingScene>(field_beam.scene);
  f.width = f.height = 0.075;
  f.span = 0.400;
  f.spheres_across = 10;
  f.resolve_diameter();
  check_example(kExamples + "bending_bohai.toml", io::to_toml(field_beam), update);
  // Confined compression (docs/model.md 5.8): the lattice prism at the smallest confinement
  // ratio of Richter-Menge's triaxial tests, sigma_2 / sigma_1 = 0.25 (datasets/confined).
  io::RunConfig confined = io::default_config("compression");
  std::get<dem::CompressionScene>(confined.scene).confinement = dem::Confinement::Ratio;
  check_example(kExamples + "confined.toml", io::to_toml(confined), update);
}

TEST(Config, SpheresAcrossReplacesTheDiameterInBothScenes) {
  // One key per scene sets h / D; io::resolution_overrides writes both.
  const std::vector<std::string> o = io::resolution_overrides(15);
  ASSERT_EQ(o.size(), 2u);
  EXPECT_EQ(o[0], "compression.spheres_across=15");
  EXPECT_EQ(o[1], "bending.spheres_across=15");
  EXPECT_TRUE(io::resolution_overrides(0).empty());
  const io::RunConfig c = parse_text("[compression]\ndiameter_mm = 20\nspheres_across = 15");
  EXPECT_DOUBLE_EQ(std::get<dem::CompressionScene>(c.scene).diameter, 0.075 / 15);
  const io::RunConfig b = parse_text(
      "scene = \"bending\"\n[bending]\nwidth_mm = 75\nheight_mm = 75\nspheres_across = 20");
  EXPECT_DOUBLE_EQ(std::get<dem::BendingScene>(b.scene).diameter, 0.075 / 20);
  EXPECT_TRUE(io::as_written(b) == b);  // the written diameter is the resolved one
}

TEST(Config, EveryKnownKeyIsInEachExample) {
  for (const std::string scene : {"compression", "bending"}) {
    SCOPED_TRACE(scene);
    const toml::table t = io::read_toml_file(kExamples + scene + ".toml");
    for (const auto& key : io::known_keys())
      EXPECT_TRUE(t.at_path(key).node() != nullptr) << key << " missing";
  }
}

TEST(Config, KnownKeys) {
  const auto keys = io::known_keys();
  EXPECT_EQ(keys.back(), "scene");
  EXPECT_EQ(std::set<std::string>(keys.begin(), keys.end()).size(), keys.size());
  EXPECT_EQ(keys.size(), 14u + 22u + 22u + 15u + 1u);
  for (const char* k : {"material.sigma_n_MPa", "imperfections.seed", "compression.diameter_mm",
                        "bending.section", "run.damping", "output.snapshot_every", "scene"})
    EXPECT_TRUE(io::is_known_key(k)) << k;
  for (const char* k : {"material", "sigma_n_MPa", "material.sigma_n", "run.snapshot_every", ""})
    EXPECT_FALSE(io::is_known_key(k)) << k;
}

TEST(Config, RoundTripOfDefaults) {
  for (const std::string scene : {"compression", "bending"}) {
    const io::RunConfig c = io::default_config(scene);
    const std::string text = io::to_toml(c);
    EXPECT_TRUE(io::parse_config(parse(text), "to_toml") == c) << text;
    // Every key is written, the inactive scene's section included.
    const toml::table t = parse(text);
    for (const auto& key : io::known_keys()) EXPECT_TRUE(t.at_path(key).node() != nullptr) << key;
  }
}

TEST(Config, RoundTripOfAwkwardValuesIsExact) {
  io::RunConfig c = io::default_config("bending");
  c.material.youngs_modulus = 1.0e9 / 3.0;
  c.material.density = 900 + 0.1 + 0.2;  // not representable exactly
  c.material.sigma_n = std::nextafter(0.74e6, 1e9);
  c.material.sigma_s = 123456.789e-3;
  c.material.mu_b = 1e-7 * dem::kPi;
  c.material.bond_radius = dem::BondRadiusRule::Mean;
  c.material.weibull_modulus = 7.5;
  c.material.seed = 9'000'000'000'000'000'000ull;
  auto& b = std::get<dem::BendingScene>(c.scene);
  b.diameter = 0.016 / 3.0;
  b.span = 0.4 * (1 + 1e-15);
  b.stacking = dem::BendingStacking::Height;
  b.section = dem::SectionRule::Tributary;
  b.lattice = dem::Lattice::FCC;
  c.run.damping = dem::Damping::None;
  c.run.gravity = true;
  c.run.allow_overcritical = true;
  c.run.dt_fraction = 1.15;
  c.run.max_steps = 1'234'567'890'123;
  c.run.snapshot_every = 1000;
  c.run.max_displacement = 1e-3 / 7.0;
  EXPECT_TRUE(io::parse_config(parse(io::to_toml(c)), "to_toml") == c) << io::to_toml(c);

  // Random file values with 17 significant digits: read, written, read again, exactly.
  std::mt19937_64 rng(12345);
  const auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  const auto f = [](double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return std::string(buf);
  };
  for (int i = 0; i < 300; ++i) {
    const std::string text =
        std::string(i % 2 ? "scene = \"bending\"\n" : "") +
        "[material]\nE_GPa = " + f(uniform(0.1, 10)) + "\nsigma_n_MPa = " + f(uniform(0.01, 10)) +
        "\nsigma_s_MPa = " + f(uniform(0.01, 10)) + "\nmu_b = " + f(uniform(0, 1)) +
        "\n[compression]\ndiameter_mm = " + f(uniform(10, 30)) +
        "\nheight_mm = " + f(uniform(100, 300)) + "\n[bending]\nspan_mm = " + f(uniform(100, 450)) +
        "\nnose_radius_mm = " + f(uniform(1, 50)) +
        "\n[run]\nmax_displacement_mm = " + f(uniform(0, 100)) + "\n";
    const io::RunConfig r = parse_text(text);
    ASSERT_TRUE(io::parse_config(parse(io::to_toml(r)), "to_toml") == r) << text;
  }
}

TEST(Config, ValuesSetInCodeAreWrittenToTheNearestFileValue) {
  // A double in MPa cannot hold every double in Pa: as_written() gives the value the file holds,
  // at most a couple of ulps away, and that one round-trips exactly.
  std::mt19937_64 rng(7);
  const auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  for (int i = 0; i < 200; ++i) {
    io::RunConfig c = io::default_config("compression");
    c.material.sigma_n = uniform(1e4, 1e7);
    c.material.youngs_modulus = uniform(1e8, 1e10);
    std::get<dem::CompressionScene>(c.scene).diameter = uniform(0.01, 0.03);
    const io::RunConfig w = io::as_written(c);
    EXPECT_NEAR(w.material.sigma_n, c.material.sigma_n, 4e-16 * c.material.sigma_n);
    EXPECT_NEAR(w.material.youngs_modulus, c.material.youngs_modulus,
                4e-16 * c.material.youngs_modulus);
    EXPECT_NEAR(compression(w).diameter, compression(c).diameter, 4e-16 * compression(c).diameter);
    EXPECT_TRUE(io::as_written(w) == w);
  }
}

TEST(Config, OverridesOfNumberBoolStringAndScene) {
  toml::table t = io::read_toml_file(kExamples + "compression.toml");
  io::apply_override(t, "material.sigma_n_MPa=1.5");
  io::apply_override(t, "run.dt_fraction = 1");  // an integer for a float key means 1.0
  io::apply_override(t, "run.gravity=true");
  io::apply_override(t, "run.damping=viscous");  // a bare word is a string
  io::apply_override(t, "compression.lattice=\"fcc\"");
  io::apply_override(t, "run.max_steps=1000");
  io::apply_override(t, "run.max_steps=2000");  // the last one wins
  io::RunConfig c = io::parse_config(t, "compression.toml");
  EXPECT_EQ(c.material.sigma_n, 1.5e6);
  EXPECT_EQ(c.run.dt_fraction, 1.0);
  EXPECT_TRUE(c.run.gravity);
  EXPECT_EQ(c.run.damping, dem::Damping::Viscous);
  EXPECT_EQ(compression(c).lattice, dem::Lattice::FCC);
  EXPECT_EQ(c.run.max_steps, 2000);

  io::apply_override(t, "scene=bending");
  io::apply_override(t, "bending.span_mm=300");
  c = io::parse_config(t, "compression.toml");
  EXPECT_EQ(c.scene_name, "bending");
  EXPECT_EQ(bending(c).span, 0.3);
  EXPECT_EQ(bending(c).length, dem::BendingScene{}.length);
  EXPECT_EQ(c.material.sigma_n, 1.5e6);  // the material survives the scene switch

  const io::RunConfig l = io::load_config(kExamples + "bending.toml",
                                          {"bending.section=envelope", "imperfections.seed=42"});
  EXPECT_EQ(bending(l).section, dem::SectionRule::Envelope);
  EXPECT_EQ(l.material.seed, 42u);
}

TEST(Config, SetValueForSweeps) {
  toml::table t;
  io::set_value(t, "material.mu_b", toml::value<double>(0.3));
  io::set_value(t, "scene", toml::value<std::string>("bending"));
  const io::RunConfig c = io::parse_config(t, "sweep");
  EXPECT_EQ(c.material.mu_b, 0.3);
  EXPECT_EQ(c.scene_name, "bending");
  EXPECT_THROW(io::set_value(t, "material.mu_bb", toml::value<double>(0.3)), io::ConfigError);
}

TEST(Config, UnknownKeyInFileNamesFileKeyAndSuggestion) {
  io::ConfigError e = error_of("[material]\nE_GPa = 1.0\nsigma_nn_MPa = 1.0\n");
  EXPECT_EQ(e.file, "test.toml");
  EXPECT_EQ(e.key, "material.sigma_nn_MPa");
  EXPECT_EQ(e.line, 3);
  EXPECT_TRUE(contains(e.what(), "test.toml:3:")) << e.what();
  EXPECT_TRUE(contains(e.what(), "did you mean material.sigma_n_MPa")) << e.what();

  // Every unknown key is listed at once.
  e = error_of("[material]\nsigma_nn_MPa = 1.0\n[run]\ndampng = \"local\"\n[materail]\nmu = 1\n");
  for (const char* part : {"material.sigma_nn_MPa", "run.dampng", "did you mean run.damping",
                           "materail", "did you mean material?"})
    EXPECT_TRUE(contains(e.what(), part)) << part << " not in: " << e.what();

  // A key in the wrong section finds its own section.
  e = error_of("[material]\nseed = 3\n");
  EXPECT_TRUE(contains(e.what(), "did you mean imperfections.seed")) << e.what();
  e = error_of("scen = \"bending\"\n");
  EXPECT_TRUE(contains(e.what(), "did you mean scene")) << e.what();
}

TEST(Config, UnknownKeyViaSetNamesSourceAndKey) {
  toml::table t;
  try {
    io::apply_override(t, "run.dampng=local");
    FAIL() << "no error";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(e.file, "--set");
    EXPECT_EQ(e.key, "run.dampng");
    EXPECT_TRUE(contains(e.what(), "--set: run.dampng: unknown key")) << e.what();
    EXPECT_TRUE(contains(e.what(), "did you mean run.damping")) << e.what();
  }
  try {
    io::apply_override(t, "compression.diameter=10", "sweep.toml");
    FAIL() << "no error";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(e.file, "sweep.toml");
    EXPECT_TRUE(contains(e.what(), "did you mean compression.diameter_mm")) << e.what();
  }
  EXPECT_THROW(io::apply_override(t, "run.dt_fraction"), io::ConfigError);  // no '='
  EXPECT_THROW(io::apply_override(t, "material=3"), io::ConfigError);       // a section
  EXPECT_THROW(io::load_config(kExamples + "bending.toml", {"bending.spam_mm=3"}), io::ConfigError);
}

TEST(Config, WrongTypeNamesKeyExpectedAndGot) {
  struct Case {
    const char* text;
    const char* key;
    const char* expected;
    const char* got;
  };
  const Case cases[] = {
      {"[compression]\ndiameter_mm = \"20\"", "compression.diameter_mm", "a number in mm",
       "a string"},
      {"[run]\nmax_steps = 1.5", "run.max_steps", "an integer", "a floating-point number"},
      {"[output]\nsnapshot_every = 1e3", "output.snapshot_every", "an integer", "a floating-point"},
      {"[run]\ngravity = 1", "run.gravity", "a boolean", "an integer"},
      {"[compression]\nlattice = 3", "compression.lattice", "a string, one of \"hcp\" | \"fcc\"",
       "an integer"},
      {"[material]\nmu = [0.1, 0.2]", "material.mu", "a number", "an array"},
      {"material = 3", "material", "a table", "an integer"},
      {"scene = 2", "scene", "a string", "an integer"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    const io::ConfigError e = error_of(c.text);
    EXPECT_EQ(e.file, "test.toml");
    EXPECT_EQ(e.key, c.key);
    EXPECT_TRUE(contains(e.detail, std::string("expected ") + c.expected)) << e.what();
    EXPECT_TRUE(contains(e.detail, std::string("got ") + c.got)) << e.what();
  }
  // A value not in a closed set.
  const io::ConfigError e = error_of("[run]\ndamping = \"cundall\"");
  EXPECT_TRUE(contains(e.what(), "run.damping = \"cundall\" is not allowed")) << e.what();
  EXPECT_TRUE(contains(e.what(), "\"local\" | \"viscous\" | \"none\"")) << e.what();
  EXPECT_TRUE(contains(error_of("scene = \"shear\"").what(), "\"compression\" | \"bending\""));
}

TEST(Config, OutOfRangeNamesFileKeyValueAndRange) {
  struct Case {
    const char* text;
    const char* message;  // key = value is out of range (allowed: range)
  };
  const Case cases[] = {
      {"[compression]\ndiameter_mm = -3",
       "compression.diameter_mm = -3 is out of range (allowed: [0.1, 1000) mm)"},
      {"[bending]\nsupport_radius_mm = -1",
       "bending.support_radius_mm = -1 is out of range (allowed: (0, 1000) mm)"},
      {"[bending]\nnose_radius_mm = 0", "bending.nose_radius_mm = 0 is out of range"},
      {"[material]\ndensity_kg_m3 = -920",
       "material.density_kg_m3 = -920 is out of range (allowed: [1, 100000] kg/m^3)"},
      {"[material]\nmu = -0.1", "material.mu = -0.1 is out of range (allowed: [0, 10])"},
      {"[material]\nmu_wall = -1", "material.mu_wall = -1 is out of range (allowed: [0, 10])"},
      {"[material]\nsigma_n_MPa = 0",
       "material.sigma_n_MPa = 0 is out of range (allowed: (0, 10000] MPa)"},
      {"[material]\nsigma_s_MPa = -0.5",
       "material.sigma_s_MPa = -0.5 is out of range (allowed: (0, 10000] MPa)"},
      {"[material]\nE_GPa = 0", "material.E_GPa = 0 is out of range (allowed: [0.001, 1000] GPa)"},
      {"[material]\nkns_over_kn = 0",
       "material.kns_over_kn = 0 is out of range (allowed: (0, 1000])"},
      {"[material]\nkns_over_kn = -1",
       "material.kns_over_kn = -1 is out of range (allowed: (0, 1000])"},
      {"[imperfections]\nweibull_modulus = 0.5",
       "imperfections.weibull_modulus = 0.5 is out of range (allowed: 0 (off) or [1, 1000])"},
      {"[imperfections]\nseed = -1", "imperfections.seed = -1 is out of range (allowed: >= 0)"},
      {"[compression]\ndiameter_mm = nan", "compression.diameter_mm = nan is out of range"},
      {"[compression]\nheight_mm = inf", "compression.height_mm = inf is out of range"},
      {"[run]\ncurve_every = 0", "run.curve_every = 0 is out of range (allowed: >= 1)"},
      {"[run]\ncurve_every = 3000000000", "run.curve_every = 3000000000 is out of range"},
      {"[run]\nstop_fraction = 1", "run.stop_fraction = 1 is out of range (allowed: (0, 1))"},
      {"[compression]\nplaten_tilt_deg = 6",
       "compression.platen_tilt_deg = 6 is out of range (allowed: [0, 5])"},
      {"[bending]\nspheres_across = 1",
       "bending.spheres_across = 1 is out of range (allowed: 0 (off) or [2, 200])"},
      // Cross-field rules come from dem's validate(), restated in file units and keys.
      {"[bending]\nspan_mm = 600",
       "bending.span_mm = 600 is out of range (allowed: (0, length_mm) mm)"},
      {"[run]\ndt_fraction = 1.2", "run.dt_fraction = 1.2 is out of range (allowed: (0, 1]"},
      {"[bending]\ntaper_from_utilization = 0.9\ntaper_to_utilization = 0.8",
       "bending.taper_from_utilization = 0.9 is out of range (allowed: (0, "
       "taper_to_utilization]"},
      {"[compression]\ntaper_to_utilization = 1.5",
       "compression.taper_to_utilization = 1.5 is out of range (allowed: (0, 1])"},
      {"[compression]\ndiameter_mm = 0.5", "compression.diameter_mm = 0.5 is out of range"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    const io::ConfigError e = error_of(c.text);
    EXPECT_EQ(e.file, "test.toml");
    EXPECT_TRUE(contains(e.what(), c.message)) << e.what();
    EXPECT_TRUE(contains(e.what(), "test.toml:2:")) << e.what();
  }
  // The inactive scene's section is checked too.
  EXPECT_TRUE(contains(error_of("scene = \"compression\"\n[bending]\ndiameter_mm = -1").what(),
                       "bending.diameter_mm = -1"));
  // dt_fraction above 1 is allowed when forced.
  EXPECT_EQ(parse_text("[run]\ndt_fraction = 1.2\nallow_overcritical = true").run.dt_fraction, 1.2);
}

TEST(Config, ErrorInOverriddenValueNamesSet) {
  try {
    io::load_config(kExamples + "compression.toml", {"compression.diameter_mm=-3"});
    FAIL() << "no error";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(e.file, "--set");
    EXPECT_EQ(e.key, "compression.diameter_mm");
    EXPECT_TRUE(contains(e.what(),
                         "--set: compression.diameter_mm: compression.diameter_mm = -3 "
                         "is out of range"))
        << e.what();
  }
  try {
    io::load_config(kExamples + "compression.toml", {"run.max_steps=lots"});
    FAIL() << "no error";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(e.file, "--set");
    EXPECT_TRUE(contains(e.what(), "expected an integer, got a string (\"lots\")")) << e.what();
  }
}

TEST(Config, MalformedTomlNamesLineAndColumn) {
  const std::string path =
      temp_file("malformed.toml", "scene = \"bending\"\n[material\nE_GPa = 1\n");
  try {
    io::read_toml_file(path);
    FAIL() << "no error";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(e.file, path);
    EXPECT_EQ(e.line, 2);
    EXPECT_GT(e.column, 0);
    EXPECT_TRUE(contains(e.what(), path + ":2:")) << e.what();
    EXPECT_TRUE(contains(e.what(), "syntax error")) << e.what();
  }
  const std::string dup = temp_file("duplicate.toml", "[run]\ngravity = true\ngravity = false\n");
  try {
    io::load_config(dup);
    FAIL() << "no error";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(e.line, 3) << e.what();
  }
  std::filesystem::remove(path);
  std::filesystem::remove(dup);
}

TEST(Config, MissingFileNamesThePath) {
  const std::string path = "/nonexistent/icedem/config.toml";
  try {
    io::load_config(path);
    FAIL() << "no error";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(e.file, path);
    EXPECT_TRUE(contains(e.what(), path + ": cannot open")) << e.what();
  }
  EXPECT_THROW(io::read_toml_file(std::filesystem::temp_directory_path().string()),
               io::ConfigError);
}

// toml++ 3.3 reaches undefined behaviour on some non-ASCII bytes outside strings (fuzz/regressions,
// upstream #190/#295): every reader refuses them first, naming the line and column; non-ASCII text
// in strings and comments stays legal TOML.
TEST(Config, NonAsciiOutsideStringsIsRefusedBeforeParsing) {
  EXPECT_FALSE(io::non_ascii_outside_strings("# température\nname = \"glace é\"\ns = '''ü\n'''\n"));
  const auto at = io::non_ascii_outside_strings("[material]\nmu_b = 1 \xc2\xb0\n");
  ASSERT_TRUE(at);
  EXPECT_EQ(at->line, 2);
  EXPECT_EQ(at->column, 10);
  EXPECT_TRUE(io::non_ascii_outside_strings("a = \"x\"\n\xc3\xa9 = 1\n"));
  const std::string path =
      (std::filesystem::temp_directory_path() / "icedem_test_non_ascii.toml").string();
  std::ofstream(path) << "[material]\nmu_b = 1 \xc2\xb0\n";
  try {
    io::read_toml_file(path);
    ADD_FAILURE() << "accepted";
  } catch (const io::ConfigError& e) {
    EXPECT_TRUE(contains(e.what(), "non-ASCII")) << e.what();
    EXPECT_TRUE(contains(e.what(), ":2:10")) << e.what();
  }
  std::filesystem::remove(path);
}
