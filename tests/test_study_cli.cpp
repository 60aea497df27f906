// `icedem study accuracy` end to end (the built binary) on a tiny block: every case of the
// compression group runs (D = 40 mm instead of 20: a fraction of a second each), the table
// and the CSV have one row per case, the reference reads 0 against itself, and each case's
// replicates, steps and CPU time are reported (about 2 s in all). Checks the runner, not the
// numbers.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "io/hdf5_file.h"
#include "tests/cli.h"

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::stringstream in(s);
  for (std::string p; std::getline(in, p, sep);) parts.push_back(p);
  return parts;
}

TEST(StudyCli, AccuracyStudyOnATinyBlock) {
  const auto dir = cli::temp_dir("test_study_cli");
  const auto csv = dir / "accuracy.csv";
  const cli::Output o = cli::icedem(
      "study accuracy --group compression --replicates 2 --jobs 2"
      " --set compression.diameter_mm=40 --set bending.diameter_mm=30"
      " --csv " +
          csv.string(),
      dir);
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("| compression | reference (slow, dt 0.4) (ref) |"), std::string::npos)
      << o.out;
  EXPECT_NE(o.out.find("2 replicates per case"), std::string::npos) << o.out;

  const std::vector<std::string> lines = split(cli::read_file(csv), '\n');
  ASSERT_GE(lines.size(), 2u);
  EXPECT_EQ(lines[0],
            "group,case,scene,mean_MPa,std_MPa,relative_to_reference,steps,wall_s,cpu_s,failed,"
            "values_MPa");
  EXPECT_EQ(lines.size(), 19u) << "a header and the 18 compression cases";
  for (size_t k = 1; k < lines.size(); ++k) {
    // Fields counted from the end: a case label may hold a comma ("reference (slow, dt 0.4)").
    const std::vector<std::string> f = split(lines[k], ',');
    ASSERT_GE(f.size(), 11u) << lines[k];
    const size_t n = f.size();
    EXPECT_EQ(f[0], "compression");
    EXPECT_EQ(f[n - 9], "compression") << lines[k];          // scene
    EXPECT_GT(std::stod(f[n - 8]), 0) << lines[k];           // mean strength
    EXPECT_GT(std::stod(f[n - 5]), 100) << lines[k];         // steps
    EXPECT_GE(std::stod(f[n - 3]), 0) << lines[k];           // CPU time
    EXPECT_EQ(f[n - 2], "0") << lines[k];                    // no replicate failed
    EXPECT_EQ(split(f[n - 1], ';').size(), 2u) << lines[k];  // both replicates' values
    if (lines[k].rfind("compression,reference (slow, dt 0.4),", 0) == 0) {
      EXPECT_EQ(std::stod(f[n - 6]), 0);
    }
  }
}

