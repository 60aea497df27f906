// Faults a long job meets, end to end on the built icedem and small scenes:
// - kill and resume: sweep and calibrate (lattice, ensemble, with --posterior), invert and
//   validate (--journal) SIGKILLed once their output or journal holds a few rows, then run again
//   with the same command, end with the same table / journal and result, bit for bit (wall times
//   aside), as an uninterrupted run;
// - a run journal of another problem is refused (exit 2) unless --restart, a damaged one names
//   the row and column;
// - two writers: a second command on an output that another one is writing is refused (exit 2)
//   and leaves it alone; a SIGKILLed holder leaves no lock behind;
// - a damaged journal is refused by `icedem calibrate` (exit 2) naming the file, row and column.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>
#include <thread>

#include "io/hdf5_file.h"
#include "io/output_lock.h"
#include "io/table_file.h"
#include "tests/cli.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::string kSmall =
    " --set compression.diameter_mm=40 --set bending.diameter_mm=24 --set bending.length_mm=300"
    " --set bending.span_mm=240 --set bending.loading_speed_m_s=0.0125";

std::vector<std::string> words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> w;
  for (std::string s; in >> s;) w.push_back(s);
  return w;
}

// icedem with `args` (split at spaces) in `dir`, stdout and stderr to dir/<name>.out/.err; not
// waited for.
pid_t start(const std::string& args, const fs::path& dir, const std::string& name) {
  std::vector<std::string> argv = words(args);
  argv.insert(argv.begin(), ICEDEM_BINARY);
  const std::string out = (dir / (name + ".out")).string(), err = (dir / (name + ".err")).string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(dir.c_str()) != 0) ::_exit(127);
    ::dup2(::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644), STDOUT_FILENO);
    ::dup2(::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644), STDERR_FILENO);
    std::vector<char*> c;
    for (std::string& s : argv) c.push_back(s.data());
    c.push_back(nullptr);
    ::execv(c[0], c.data());
    ::_exit(127);
  }
  return pid;
}

