// MPI sweeps (built with ICEDEM_MPI only): `mpirun -np N icedem sweep` writes the same table as
// the threaded sweep, bit for bit (wall time aside), whatever N and the threads per rank; it
// refuses a table of another sweep; killing the job (a SIGKILLed rank aborts an Open MPI job)
// loses only the runs in flight and a rerun resumes; with mpirun --enable-recovery a SIGKILLed
// worker's run goes to another rank within the same job.
#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/table_file.h"
#include "study/sweep.h"
#include "study/sweep_runner.h"
#include "tests/mpi_launch.h"
#include "tests/test_dir.h"

namespace fs = std::filesystem;

namespace {

std::string tiny_sweep(const std::string& mu_values = "[0.0, 0.2]");

class SweepMpi : public TestDir {
 public:
  // The threaded table of tiny_sweep(), computed once for the suite.
  static void SetUpTestSuite() {
    shared_ = fs::temp_directory_path() / ("icedem_sweep_mpi_" + std::to_string(::getpid()));
    fs::remove_all(shared_);
    fs::create_directories(shared_);
    const std::string file = (shared_ / "s.toml").string();
    std::ofstream(file) << tiny_sweep();
    study::SweepOptions o;
    o.jobs = 2;
    const study::SweepSummary sum =
        study::run_sweep(study::load_sweep(file), (shared_ / "threads.h5").string(), o);
    ASSERT_TRUE(sum.complete);
  }
  static void TearDownTestSuite() { fs::remove_all(shared_); }
  static std::string reference() { return (shared_ / "threads.h5").string(); }
  static fs::path shared_;

