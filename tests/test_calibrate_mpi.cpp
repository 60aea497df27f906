// calibrate and invert over MPI ranks (built with ICEDEM_MPI only): `mpirun -np N icedem
// calibrate ...` prints the threaded run's JSON (wall times and the output path aside) and
// `mpirun -np N icedem invert ...` writes the threaded run's CSV byte for byte, whatever N; with
// mpirun --enable-recovery a SIGKILLed worker's scene runs go to other ranks and the output is
// still the same. Tiny scenes (the sweep tests' 32-particle compression and 48-particle beam).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "tests/cli.h"
#include "tests/mpi_launch.h"
#include "tests/test_dir.h"

namespace fs = std::filesystem;

namespace {

using mpi_test::Launch;
using mpi_test::run;

// The tiny beam at the default speeds, scaled to sigma_n^b near 0.36 MPa, loses contact with
// the nose before any bond breaks; at twice the loading speed (as test_calibrate_cli) it does not.
const std::vector<std::string> kTiny = {"compression.diameter_mm=40", "bending.diameter_mm=30",
                                        "bending.length_mm=250", "bending.span_mm=200",
                                        "bending.loading_speed_m_s=0.0125"};

std::vector<std::string> with_tiny(std::vector<std::string> args) {
  for (const std::string& s : kTiny) args.insert(args.end(), {"--set", s});
  return args;
}

std::string shell_line(const std::vector<std::string>& args) {
  std::string s;
  for (const std::string& a : args) s += " '" + a + "'";
  return s;
}

std::string slurp(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The JSON without what may differ between two equal runs: wall times and the output path.
std::string comparable(const std::string& json) {
  static const std::regex wall("\"(wall_s|wall_to_tolerance_s|total_wall_s)\": [^,}]+");
  static const std::regex out("\"out\": \"[^\"]*\"");
  return std::regex_replace(std::regex_replace(json, wall, "\"$1\": -"), out, "\"out\": -");
}

class OverRanks : public TestDir {
 protected:
  OverRanks() : TestDir("icedem_calibrate_mpi_") {}

  // A calibration that runs every kind of batch: the scaling start (single points), the
  // multistart population (one batch), BOBYQA from its best (single points) and the
  // sensitivity stencil (one batch). The tolerance is out of reach, so the whole budget is
  // spent (exit 4, JSON printed all the same).
  std::vector<std::string> calibrate_args(const std::string& out) const {
    return with_tiny({"calibrate", "--sigma-c", "1.6", "--sigma-f", "0.7", "--method", "multistart",
                      "--max-evaluations", "9", "--tolerance", "1e-5", "--json", "--out", out});
  }

  std::string pairs_file() const {
    return write("pairs.csv",
                 "id,sigma_c_MPa,sigma_f_MPa\na,1.6,0.7\nb,2.2,0.8\nc,1.3,0.75\nlow,0.3,0.7\n");
  }
  std::vector<std::string> invert_args(const std::string& out) const {
    return with_tiny({"invert", pairs_file(), "--out", out, "--table-points", "4", "--range",
                      "0,0.6", "--polish", "2", "--tolerance", "1e-4", "--json", "--quiet"});
  }
};

TEST_F(OverRanks, CalibrateGivesTheThreadedJson) {
  const cli::Output threaded = cli::icedem(shell_line(calibrate_args(path("threads.h5"))), dir_);
  ASSERT_EQ(threaded.code, 4) << threaded.err << threaded.out;
  ASSERT_NE(threaded.out.find("\"method\": \"multistart\""), std::string::npos) << threaded.out;
  EXPECT_NE(threaded.err.find("[search]"), std::string::npos) << threaded.err;

  // Two ranks (rank 0 computes too), then three with none computing on rank 0.
  for (const auto& [ranks, extra] : std::vector<std::pair<int, std::vector<std::string>>>{
           {2, {}}, {3, {"--master-jobs", "0", "--jobs", "2"}}}) {
    std::vector<std::string> args = calibrate_args(path("np" + std::to_string(ranks) + ".h5"));
    args.insert(args.end(), extra.begin(), extra.end());
    const std::string out = path("out.json"), log = path("log");
    EXPECT_EQ(run({ranks, {}, args, "", log, out}), 4) << slurp(log);
    EXPECT_EQ(comparable(slurp(out)), comparable(threaded.out)) << ranks << " ranks\n"
                                                                << slurp(log);
    EXPECT_NE(slurp(log).find(std::to_string(ranks) + " MPI ranks"), std::string::npos)
        << slurp(log);
  }
}

TEST_F(OverRanks, InvertGivesTheThreadedCsv) {
  std::vector<std::string> args = invert_args(path("threads.csv"));
  args.insert(args.end(), {"--threads", "2"});
  const cli::Output threaded = cli::icedem(shell_line(args), dir_);
  ASSERT_EQ(threaded.code, 0) << threaded.err;
  const std::string reference = slurp(path("threads.csv"));
  ASSERT_NE(reference.find("\na,"), std::string::npos) << reference;

  const std::string out = path("out.json"), log = path("log");
  ASSERT_EQ(run({2, {}, invert_args(path("np2.csv")), "", log, out}), 0) << slurp(log);
  EXPECT_EQ(slurp(path("np2.csv")), reference);
  EXPECT_EQ(comparable(slurp(out)), comparable(threaded.out)) << slurp(log);
}

TEST_F(OverRanks, BadInputExits2OnEveryRank) {
  const std::string log = path("log");
  EXPECT_EQ(run({2, {}, {"invert", path("missing.csv"), "--quiet"}, "", log, ""}), 2) << slurp(log);
  EXPECT_NE(slurp(log).find("missing.csv"), std::string::npos) << slurp(log);
  EXPECT_EQ(run({2,
                 {},
                 {"calibrate", "--sigma-c", "1", "--sigma-f", "0.5", "--set", "material.sigma_x=1",
                  "--out", ""},
                 "",
                 log,
                 ""}),
            2)
      << slurp(log);
  EXPECT_NE(slurp(log).find("material.sigma_x"), std::string::npos) << slurp(log);
}

// With mpirun --enable-recovery the job outlives a SIGKILLed worker: rank 0 notices the
// silence and hands its scene run to another rank; the CSV is the threaded one.
TEST_F(OverRanks, KilledWorkersRunsAreReassigned) {
  const std::string reference_csv = path("threads.csv");
  const cli::Output threaded = cli::icedem(shell_line(invert_args(reference_csv)), dir_);
  ASSERT_EQ(threaded.code, 0) << threaded.err;

  std::vector<std::string> args = invert_args(path("killed.csv"));
  args.insert(args.end(), {"--mpi-heartbeat", "0.1", "--mpi-timeout", "2"});
  const std::string log = path("log");
  // Rank 2 kills itself on receiving its first scene run.
  const int rc = run({3,
                      {"--enable-recovery", "--mca", "orte_abort_on_non_zero_status", "0"},
                      args,
                      "2:1",
                      log,
                      ""});
  const std::string text = slurp(log);
  EXPECT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("rank 2 presumed dead"), std::string::npos) << text;
  EXPECT_NE(text.find("go to other ranks"), std::string::npos) << text;
  EXPECT_NE(text.find("reassigned"), std::string::npos) << text;
  EXPECT_NE(text.find("invert: ranks lost: 1"), std::string::npos) << text;
  EXPECT_EQ(slurp(path("killed.csv")), slurp(reference_csv));
}

}  // namespace
