// The built-in case studies as data (study/studies/*.toml, study/case_study.h): every shipped
// file loads, each group has its one reference, and every case's configuration is a valid run;
// a damaged study file is refused naming the file, the key and its line; the time-step
// perturbation spans 0.625 ... 1 of the configured fraction.
#include <gtest/gtest.h>

#include <set>

#include "io/schema.h"
#include "study/case_study.h"
#include "tests/test_dir.h"

namespace {

class CaseStudy : public TestDir {
 protected:
  CaseStudy() : TestDir("icedem_case_study_") {}
  // The error of loading `text`, or "" when it loads.
  std::string error_of(const std::string& text) {
    try {
      study::load_case_study(write("s.toml", text));
    } catch (const io::ConfigError& e) {
      return e.what();
    }
    return "";
  }
};

const std::string kHead = "description = \"d\"\nreplicates = 2\nsize_law = false\n";
const std::string kCase =
    "[[case]]\ngroup = \"g\"\nlabel = \"a\"\nscene = \"compression\"\nset = []\nreference = "
    "true\n";

TEST_F(CaseStudy, EveryShippedStudyLoadsAndEveryCaseIsAValidRun) {
  const std::vector<std::string> names = study::case_study_names();
  EXPECT_EQ(names, (std::vector<std::string>{"accuracy", "bending-geometry", "particle-size",
                                             "quasi-static", "sensitivity"}));
  for (const std::string& name : names) {
    const study::CaseStudy s = study::builtin_case_study(name);
    EXPECT_EQ(s.name, name);
    EXPECT_FALSE(s.description.empty()) << name;
    ASSERT_FALSE(s.cases.empty()) << name;
    std::set<std::pair<std::string, std::string>> labels;
    for (const study::StudyCase& c : s.cases) {
      EXPECT_TRUE(labels.insert({c.group, c.label}).second) << name << ": " << c.label << " twice";
      // Throws (and fails the test) for an unknown key or a value out of its range.
      const io::RunConfig cfg = study::case_config(c, 0, 1);
      std::visit([](const auto& scene) { scene.validate(); }, cfg.scene);
      cfg.material.validate();
      cfg.run.validate();
    }
  }
  EXPECT_TRUE(study::builtin_case_study("particle-size").size_law);
  EXPECT_EQ(study::builtin_case_study("particle-size").replicates, 1);
  EXPECT_EQ(study::builtin_case_study("quasi-static").replicates, 4);
}

TEST_F(CaseStudy, ACaseIsTheScenesDefaultsWithItsOverridesAndTheTimeStepPerturbed) {
  const study::StudyCase c{"g", "a", "bending", {"bending.span_mm=300"}, true};
  const io::RunConfig base = io::default_config("bending");
  const io::RunConfig first = study::case_config(c, 0, 3), last = study::case_config(c, 2, 3);
  EXPECT_EQ(std::get<dem::BendingScene>(first.scene).span, 0.3);
  EXPECT_EQ(first.run.dt_fraction, 0.625 * base.run.dt_fraction);
  EXPECT_EQ(last.run.dt_fraction, base.run.dt_fraction);
  // --set goes first, so that the case's own override wins.
  const io::RunConfig both = study::case_config(c, 0, 1, {"bending.span_mm=200"});
  EXPECT_EQ(std::get<dem::BendingScene>(both.scene).span, 0.3);
}

TEST_F(CaseStudy, ADamagedStudyFileIsRefusedNamingTheKey) {
  EXPECT_EQ(error_of(kHead + kCase), "");
  EXPECT_NE(error_of(kHead + "colour = 1\n" + kCase).find("colour"), std::string::npos);
  EXPECT_NE(error_of(kHead + kCase + "colour = 1\n").find("case[0].colour"), std::string::npos);
  std::string bad_scene = kCase;
  bad_scene.replace(bad_scene.find("compression"), 11, "shear");
  EXPECT_NE(error_of(kHead + bad_scene).find("case[0].scene"), std::string::npos);
  EXPECT_NE(error_of("description = \"d\"\nreplicates = 0\nsize_law = false\n" + kCase)
                .find("replicates"),
            std::string::npos);
  EXPECT_NE(error_of(kHead).find("[[case]]"), std::string::npos);
  std::string no_reference = kCase;
  no_reference.replace(no_reference.find("true"), 4, "false");
  EXPECT_NE(error_of(kHead + no_reference).find("exactly 1"), std::string::npos);
  EXPECT_NE(error_of(kHead + kCase + kCase).find("exactly 1"), std::string::npos);
  EXPECT_NE(error_of("replicates = 2\nsize_law = false\n" + kCase).find("description"),
            std::string::npos);
  EXPECT_NE(error_of(kHead + "[[case]]\ngroup = 3\nlabel = \"a\"\nscene = \"bending\"\n")
                .find("case[0].group"),
            std::string::npos);
}

}  // namespace