// The particle-size study on the two coarsest sizes of each test in smaller boxes (a second or
// two; the 192 mm span is a whole number of both diameters, so the scene applies it as given):
// one run per size, every run read through the three section rules in the sections CSV,
// and a size law per scene and rule in the table.
TEST(StudyCli, ParticleSizeStudyOnCoarseSizes) {
  const auto dir = cli::temp_dir("test_study_cli_size");
  const auto csv = dir / "sections.csv";
  const cli::Output o = cli::icedem(
      "study particle-size --jobs 2 --case \"D 20 mm\" --case \"D 14 mm\" --case \"D 16 mm\" "
      "--case \"D 12 mm\""
      " --set compression.height_mm=100 --set compression.a1_mm=60 --set compression.a2_mm=45"
      " --set bending.length_mm=250 --set bending.span_mm=192 --sections-csv " +
          csv.string(),
      dir);
  ASSERT_EQ(o.code, 0) << o.err;
  for (const char* row : {"| compression | nominal | 2 |", "| compression | tributary | 2 |",
                          "| bending | envelope | 2 |", "| bending | tributary | 2 |"})
    EXPECT_NE(o.out.find(row), std::string::npos) << row << " in " << o.out;
  EXPECT_NE(o.out.find("1 replicates per case"), std::string::npos) << o.out;
  const std::vector<std::string> lines = split(cli::read_file(csv), '\n');
  ASSERT_EQ(lines.size(), 1u + 4 * 3) << "a header, then 4 runs x 3 rules";
  EXPECT_EQ(
      lines[0],
      "group,case,scene,diameter_mm,replicate,section,sigma_MPa,peak_force_N,section_width_mm,"
      "section_height_mm,particles,steps,cpu_s");
  for (size_t k = 1; k < lines.size(); ++k) {
    const std::vector<std::string> f = split(lines[k], ',');
    ASSERT_EQ(f.size(), 13u) << lines[k];
    EXPECT_GT(std::stod(f[6]), 0) << lines[k];
    // sigma = P x stress per force: compression P / (w h), bending 3/2 P S / (w h^2).
    const double P = std::stod(f[7]), w = 1e-3 * std::stod(f[8]), h = 1e-3 * std::stod(f[9]);
    const double expect = f[2] == "compression" ? P / (w * h) : 1.5 * P * 0.192 / (w * h * h);
    EXPECT_NEAR(std::stod(f[6]), expect / 1e6, 1e-4 * expect / 1e6) << lines[k];
  }
}

