// TableFile: create, append, reopen, resume rules, type checks, and a file that stays readable
// when its writer is SIGKILLed at a random moment.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "io/hdf5_file.h"
#include "io/table_file.h"

namespace fs = std::filesystem;
using io::Cell;
using io::Column;
using io::Row;
using io::TableFile;

namespace {

class Table : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("icedem_table_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = (dir_ / "sweep.h5").string();
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }
  fs::path dir_;
  std::string path_;
};

io::TableSpec sweep_spec(const std::string& fingerprint = "sha256:abc") {
  io::TableSpec s;
  s.columns = {{"sigma_c", Column::Type::Float64, "Pa"},
               {"seed", Column::Type::Int64, ""},
               {"status", Column::Type::String, ""}};
  s.fingerprint = fingerprint;
  s.kind = "sweep";
  s.attributes = {{"icedem_version", "0.1.0"}};
  s.texts = {{"sweep_toml", "[sweep]\nseeds = [1, 2]\n"}};
  return s;
}

// Row i of the kill test: every cell derives from i, so a torn row would show.
Row numbered_row(std::int64_t i) {
  return {0.5 * static_cast<double>(i), i, "row " + std::to_string(i)};
}

}  // namespace

TEST_F(Table, CreateAppendReopen) {
  TableFile t = TableFile::create(path_, sweep_spec());
  EXPECT_EQ(t.rows(), 0u);
  t.append({2.5e6, std::int64_t{1}, "ok"});
  t.append_many({{3.0e6, std::int64_t{2}, "ok"}, {0.0, std::int64_t{3}, "diverged"}});
  EXPECT_EQ(t.rows(), 3u);

  const TableFile r = TableFile::open(path_);
  EXPECT_EQ(r.path(), path_);
  EXPECT_EQ(r.fingerprint(), "sha256:abc");
  EXPECT_EQ(r.spec().kind, "sweep");
  EXPECT_EQ(r.spec().attributes, sweep_spec().attributes);
  EXPECT_EQ(r.spec().texts, sweep_spec().texts);
  EXPECT_EQ(r.columns(), sweep_spec().columns);
  ASSERT_EQ(r.rows(), 3u);
  EXPECT_EQ(r.row(2), (Row{0.0, std::int64_t{3}, "diverged"}));
  EXPECT_EQ(r.column_doubles("sigma_c"), (std::vector<double>{2.5e6, 3.0e6, 0.0}));
  EXPECT_EQ(r.column_doubles("seed"), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(r.column_strings("status"), (std::vector<std::string>{"ok", "ok", "diverged"}));
  EXPECT_THROW(r.column_doubles("status"), std::invalid_argument);
  EXPECT_THROW(r.column_doubles("nope"), std::invalid_argument);
  EXPECT_EQ(listing(), std::vector<std::string>{"sweep.h5"});
  // Plain HDF5 underneath: one dataset per column.
  EXPECT_EQ(io::read_doubles(path_, "/table/sigma_c"), (std::vector<double>{2.5e6, 3.0e6, 0.0}));
  EXPECT_EQ(io::read_attribute_string(path_, "/table/sigma_c", "unit"), "Pa");
}

TEST_F(Table, EmptyTableRoundTrips) {
  TableFile::create(path_, sweep_spec());
  const TableFile r = TableFile::open(path_);
  EXPECT_EQ(r.rows(), 0u);
  EXPECT_EQ(r.columns(), sweep_spec().columns);
  EXPECT_TRUE(r.column_doubles("sigma_c").empty());
}

TEST_F(Table, AppendChecksTypes) {
  TableFile t = TableFile::create(path_, sweep_spec());
  EXPECT_THROW(t.append({1.0, std::int64_t{1}}), std::invalid_argument);  // too short
  EXPECT_THROW(t.append({1.0, 1.0, "x"}), std::invalid_argument);         // int column
  EXPECT_THROW(t.append({std::int64_t{1}, std::int64_t{1}, "x"}), std::invalid_argument);
  EXPECT_THROW(t.append_many({{1.0, std::int64_t{1}, "x"}, {1.0, std::int64_t{1}, 2.0}}),
               std::invalid_argument);  // all or nothing
  EXPECT_EQ(t.rows(), 0u);
  EXPECT_EQ(TableFile::open(path_).rows(), 0u);
}

TEST_F(Table, SpecIsValidated) {
  io::TableSpec s = sweep_spec();
  s.columns.push_back(s.columns[0]);
  EXPECT_THROW(TableFile::create(path_, s), std::invalid_argument);
  s = sweep_spec();
  s.columns[1].name = "a/b";
  EXPECT_THROW(TableFile::create(path_, s), std::invalid_argument);
  s = sweep_spec();
  s.attributes["fingerprint"] = "x";
  EXPECT_THROW(TableFile::create(path_, s), std::invalid_argument);
  EXPECT_TRUE(listing().empty());
}

TEST_F(Table, OpenNamesThePathOfAMissingOrForeignFile) {
  auto message = [](const std::string& path) -> std::string {
    try {
      TableFile::open(path);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message(path_).find(path_), std::string::npos);
  const std::string text = (dir_ / "notes.h5").string();
  std::ofstream(text) << "not hdf5\n";
  EXPECT_NE(message(text).find(text), std::string::npos);
  // An HDF5 file that is not a table.
  const std::string other = (dir_ / "other.h5").string();
  io::write_atomically(other, [](const std::string& tmp) { io::h5::create_file(tmp).close(); });
  EXPECT_NE(message(other).find("not a table"), std::string::npos) << message(other);
}

TEST_F(Table, OpenOrCreateResumesTheSameRun) {
  {
    TableFile t = TableFile::open_or_create(path_, sweep_spec(), false);
    t.append({1.0, std::int64_t{1}, "ok"});
  }
  TableFile t = TableFile::open_or_create(path_, sweep_spec(), false);
  ASSERT_EQ(t.rows(), 1u);
  t.append({2.0, std::int64_t{2}, "ok"});
  EXPECT_EQ(TableFile::open(path_).column_doubles("seed"), (std::vector<double>{1, 2}));
}

TEST_F(Table, OpenOrCreateRefusesAnotherRun) {
  TableFile::open_or_create(path_, sweep_spec(), false).append({1.0, std::int64_t{1}, "ok"});
  try {
    TableFile::open_or_create(path_, sweep_spec("sha256:other"), false);
    FAIL() << "expected TableMismatch";
  } catch (const io::TableMismatch& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("--restart"), std::string::npos) << what;
    EXPECT_NE(what.find("fingerprint"), std::string::npos) << what;
    EXPECT_NE(what.find(path_), std::string::npos) << what;
  }
  io::TableSpec other_columns = sweep_spec();
  other_columns.columns[0].unit = "MPa";
  EXPECT_THROW(TableFile::open_or_create(path_, other_columns, false), io::TableMismatch);
  io::TableSpec other_kind = sweep_spec();
  other_kind.kind = "calibration journal";
  EXPECT_THROW(TableFile::open_or_create(path_, other_kind, false), io::TableMismatch);
  // A file that is not a table cannot be resumed either.
  const std::string text = (dir_ / "notes.h5").string();
  std::ofstream(text) << "not hdf5\n";
  EXPECT_THROW(TableFile::open_or_create(text, sweep_spec(), false), io::TableMismatch);
  // Nothing was touched.
  EXPECT_EQ(TableFile::open(path_).rows(), 1u);
}

TEST_F(Table, RestartDiscardsTheOldFile) {
  TableFile::open_or_create(path_, sweep_spec(), false).append({1.0, std::int64_t{1}, "ok"});
  TableFile t = TableFile::open_or_create(path_, sweep_spec("sha256:new"), true);
  EXPECT_EQ(t.rows(), 0u);
  const TableFile r = TableFile::open(path_);
  EXPECT_EQ(r.rows(), 0u);
  EXPECT_EQ(r.fingerprint(), "sha256:new");
}

TEST_F(Table, StaleTemporariesOfDeadWritersAreRemoved) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) _exit(0);
  ASSERT_EQ(waitpid(child, nullptr, 0), child);
  const std::string dead = path_ + ".tmp." + std::to_string(child);
  const std::string live = path_ + ".tmp." + std::to_string(::getppid());  // our parent is alive
  std::ofstream(dead) << "torn";
  std::ofstream(live) << "in progress";
  TableFile::open_or_create(path_, sweep_spec(), false);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(live));
}

