// The confined compression studies (datasets/confined/confined.toml via datasets/confined.h):
// the test conditions the file documents (datasets/README.md), that it holds no strength no
// source gave, the target lookup's refusal, and the strictness of the reader.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "datasets/confined.h"
#include "datasets/errors.h"

namespace {

namespace fs = std::filesystem;
using datasets::DatasetError;

TEST(ConfinedData, PrudhoeBayTestsAsTheAbstractGivesThem) {
  const datasets::ConfinedDataset d = datasets::load_confined();
  const datasets::ConfinedStudy& s = datasets::find_study(d, "richter-menge-1991");
  EXPECT_EQ(s.samples, 110);
  EXPECT_EQ(s.confinement, datasets::ConfinementKind::Ratio);
  EXPECT_EQ(s.confinement_values, (std::vector<double>{0.25, 0.5, 0.75}));
  EXPECT_EQ(s.temperatures_C, (std::vector<double>{-10}));
  EXPECT_EQ(s.strain_rates_1_s, (std::vector<double>{1e-2, 1e-3, 1e-5}));
  const datasets::ConfinedStudy& m = datasets::find_study(d, "richter-menge-1988-multiyear");
  EXPECT_EQ(m.samples, 55);
  EXPECT_EQ(m.confinement_values, (std::vector<double>{0.25, 0.5}));
  EXPECT_EQ(m.temperatures_C, (std::vector<double>{-20, -5}));
  const datasets::ConfinedStudy& t = datasets::find_study(d, "timco-frederking-1986");
  EXPECT_EQ(t.temperatures_C, (std::vector<double>{-2}));
  EXPECT_EQ(t.strain_rates_1_s, (std::vector<double>{1e-5, 1e-3}));
}

TEST(ConfinedData, SmithSchulsonTransitionRatios) {
  // The rising branch of the biaxial envelope ends near R_t = 0.2 at -10 C, 0.1 at -40 C.
  const datasets::ConfinedDataset d = datasets::load_confined();
  const datasets::ConfinedStudy& s = datasets::find_study(d, "smith-schulson-1994");
  ASSERT_EQ(s.transitions.size(), 2u);
  EXPECT_EQ(s.transitions[0].temperature_C, -10);
  EXPECT_EQ(s.transitions[0].ratio, 0.2);
  EXPECT_EQ(s.transitions[1].temperature_C, -40);
  EXPECT_EQ(s.transitions[1].ratio, 0.1);
  EXPECT_EQ(s.strain_rates_1_s, (std::vector<double>{1e-2}));
}

TEST(ConfinedData, NoStrengthIsInTheFileSoTheTargetIsRefused) {
  // Only abstracts were read: no study holds a strength, every one says what it lacks, and
  // asking for a target names the study and says to give the strength explicitly.
  const datasets::ConfinedDataset d = datasets::load_confined();
  EXPECT_GE(d.studies.size(), 6u);
  for (const datasets::ConfinedStudy& s : d.studies) {
    EXPECT_TRUE(s.strengths.empty()) << s.id;
    EXPECT_FALSE(s.not_known.empty()) << s.id;
  }
  try {
    datasets::strength_at(datasets::find_study(d, "richter-menge-1991"), 0.25);
    FAIL() << "no strength is published in the file";
  } catch (const DatasetError& e) {
    EXPECT_NE(std::string(e.what()).find("richter-menge-1991"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("explicitly"), std::string::npos) << e.what();
  }
  EXPECT_THROW(datasets::find_study(d, "richter-menge"), DatasetError);
}

// A file of one study with `extra` appended, written to a fresh temporary file.
std::string write_study(const std::string& name, const std::string& extra) {
  const fs::path p = fs::temp_directory_path() /
                     ("icedem_confined_" + std::to_string(::getpid()) + "_" + name + ".toml");
  std::ofstream(p) << "[provenance]\nread_from = \"x\"\nlicence = \"x\"\n[[study]]\nid = \"a\"\n"
                      "reference = \"r\"\nread = \"abstract\"\nice = \"i\"\nloading = \"l\"\n"
                      "test = \"t\"\nconfinement = \"ratio\"\nconfinement_values = [0.25]\n"
                      "temperatures_C = [-10.0]\nstrain_rates_1_s = [1e-3]\nfindings = []\n"
                      "not_known = []\n"
                   << extra;
  return p.string();
}

TEST(ConfinedData, AStrengthTableIsReadAndFoundByItsConfinement) {
  // A synthetic entry (not data): the reader's path for a strength a source gives.
  const std::string path = write_study(
      "strength",
      "[[study.strength]]\nconfinement = 0.25\nstrain_rate_1_s = 1e-3\ntemperature_C = -10.0\n"
      "strength_ratio = 2.0\nspread = 0.3\nsamples = 5\nsource = \"synthetic\"\n");
  const datasets::ConfinedDataset d = datasets::load_confined(path);
  const datasets::ConfinedStrength& s = datasets::strength_at(d.studies[0], 0.25);
  EXPECT_EQ(s.strength_ratio, 2.0);
  EXPECT_EQ(s.spread, 0.3);
  EXPECT_EQ(s.samples, 5);
  EXPECT_THROW(datasets::strength_at(d.studies[0], 0.5), DatasetError);
  fs::remove(path);
}

TEST(ConfinedData, MalformedFilesNameTheKey) {
  const std::pair<const char*, const char*> cases[] = {
      {"unknown", "colour = \"blue\"\n"},
      {"ratio", "[[study.transition]]\ntemperature_C = -10.0\nratio = 1.5\n"},
      {"kind", ""},
  };
  for (const auto& [name, extra] : cases) {
    std::string path = write_study(name, extra);
    if (std::string(name) == "kind") {
      std::ifstream in(path);
      std::stringstream text;
      text << in.rdbuf();
      std::string s = text.str();
      s.replace(s.find("\"ratio\""), 7, "\"triaxial\"");
      std::ofstream(path) << s;
    }
    try {
      datasets::load_confined(path);
      ADD_FAILURE() << name << ": accepted";
    } catch (const DatasetError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path), std::string::npos) << what;
      EXPECT_NE(what.find(std::string(name) == "unknown" ? "colour"
                          : std::string(name) == "ratio" ? "transition.ratio"
                                                         : "confinement"),
                std::string::npos)
          << what;
    }
    fs::remove(path);
  }
}

}  // namespace
