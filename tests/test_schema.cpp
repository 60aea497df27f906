// The one schema of the input files (io/schema.h): docs/reference.md is what `icedem reference`
// writes from it, every value has a physical range (targets and pair tables included, exit 2 with
// the file, the key or row and the range), and the shared text helpers behave as documented.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "calibrate/workflow/calibration_config.h"
#include "io/schema.h"
#include "tests/cli.h"

namespace {

namespace fs = std::filesystem;

fs::path dir() {
  static const fs::path d = cli::temp_dir("test_schema");
  return d;
}

fs::path write(const std::string& name, const std::string& text) {
  const fs::path p = dir() / name;
  std::ofstream(p) << text;
  return p;
}

bool has(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(Schema, ReferenceIsCurrent) {
  const fs::path out = dir() / "reference.md";
  const cli::Output o = cli::icedem("reference --out " + out.string(), dir());
  ASSERT_EQ(o.code, 0) << o.err;
  const std::string expected = cli::read_file(out);
  const fs::path checked_in = fs::path(ICEDEM_SOURCE_DIR) / "docs" / "reference.md";
  if (std::getenv("ICEDEM_UPDATE_EXAMPLES"))
    std::ofstream(checked_in, std::ios::binary) << expected;
  EXPECT_EQ(cli::read_file(fs::path(ICEDEM_SOURCE_DIR) / "docs" / "reference.md"), expected)
      << "docs/reference.md is stale: run `icedem reference --out docs/reference.md` (or "
         "ICEDEM_UPDATE_EXAMPLES=1)";
  // Every kind of input file has its section, and ranges appear in file units.
  for (const char* part :
       {"## Run configuration", "## Calibration file", "## Sweep file", "## Pairs table",
        "`material.E_GPa` | GPa | [0.001, 1000] GPa", "`targets.sigma_c_MPa` | MPa",
        "`bending.span_mm` | mm | (0, length_mm) mm"})
    EXPECT_TRUE(has(expected, part)) << part;
}

// examples/calibrate.toml is its header comment, then to_toml() of what it holds: every key with
// the comment the schema writes, so no key, range or doc can drift from the rows.
TEST(Schema, CalibrationExampleIsCurrent) {
  const fs::path example = fs::path(ICEDEM_SOURCE_DIR) / "examples" / "calibrate.toml";
  const std::string text = cli::read_file(example);
  const size_t body = text.find("\n\n");
  ASSERT_NE(body, std::string::npos);
  const std::string expected = cal::to_toml(cal::load_calibration(example.string()));
  if (std::getenv("ICEDEM_UPDATE_EXAMPLES"))
    std::ofstream(example, std::ios::binary) << text.substr(0, body + 2) + expected;
  EXPECT_EQ(cli::read_file(example).substr(body + 2), expected)
      << "examples/calibrate.toml is stale; regenerate it with ICEDEM_UPDATE_EXAMPLES=1 "
         "tests/test_schema";
}

TEST(Schema, AbsurdTargetInACalibrationFileExits2) {
  const fs::path f = write("absurd.toml", "[targets]\nsigma_c_MPa = 1e300\nsigma_f_MPa = 1.0\n");
  const cli::Output o = cli::icedem("calibrate " + f.string() + " --print-config", dir());
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_TRUE(
      has(o.err, f.string() +
                     ":2:15: targets.sigma_c_MPa: targets.sigma_c_MPa = 1e+300 is out of range "
                     "(allowed: 0 (off) or [0.001, 1000] MPa)"))
      << o.err;
}

TEST(Schema, AbsurdTargetOnTheCommandLineExits2) {
  const cli::Output o = cli::icedem("calibrate --sigma-c 1e300 --sigma-f 1 --print-config", dir());
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_TRUE(has(o.err, "targets.sigma_c_MPa = 1e+300 is out of range")) << o.err;
}

TEST(Schema, AbsurdPairExits2NamingFileRowAndRange) {
  const fs::path f = write("pairs.csv", "id,sigma_c_MPa,sigma_f_MPa\nok,2.5,1.0\nbad,1e300,1.0\n");
  const cli::Output o = cli::icedem("invert " + f.string(), dir());
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_TRUE(
      has(o.err, f.string() +
                     ":3:0: sigma_c_MPa: line 3: sigma_c_MPa = 1e300 is out of range (allowed: "
                     "[0.001, 1000] MPa)"))
      << o.err;
}

TEST(Schema, TomlQuoteReadsBack) {
  for (const std::string s :
       {"plain", "a \"quoted\" word", "back\\slash", "tab\there", "new\nline", "bell\x07"}) {
    const toml::table t = toml::parse("v = " + io::toml_quote(s));
    EXPECT_EQ(t["v"].value<std::string>(), s) << io::toml_quote(s);
  }
}

TEST(Schema, EditDistanceFoldsCase) {
  EXPECT_EQ(io::edit_distance("E_GPA", "E_GPa"), 0u);
  EXPECT_EQ(io::edit_distance("max_evals", "max_evaluations"), 6u);
  EXPECT_EQ(io::edit_distance("", "abc"), 3u);
  const std::vector<std::string> known = {"method.max_evaluations", "method.threads",
                                          "targets.ratio"};
  EXPECT_EQ(io::suggestions("method.thread", known), std::vector<std::string>{"method.threads"});
  EXPECT_EQ(io::suggestions("method.max_evals", known),
            std::vector<std::string>{"method.max_evaluations"});
  EXPECT_TRUE(io::suggestions("nothing.like.it", known).empty());
}

TEST(Schema, RangeTextInFileUnits) {
  // dem's SI range restated in the key's unit, a bounding field by its key.
  const dem::Range* e = dem::range_of<dem::Material>("youngs_modulus");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(io::to_file(*e, io::kGPa).text(), "[0.001, 1000] GPa");
  const dem::Range* span = dem::range_of<dem::BendingScene>("span");
  ASSERT_NE(span, nullptr);
  EXPECT_EQ(span->text(), "(0, length) m");
  EXPECT_EQ(io::off_or(0, io::closed(1, 1000)).text(), "0 (off) or [1, 1000]");
  EXPECT_FALSE(io::kIceStrengthMPa.contains(1e300));
  EXPECT_FALSE(io::kIceStrengthMPa.contains(std::numeric_limits<double>::quiet_NaN()));
}

}  // namespace