// The resolution study on two coarse resolutions of small lattice samples (h / D = 2 and 3:
// D = 20 and 13.3 mm across a 40 mm section), three pairs each: one fit per size in the table
// and the CSV, a law per free parameter, and the first fit run at the other size. The first
// size starts from Eqs. 12-14 (the default "scaling" start), the second at the first size's fit:
// the first point of its journal is that fit.
TEST(StudyCli, ResolutionStudyCalibratesAtEachSize) {
  const auto dir = cli::temp_dir("test_study_cli_resolution");
  const auto csv = dir / "resolution.csv";
  const std::string study =
      "study resolution --spheres-across 2,3 --sigma-c 2.0 --sigma-f 1.0 --quiet"
      " --set compression.a1_mm=40 --set compression.a2_mm=40"
      " --set compression.height_mm=80 --set bending.width_mm=40 --set bending.height_mm=40"
      " --set bending.length_mm=200 --set bending.span_mm=160";
  const cli::Output o = cli::icedem(
      study + " --max-evaluations 3 --journals " + (dir / "j").string() + " --csv " + csv.string(),
      dir);
  ASSERT_EQ(o.code, 0) << o.err;
  for (const char* row : {"| 2 | 20.000 | 20.000 |", "| 3 | 13.333 | 13.333 |", "| sigma_n_MPa |",
                          "| mu_b |", "Transfer: the fit at h/D 2"})
    EXPECT_NE(o.out.find(row), std::string::npos) << row << " in " << o.out;
  EXPECT_EQ(o.out.find("\n| alpha |"), std::string::npos) << "alpha is fixed: no law\n" << o.out;
  const std::vector<std::string> lines = split(cli::read_file(csv), '\n');
  ASSERT_EQ(lines.size(), 3u) << "a header and one row per size";
  EXPECT_EQ(lines[0],
            "spheres_across,d_compression_mm,d_bending_mm,sigma_n_MPa,alpha,mu_b,sigma_c_MPa,"
            "sigma_f_MPa,status,evaluations,wall_s,start");
  std::vector<std::vector<std::string>> rows;
  for (size_t k = 1; k < lines.size(); ++k) {
    const std::vector<std::string> f = split(lines[k], ',');
    ASSERT_EQ(f.size(), 12u) << lines[k];
    EXPECT_GT(std::stod(f[3]), 0) << lines[k];  // a fitted sigma_n^b
    EXPECT_GT(std::stod(f[6]), 0) << lines[k];  // and the sigma_c it reached
    EXPECT_LE(std::stoi(f[9]), 3) << lines[k];  // within the budget
    rows.push_back(f);
  }
  EXPECT_EQ(rows[0][11], "scaling");
  EXPECT_EQ(rows[1][11], "previous_fit");
  const auto first_point = [&](const char* journal, const char* column) {
    return io::read_doubles((dir / journal).string(), std::string("/journal/") + column).at(0);
  };
  // The CSV prints 6 significant digits.
  EXPECT_NEAR(first_point("j_hD3.h5", "sigma_n_MPa"), std::stod(rows[0][3]),
              1e-5 * std::stod(rows[0][3]));
  EXPECT_NEAR(first_point("j_hD3.h5", "mu_b"), std::stod(rows[0][5]), 1e-5);
  // That first point is the transfer check's: taken from the calibration, not run again.
  EXPECT_NE(o.out.find("% | calibration |"), std::string::npos) << o.out;
  // --cold-starts: the second size starts where the first did (Eqs. 12-14), one pair suffices.
  const cli::Output cold = cli::icedem(
      study + " --max-evaluations 1 --cold-starts --json --journals " + (dir / "cold").string(),
      dir);
  ASSERT_EQ(cold.code, 0) << cold.err;
  EXPECT_NE(cold.out.find("\"start\": \"scaling\""), std::string::npos) << cold.out;
  EXPECT_EQ(cold.out.find("previous_fit"), std::string::npos) << cold.out;
  EXPECT_EQ(first_point("cold_hD3.h5", "sigma_n_MPa"), first_point("cold_hD2.h5", "sigma_n_MPa"));
  EXPECT_EQ(first_point("cold_hD3.h5", "mu_b"), first_point("cold_hD2.h5", "mu_b"));
  // With one pair per size, that start is also the first size's fit: the transfer check reads
  // the second size's run of it, to the bit.
  EXPECT_NE(cold.out.find("\"from_calibration\": true"), std::string::npos) << cold.out;
  EXPECT_EQ(cli::json_number(cold.out, "sigma_c_MPa", "transfer"),
            first_point("cold_hD3.h5", "sigma_c_MPa"));
  EXPECT_EQ(cli::json_number(cold.out, "sigma_f_MPa", "transfer"),
            first_point("cold_hD3.h5", "sigma_f_MPa"));
  // Every run failing (10 steps: no peak): each size reports "failed", the second starts by the
  // rule (the first found no point to start from), and there is no transfer check to run.
  const cli::Output failed =
      cli::icedem(study + " --max-evaluations 1 --json --set run.max_steps=10", dir);
  ASSERT_EQ(failed.code, 0) << failed.err;
  EXPECT_NE(failed.out.find("\"status\": \"failed\", \"evaluations\": 1, "), std::string::npos)
      << failed.out;
  EXPECT_EQ(failed.out.find("previous_fit"), std::string::npos) << failed.out;
  EXPECT_NE(failed.out.find("\"transfer\": []"), std::string::npos) << failed.out;
  EXPECT_EQ(cli::icedem("study resolution --spheres-across 10", dir).code, 2) << "no targets";
  // A case-study flag has nothing to act on here: refused, named, before anything runs.
  const cli::Output jobs =
      cli::icedem("study resolution --spheres-across 2 --sigma-c 2 --sigma-f 1 --jobs 2", dir);
  EXPECT_EQ(jobs.code, 2);
  EXPECT_NE(jobs.err.find("--jobs"), std::string::npos) << jobs.err;
}

TEST(StudyCli, UnknownStudyAndBadOverrideExit2) {
  const auto dir = cli::temp_dir("test_study_cli_bad");
  EXPECT_EQ(cli::icedem("study nonesuch", dir).code, 2);
  const cli::Output o =
      cli::icedem("study accuracy --group compression --set compression.diameter_mm=-1", dir);
  EXPECT_EQ(o.code, 2) << o.err;
}

}  // namespace