// The writer is killed at a random moment while it appends, mid-rewrite or not; the file must
// always read back as a whole table of complete rows, and the next open must clean up the dead
// writer's temporary.
TEST_F(Table, SurvivesSigkill) {
  TableFile::create(path_, sweep_spec());
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<int> delay_ms(0, 60);
  std::size_t rows = 0;
  for (int round = 0; round < 5; ++round) {
    int pipe_fd[2];
    ASSERT_EQ(pipe(pipe_fd), 0);
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      close(pipe_fd[0]);
      try {
        TableFile t = TableFile::open(path_);
        for (auto i = static_cast<std::int64_t>(t.rows());; ++i) {
          t.append(numbered_row(i));
          if (write(pipe_fd[1], "+", 1) != 1) break;  // tells the parent appends are under way
        }
      } catch (...) {
      }
      _exit(1);
    }
    close(pipe_fd[1]);
    // The delay counts from the first completed append, so a slow disk cannot make every kill
    // land before the writer has started.
    char c = 0;
    const bool started = read(pipe_fd[0], &c, 1) == 1;
    if (started) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
    kill(child, SIGKILL);
    close(pipe_fd[0]);
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(started && WIFSIGNALED(status))
        << "the writer stopped by itself in round " << round;

    const TableFile t = TableFile::open_or_create(path_, sweep_spec(), false);
    ASSERT_GT(t.rows(), rows) << "round " << round;
    rows = t.rows();
    for (std::size_t i = 0; i < rows; ++i)
      ASSERT_EQ(t.row(i), numbered_row(static_cast<std::int64_t>(i))) << "row " << i;
    EXPECT_EQ(listing(), std::vector<std::string>{"sweep.h5"}) << "round " << round;
  }
}