 protected:
  SweepMpi() : TestDir("icedem_sweep_mpi_") {}
};
fs::path SweepMpi::shared_;

// The tiny scenes of test_sweep.cpp: 32-particle compression, 48-particle beam (~0.1 s a run);
// 8 runs with the default mu_b values.
std::string tiny_sweep(const std::string& mu_values) {
  return "[sweep]\nname = \"tiny\"\nscenes = [\"compression\", \"bending\"]\n"
         "[base.compression]\ncompression = { diameter_mm = 40.0 }\n"
         "[base.bending]\nbending = { diameter_mm = 30.0, length_mm = 250.0, span_mm = 200.0 }\n"
         "[axes]\n\"material.mu_b\" = " +
         mu_values + "\n\"material.sigma_n_MPa\" = [0.5, 1.0]\n";
}

// Every cell equal bit for bit, except the wall-time columns (as in test_sweep.cpp).
void expect_same_table(const std::string& a_path, const std::string& b_path) {
  const io::TableFile a = io::TableFile::open(a_path), b = io::TableFile::open(b_path);
  EXPECT_EQ(a.fingerprint(), b.fingerprint());
  EXPECT_EQ(a.spec().kind, b.spec().kind);
  EXPECT_EQ(a.spec().texts, b.spec().texts);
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

using mpi_test::Launch;
using mpi_test::run;

std::string slurp(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t table_rows(const std::string& p) {
  try {
    return io::TableFile::open(p).rows();
  } catch (const std::exception&) {
    return 0;
  }
}

}  // namespace

TEST_F(SweepMpi, RanksGiveTheThreadedTable) {
  const std::string file = write("s.toml", tiny_sweep());
  const std::string ref = reference();

  const std::string two = path("np2.h5"), log = path("np2.log");
  ASSERT_EQ(run({2, {}, {"sweep", file, "--out", two, "--quiet"}, "", log}), 0) << slurp(log);
  expect_same_table(ref, two);

  // Three ranks, two threads on each worker, none computing on rank 0.
  const std::string three = path("np3.h5");
  ASSERT_EQ(
      run({3, {}, {"sweep", file, "--out", three, "--jobs", "2", "--master-jobs", "0"}, "", log}),
      0)
      << slurp(log);
  expect_same_table(ref, three);
  EXPECT_NE(slurp(log).find("3 MPI ranks"), std::string::npos) << slurp(log);

  // A second call finds everything done and keeps the table as it is.
  const io::TableFile before = io::TableFile::open(two);
  ASSERT_EQ(run({2, {}, {"sweep", file, "--out", two, "--quiet"}, "", log}), 0) << slurp(log);
  const io::TableFile after = io::TableFile::open(two);
  ASSERT_EQ(after.rows(), before.rows());
  for (std::size_t i = 0; i < after.rows(); ++i) EXPECT_EQ(after.row(i), before.row(i));
}

TEST_F(SweepMpi, TableOfAnotherSweepIsRefused) {
  const std::string file = write("s.toml", tiny_sweep("[0.0]"));
  const std::string out = path("out.h5"), log = path("log");
  ASSERT_TRUE(study::run_sweep(study::load_sweep(file), out).complete);
  const std::size_t rows = table_rows(out);
  write("s.toml", tiny_sweep("[0.1]"));
  EXPECT_EQ(run({2, {}, {"sweep", file, "--out", out, "--quiet"}, "", log}), 2);
  EXPECT_NE(slurp(log).find("--restart"), std::string::npos) << slurp(log);
  EXPECT_EQ(table_rows(out), rows);
  EXPECT_EQ(io::TableFile::open(out).column_doubles("mu_b").front(), 0.0);
  // A bad sweep file: exit 2 from every rank, nothing written.
  const std::string bad = write("bad.toml", tiny_sweep("[0.0, \"x\"]"));
  EXPECT_EQ(run({2, {}, {"sweep", bad, "--out", path("bad.h5"), "--quiet"}, "", log}), 2);
  EXPECT_FALSE(fs::exists(path("bad.h5")));
}

// Open MPI aborts the whole job when a rank dies (the default); the rerun resumes.
TEST_F(SweepMpi, KilledJobResumesToTheSameTable) {
  const std::string file = write("s.toml", tiny_sweep());
  const std::string ref = reference();
  const std::size_t total = table_rows(ref);
  const std::string log = path("log");
  // kill: rank 0 (the writer) after 3 rows; then the worker on its 3rd run. Rank 0 computes
  // nothing (--master-jobs 0), so every run goes to the worker whatever the machine's load: a
  // rank 0 that computes could finish the table before the worker reaches its 3rd run.
  for (const std::string kill : {"0:3", "1:3"}) {
    const std::string out = path("killed_" + kill.substr(0, 1) + ".h5");
    const int rc =
        run({2, {}, {"sweep", file, "--out", out, "--quiet", "--master-jobs", "0"}, kill, log});
    EXPECT_NE(rc, 0) << "kill " << kill << ": " << slurp(log);
    const std::size_t rows = table_rows(out);
    EXPECT_GE(rows, kill == "0:3" ? 3u : 1u) << kill;
    EXPECT_LT(rows, total) << kill;
    const io::TableFile partial = io::TableFile::open(out);
    std::vector<io::Row> kept;
    for (std::size_t i = 0; i < partial.rows(); ++i) kept.push_back(partial.row(i));

    ASSERT_EQ(run({2, {}, {"sweep", file, "--out", out, "--quiet"}, "", log}), 0) << slurp(log);
    const io::TableFile resumed = io::TableFile::open(out);
    ASSERT_EQ(resumed.rows(), total);
    const std::size_t ci = resumed.column_index("index");
    for (const io::Row& row : kept) {
      const auto k = static_cast<std::size_t>(std::get<std::int64_t>(row[ci]));
      EXPECT_EQ(resumed.row(k), row) << "run " << k << " was run again";
    }
    expect_same_table(ref, out);
  }
}

// With mpirun --enable-recovery the job outlives a SIGKILLed worker: the master notices the
// silence and hands the lost run to another rank.
TEST_F(SweepMpi, KilledWorkersRunIsReassigned) {
  const std::string file = write("s.toml", tiny_sweep());
  const std::string ref = reference();
  const std::string out = path("out.h5"), log = path("log");
  const int rc = run({3,
                      {"--enable-recovery", "--mca", "orte_abort_on_non_zero_status", "0"},
                      {"sweep", file, "--out", out, "--mpi-heartbeat", "0.1", "--mpi-timeout", "2"},
                      // Its first run: on an idle machine the others finish the 8 runs before
                      // rank 2 would receive a second one (seen on a clean-clone check).
                      "2:1",
                      log});
  const std::string text = slurp(log);
  EXPECT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("rank 2 presumed dead"), std::string::npos) << text;
  EXPECT_NE(text.find("go to other ranks"), std::string::npos) << text;
  EXPECT_NE(text.find("sweep: ranks lost: 1"), std::string::npos) << text;
  expect_same_table(ref, out);
}