int wait_code(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

struct Finished {
  int code;
  std::string out, err;
};
Finished run(const std::string& args, const fs::path& dir, const std::string& name) {
  const int code = wait_code(start(args, dir, name));
  return {code, cli::read_file(dir / (name + ".out")), cli::read_file(dir / (name + ".err"))};
}

std::size_t rows(const fs::path& file, const std::string& group) {
  try {
    return io::TableFile::open(file.string(), group).rows();
  } catch (const std::exception&) {
    return 0;  // not written yet, or replaced while we read
  }
}

// Starts the command and SIGKILLs it once `file` holds at least `n` rows of `group`; true when
// it was killed (false: it ended first, or took more than a minute).
bool kill_after_rows(const std::string& args, const fs::path& dir, const fs::path& file,
                     const std::string& group, std::size_t n) {
  const pid_t pid = start(args, dir, "killed");
  const auto until = Clock::now() + std::chrono::seconds(60);
  while (Clock::now() < until) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;
    if (rows(file, group) >= n) {
      ::kill(pid, SIGKILL);
      return wait_code(pid) == -SIGKILL;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(pid, SIGKILL);
  wait_code(pid);
  return false;
}

// Every cell of the two tables equal bit for bit, but the wall-time columns.
void expect_same_rows(const fs::path& a_path, const fs::path& b_path, const std::string& group) {
  const io::TableFile a = io::TableFile::open(a_path.string(), group);
  const io::TableFile b = io::TableFile::open(b_path.string(), group);
  ASSERT_EQ(a.columns(), b.columns());
  ASSERT_EQ(a.rows(), b.rows());
  for (std::size_t c = 0; c < a.columns().size(); ++c) {
    const std::string& name = a.columns()[c].name;
    if (name == "wall_s" || name == "elapsed_s") continue;
    for (std::size_t r = 0; r < a.rows(); ++r) {
      const io::Cell &x = a.row(r)[c], &y = b.row(r)[c];
      if (const double* d = std::get_if<double>(&x))
        EXPECT_EQ(std::bit_cast<std::uint64_t>(*d),
                  std::bit_cast<std::uint64_t>(std::get<double>(y)))
            << name << " row " << r;
      else
        EXPECT_EQ(x, y) << name << " row " << r;
    }
  }
}

// The result JSON without what depends on the clock or on how many points this process ran
// (as opposed to the journal): wall times and evaluation counts.
std::string deterministic_json(const std::string& j) {
  static const std::regex counts(
      "\"(wall_s|wall_to_tolerance_s|total_wall_s|evaluations|start_evaluations|"
      "search_evaluations|sensitivity_evaluations|reused_evaluations|forward_runs|"
      "forward_wall_s|out)\": [^,}]*");
  return std::regex_replace(j, counts, "");
}

class Faults : public ::testing::Test {
 protected:
  fs::path dir = cli::temp_dir(std::string("test_faults_") +
                               ::testing::UnitTest::GetInstance()->current_test_info()->name());
  void TearDown() override { fs::remove_all(dir); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  }

  // `command --out FILE` uninterrupted into ref.h5, then killed after `n` rows of `group` and
  // resumed into killed.h5 (the same command): the rows and the printed JSON must agree.
  void expect_resume_is_uninterrupted(const std::string& command, const std::string& group,
                                      std::size_t n, int code) {
    const Finished ref = run(command + " --out ref.h5", dir, "ref");
    ASSERT_EQ(ref.code, code) << ref.err;
    ASSERT_GT(rows(dir / "ref.h5", group), n) << "too short to be interrupted after " << n;
    ASSERT_TRUE(kill_after_rows(command + " --out killed.h5", dir, dir / "killed.h5", group, n))
        << cli::read_file(dir / "killed.err");
    const std::size_t kept = rows(dir / "killed.h5", group);
    EXPECT_GE(kept, n);
    const Finished resumed = run(command + " --out killed.h5", dir, "resumed");
    ASSERT_EQ(resumed.code, code) << resumed.err;
    expect_same_rows(dir / "ref.h5", dir / "killed.h5", group);
    if (!ref.out.empty() && ref.out.front() == '{')
      EXPECT_EQ(deterministic_json(resumed.out), deterministic_json(ref.out));
  }

  // `command --journal FILE` (invert, validate) uninterrupted into ref.h5, then killed after `n`
  // journal rows and resumed (killed.h5): the printed JSON must agree, the killed run must have
  // left a partial journal, and the resumed one must say it reused exactly those rows.
  // out_flag: the command's output file option (e.g. " --out"), compared byte for byte; "" =
  // none.
  void expect_journal_resume_is_uninterrupted(const std::string& command, std::size_t n,
                                              const std::string& out_flag) {
    const std::string ref_out = out_flag.empty() ? "" : out_flag + " ref.csv";
    const std::string killed_out = out_flag.empty() ? "" : out_flag + " killed.csv";
    const Finished ref = run(command + ref_out + " --journal ref.h5", dir, "ref");
    ASSERT_EQ(ref.code, 0) << ref.err;
    const std::size_t total = rows(dir / "ref.h5", "runs");
    ASSERT_GT(total, n + 1) << "too short to be interrupted after " << n;
    ASSERT_TRUE(kill_after_rows(command + killed_out + " --journal killed.h5", dir,
                                dir / "killed.h5", "runs", n))
        << cli::read_file(dir / "killed.err");
    const std::size_t kept = rows(dir / "killed.h5", "runs");
    EXPECT_GE(kept, n);
    ASSERT_LT(kept, total) << "the killed run had finished";
    const Finished resumed = run(command + killed_out + " --journal killed.h5", dir, "resumed");
    ASSERT_EQ(resumed.code, 0) << resumed.err;
    EXPECT_NE(
        resumed.err.find("journal killed.h5: resuming, " + std::to_string(kept) + " finished runs"),
        std::string::npos)
        << resumed.err;
    EXPECT_NE(resumed.err.find("journal killed.h5: " + std::to_string(kept) + " runs reused, " +
                               std::to_string(total - kept) + " run (" + std::to_string(total) +
                               " in the journal)"),
              std::string::npos)
        << resumed.err;
    ASSERT_EQ(resumed.out.front(), '{') << resumed.out;
    EXPECT_EQ(deterministic_json(resumed.out), deterministic_json(ref.out));
    if (!out_flag.empty())
      EXPECT_EQ(cli::read_file(dir / "killed.csv"), cli::read_file(dir / "ref.csv"));
  }
};

std::string tiny_sweep() {
  return "[sweep]\nname = \"faults\"\nscenes = [\"compression\", \"bending\"]\n"
         "[base.compression]\ncompression = { diameter_mm = 40.0 }\n"
         "[base.bending]\nbending = { diameter_mm = 30.0, length_mm = 250.0, span_mm = 200.0 }\n"
         "[axes]\n\"material.mu_b\" = [0.0, 0.2]\n\"material.sigma_n_MPa\" = [0.5, 1.0]\n";
}

const std::string kCalibrate = "calibrate --sigma-c 3.1 --sigma-f 1.25 --threads 1 --json" + kSmall;

TEST_F(Faults, SweepKilledAndResumedGivesTheUninterruptedTable) {
  const std::string file = write("s.toml", tiny_sweep());
  expect_resume_is_uninterrupted("sweep " + file + " --jobs 1 --quiet", "table", 3, 0);
}

TEST_F(Faults, LatticeCalibrationKilledAndResumedGivesTheUninterruptedResult) {
  expect_resume_is_uninterrupted(kCalibrate, "journal", 2, 0);
}

TEST_F(Faults, EnsembleCalibrationKilledAndResumedGivesTheUninterruptedResult) {
  expect_resume_is_uninterrupted(kCalibrate +
                                     " --set imperfections.position_jitter=0.0005 "
                                     "--realizations 2 --max-evaluations 4 --no-sensitivity",
                                 "journal", 2, 0);
}

TEST_F(Faults, PosteriorCalibrationKilledAndResumedGivesTheUninterruptedPosterior) {
  const std::string file =
      write("p.toml",
            "[targets]\nsigma_c_MPa = 3.1\nsigma_f_MPa = 1.25\nscatter = 0.05\n"
            "[method]\nsensitivity = false\n[posterior]\ndesign_points = 6\niterations = 1\n"
            "batch = 4\npredictive = 2\nsamples = 2000\n");
  // Killed inside the posterior's design: the point fit takes 3 rows here.
  expect_resume_is_uninterrupted("calibrate " + file + " --posterior --threads 1 --json" + kSmall,
                                 "journal", 6, 0);
  std::vector<hsize_t> da, db;
  const std::vector<double> a =
      io::read_doubles((dir / "ref.h5").string(), "/result/posterior_samples", &da);
  const std::vector<double> b =
      io::read_doubles((dir / "killed.h5").string(), "/result/posterior_samples", &db);
  EXPECT_EQ(da, db);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a[i]), std::bit_cast<std::uint64_t>(b[i])) << i;
}

// study resolution --journals: one journal per size; killed during the first size and run
// again, every size's journal and the printed laws and transfer check are the uninterrupted
// study's.
TEST_F(Faults, ResolutionStudyKilledAndResumedGivesTheUninterruptedStudy) {
  // h / D 2 and 2.5: D = 37.5 and 30 mm in compression, a second per size.
  const std::string command =
      "study resolution --sigma-c 3.1 --sigma-f 1.25 --spheres-across 2,2.5 --max-evaluations 3"
      " --quiet --set bending.length_mm=300 --set bending.span_mm=240"
      " --set bending.loading_speed_m_s=0.0125 --journals ";
  const Finished ref = run(command + "ref", dir, "ref");
  ASSERT_EQ(ref.code, 0) << ref.err;
  ASSERT_GT(rows(dir / "ref_hD2.h5", "journal"), 1u);
  ASSERT_TRUE(kill_after_rows(command + "killed", dir, dir / "killed_hD2.h5", "journal", 1))
      << cli::read_file(dir / "killed.err");
  EXPECT_FALSE(fs::exists(dir / "killed_hD2.5.h5"));
  const Finished resumed = run(command + "killed", dir, "resumed");
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  expect_same_rows(dir / "ref_hD2.h5", dir / "killed_hD2.h5", "journal");
  expect_same_rows(dir / "ref_hD2.5.h5", dir / "killed_hD2.5.h5", "journal");
  const std::size_t laws = ref.out.find("Size laws");
  ASSERT_NE(laws, std::string::npos) << ref.out;
  EXPECT_EQ(resumed.out.substr(resumed.out.find("Size laws")), ref.out.substr(laws));
}

// invert's forward pairs (the probe, the table, every round of checks) through --journal.
const std::string kInvert = "invert pairs.csv --range 0,0.6 --threads 1 --json" + kSmall;
const std::string kPairs = "id,sigma_c_MPa,sigma_f_MPa\na,3.1,1.25\nb,2.8,1.2\nc,3.4,1.3\n";

TEST_F(Faults, InvertKilledAndResumedGivesTheUninterruptedResult) {
  write("pairs.csv", kPairs);
  expect_journal_resume_is_uninterrupted(kInvert + " --table-points 4", 4, " --out");
}

// validate of an ensemble calibration: the fresh-seed ensemble and the seeded variants through
// --journal.
TEST_F(Faults, ValidateKilledAndResumedGivesTheUninterruptedResult) {
  const Finished fit = run(kCalibrate +
                               " --set imperfections.position_jitter=0.0005 --realizations 2"
                               " --max-evaluations 2 --no-sensitivity --out fit.h5",
                           dir, "fit");
  ASSERT_TRUE(fit.code == 0 || fit.code == 4) << fit.err;
  const std::string command =
      "validate fit.h5 --realizations 3 --seeds 2 --dt-fractions 0.7 --json";
  expect_journal_resume_is_uninterrupted(command, 3, "");
  // Another validation (other variants) on the same journal is refused.
  const Finished other =
      run("validate fit.h5 --realizations 3 --seeds 1 --journal killed.h5", dir, "other");
  EXPECT_EQ(other.code, 2) << other.err;
  EXPECT_NE(other.err.find("killed.h5 belongs to another run"), std::string::npos) << other.err;
}

// A run journal of another problem is refused naming the file, and kept; --restart discards it.
// A damaged row is refused naming the row and the column; a second writer is refused.
TEST_F(Faults, MismatchedRunJournalIsRefusedAndRestartDiscardsIt) {
  write("pairs.csv", kPairs);
  const std::string command = kInvert + " --table-points 4 --check none --journal j.h5";
  ASSERT_EQ(run(command, dir, "first").code, 0);
  const std::size_t first = rows(dir / "j.h5", "runs");
  ASSERT_EQ(first, 5u);  // the probe and the table
  const Finished other =
      run(kInvert + " --check none --table-points 3 --journal j.h5", dir, "other");
  EXPECT_EQ(other.code, 2) << other.err;
  EXPECT_NE(other.err.find("invert: --journal: table file j.h5 belongs to another run"),
            std::string::npos)
      << other.err;
  EXPECT_EQ(rows(dir / "j.h5", "runs"), first);
  const Finished restarted =
      run(kInvert + " --check none --table-points 3 --journal j.h5 --restart", dir, "restarted");
  EXPECT_EQ(restarted.code, 0) << restarted.err;
  EXPECT_NE(restarted.err.find("journal j.h5: new"), std::string::npos) << restarted.err;
  EXPECT_NE(restarted.err.find("journal j.h5: 0 runs reused, 4 run (4 in the journal)"),
            std::string::npos)
      << restarted.err;

  const std::string path = (dir / "j.h5").string();
  {
    const io::TableFile old = io::TableFile::open(path, "runs");
    std::vector<io::Row> rows;
    for (std::size_t k = 0; k < old.rows(); ++k) rows.push_back(old.row(k));
    rows.at(1).at(old.column_index("realizations")) = std::int64_t{-5};
    io::TableFile t = io::TableFile::create(path, old.spec());
    t.append_many(rows);
  }
  const std::string again = kInvert + " --check none --table-points 3 --journal j.h5";
  const Finished damaged = run(again, dir, "damaged");
  EXPECT_EQ(damaged.code, 2) << damaged.err;
  EXPECT_NE(damaged.err.find("invert run journal j.h5: row 1, column 'realizations': -5"),
            std::string::npos)
      << damaged.err;

  const io::OutputLock held(path, "an invert run journal");  // another process's
  const Finished second = run(again + " --restart", dir, "second");
  EXPECT_EQ(second.code, 2) << second.err;
  EXPECT_NE(second.err.find("j.h5 is being written by another icedem"), std::string::npos)
      << second.err;
}

// A second calibration on a journal another one is writing is refused before it reads or
// writes; once the first is SIGKILLed the same command resumes it.
TEST_F(Faults, SecondWriterIsRefusedAndAKilledHolderDoesNotBlock) {
  const std::string command =
      kCalibrate + " --max-evaluations 6 --tolerance 1e-6 --no-sensitivity --out one.h5";
  const pid_t first = start(command, dir, "first");
  const auto until = Clock::now() + std::chrono::seconds(60);
  while (rows(dir / "one.h5", "journal") < 1 && Clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const Finished second = run(command, dir, "second");
  EXPECT_EQ(second.code, 2) << second.err;
  EXPECT_NE(second.err.find("one.h5 is being written by another icedem"), std::string::npos)
      << second.err;
  EXPECT_NE(second.err.find("calibration journal"), std::string::npos) << second.err;
  ::kill(first, SIGKILL);
  ASSERT_EQ(wait_code(first), -SIGKILL);
  const std::size_t kept = rows(dir / "one.h5", "journal");
  EXPECT_GE(kept, 1u);
  const Finished resumed = run(command, dir, "resumed");
  EXPECT_EQ(resumed.code, 4) << resumed.err;  // the tolerance is out of reach on purpose
  EXPECT_NE(resumed.err.find("resuming"), std::string::npos) << resumed.err;
}

TEST_F(Faults, SecondSweepOnTheSameTableIsRefused) {
  const std::string file = write("s.toml", tiny_sweep());
  const io::OutputLock held((dir / "t.h5").string(), "a sweep table");  // another process's
  const pid_t pid = start("sweep " + file + " --out t.h5 --quiet", dir, "second");
  // flock locks belong to the open file: a child of this process holding no descriptor of it
  // is another writer.
  EXPECT_EQ(wait_code(pid), 2) << cli::read_file(dir / "second.err");
  EXPECT_NE(cli::read_file(dir / "second.err").find("t.h5 is being written by another icedem"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "t.h5"));
}

TEST_F(Faults, DamagedJournalIsRefusedNamingFileRowAndColumn) {
  const std::string command = kCalibrate + " --max-evaluations 2 --no-sensitivity --out j.h5";
  ASSERT_EQ(run(command, dir, "first").code, 4);
  const std::string path = (dir / "j.h5").string();
  {
    const io::TableFile old = io::TableFile::open(path, "journal");
    std::vector<io::Row> rows;
    for (std::size_t k = 0; k < old.rows(); ++k) rows.push_back(old.row(k));
    rows.at(1).at(old.column_index("sigma_n_MPa")) = std::numeric_limits<double>::quiet_NaN();
    io::TableFile t = io::TableFile::create(path, old.spec());
    t.append_many(rows);
  }
  const Finished again = run(command, dir, "again");
  EXPECT_EQ(again.code, 2) << again.err;
  EXPECT_NE(again.err.find("calibration journal j.h5: row 1, column 'sigma_n_MPa': nan"),
            std::string::npos)
      << again.err;
}

}  // namespace
