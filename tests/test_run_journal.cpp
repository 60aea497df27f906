// The journals of finished forward runs (calibrate/workflow/run_journal.h): a batch through the
// journal's executor runs only the points the journal lacks and hands back the stored strengths
// bit for bit, in the batch's order; a scene run is answered from its resolved configuration; a
// journal of another problem, a damaged row (out of range, an accepted run without its strength,
// a count too large, an unknown status, the largest int64) and a second writer are refused naming
// the file, the row and the column; the fuzz seeds (fuzz/seeds/run_journal_h5) resume as the
// journals they are.
#include <gtest/gtest.h>

#include <atomic>
#include <bit>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/problem/executor.h"
#include "calibrate/workflow/run_journal.h"
#include "io/output_lock.h"
#include "io/table_file.h"

namespace {

namespace fs = std::filesystem;

// Closed-form strengths, so that a reused row can be told from a fresh run only by the count.
cal::Strengths linear(const cal::Point& p, bool, bool) {
  cal::Strengths s;
  s.ok = true;
  s.sigma_c_MPa = 4 * p.sigma_n_MPa * (1 + p.mu_b);
  s.sigma_f_MPa = 1.6 * p.sigma_n_MPa / 3;
  return s;
}

struct Counting {
  std::atomic<int> runs{0};
  cal::BatchExecutor executor() {
    return cal::thread_executor([this](const cal::Point& p, bool c, bool f) {
      ++runs;
      return linear(p, c, f);
    });
  }
};

class RunJournal : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() /
                 ("test_run_journal_" +
                  std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
  std::string path = (dir / "j.h5").string();
  void SetUp() override {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }

  // Rewrites the journal with one cell of row `row` changed (sealed and checksummed again, so
  // that the row checks behind the seal are reached).
  void edit(std::size_t row, const std::string& column, const io::Cell& value) const {
    const io::TableFile old = io::TableFile::open(path, "runs");
    std::vector<io::Row> rows;
    for (std::size_t k = 0; k < old.rows(); ++k) rows.push_back(old.row(k));
    rows.at(row).at(old.column_index(column)) = value;
    io::TableFile t = io::TableFile::create(path, old.spec());
    t.append_many(rows);
  }
  // The message of the TableDamaged that opening the journal throws ("" = none).
  std::string refusal(cal::RunKind kind, const std::string& problem) const {
    try {
      cal::RunJournal j(path, kind, problem, false);
    } catch (const io::TableDamaged& e) {
      return e.what();
    }
    return "";
  }
};

const std::vector<cal::Point> kPoints = {{0.5, 0.5, 0.1}, {0.7, 0.35, 0.2}, {0.9, 0.9, 0.0}};

std::vector<cal::Strengths> batch(cal::RunJournal& j, Counting& inner,
                                  const std::vector<cal::Point>& points) {
  return cal::run_points(j.executor(inner.executor()), points, true, true, 2);
}

TEST_F(RunJournal, ABatchRunsOnlyThePointsTheJournalLacks) {
  Counting first;
  {
    cal::RunJournal j(path, cal::RunKind::Point, "problem A", false);
    batch(j, first, {kPoints[0], kPoints[1]});
    EXPECT_EQ(first.runs, 2);
    EXPECT_EQ(j.rows(), 2u);
  }
  Counting second;
  cal::RunJournal j(path, cal::RunKind::Point, "problem A", false);
  EXPECT_EQ(j.resumed(), 2u);
  // The new point in the middle: the answers keep the batch's order.
  const std::vector<cal::Point> points = {kPoints[1], kPoints[2], kPoints[0]};
  const std::vector<cal::Strengths> got = batch(j, second, points);
  EXPECT_EQ(second.runs, 1);
  EXPECT_EQ(j.reused(), 2);
  EXPECT_EQ(j.ran(), 1);
  ASSERT_EQ(got.size(), 3u);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const cal::Strengths want = linear(points[i], true, true);
    EXPECT_TRUE(got[i].ok);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(got[i].sigma_c_MPa),
              std::bit_cast<std::uint64_t>(want.sigma_c_MPa))
        << i;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(got[i].sigma_f_MPa),
              std::bit_cast<std::uint64_t>(want.sigma_f_MPa))
        << i;
    EXPECT_EQ(got[i].realizations, 1);
    EXPECT_TRUE(std::isnan(got[i].sigma_c_sem_MPa));
  }
  // Another test asked for at a journaled point is another run.
  cal::run_points(j.executor(second.executor()), {kPoints[0]}, true, false, 1);
  EXPECT_EQ(second.runs, 2);
}

TEST_F(RunJournal, AnotherProblemIsRefusedUnlessRestart) {
  Counting inner;
  {
    cal::RunJournal j(path, cal::RunKind::Point, "problem A", false);
    batch(j, inner, kPoints);
  }
  EXPECT_THROW(cal::RunJournal(path, cal::RunKind::Point, "problem B", false), io::TableMismatch);
  EXPECT_EQ(io::TableFile::open(path, "runs").rows(), 3u);  // left as it was
  EXPECT_THROW(cal::RunJournal(path, cal::RunKind::Scene, "problem A", false), io::TableMismatch);
  cal::RunJournal j(path, cal::RunKind::Point, "problem B", true);
  EXPECT_EQ(j.rows(), 0u);
}

TEST_F(RunJournal, ASecondWriterIsRefused) {
  cal::RunJournal j(path, cal::RunKind::Point, "problem A", false);
  // flock belongs to the open file: a second open, even in this process, is another writer.
  EXPECT_THROW(cal::RunJournal(path, cal::RunKind::Point, "problem A", false), io::OutputBusy);
}

TEST_F(RunJournal, DamagedPointRowsAreRefusedNamingRowAndColumn) {
  Counting inner;
  {
    cal::RunJournal j(path, cal::RunKind::Point, "p", false);
    batch(j, inner, kPoints);
  }
  const std::string where = "invert run journal " + path + ": row 1, column ";
  edit(1, "sigma_n_MPa", std::numeric_limits<double>::quiet_NaN());
  EXPECT_NE(refusal(cal::RunKind::Point, "p").find(where + "'sigma_n_MPa': nan is not a finite"),
            std::string::npos)
      << refusal(cal::RunKind::Point, "p");
  edit(1, "sigma_n_MPa", 0.7);
  edit(1, "sigma_f_MPa", std::numeric_limits<double>::quiet_NaN());
  EXPECT_NE(refusal(cal::RunKind::Point, "p")
                .find(where + "'sigma_f_MPa': an accepted run (ok = 1) without this strength"),
            std::string::npos)
      << refusal(cal::RunKind::Point, "p");
  edit(1, "sigma_f_MPa", 1.0);
  edit(1, "realizations", std::int64_t{1} << 40);
  EXPECT_NE(
      refusal(cal::RunKind::Point, "p")
          .find(where + "'realizations': 1099511627776 is not an integer >= 1 and <= 2147483647"),
      std::string::npos)
      << refusal(cal::RunKind::Point, "p");
  // The largest int64, which an int cannot hold either.
  edit(1, "realizations", std::numeric_limits<std::int64_t>::max());
  EXPECT_NE(refusal(cal::RunKind::Point, "p")
                .find(where + "'realizations': 9.2233720368547758e+18 is not an integer >= 1"),
            std::string::npos)
      << refusal(cal::RunKind::Point, "p");
  edit(1, "realizations", std::int64_t{1});
  edit(1, "need_c", std::int64_t{2});
  EXPECT_NE(refusal(cal::RunKind::Point, "p").find(where + "'need_c': 2 is not 0 or 1"),
            std::string::npos)
      << refusal(cal::RunKind::Point, "p");
  edit(1, "need_c", std::int64_t{1});
  EXPECT_EQ(refusal(cal::RunKind::Point, "p"), "");  // mended
}

const std::vector<std::string> kSmall = {"compression.diameter_mm=40"};

TEST_F(RunJournal, ASceneRunIsAnsweredByItsResolvedConfiguration) {
  const cal::DemForward forward({cal::default_compression_path(), kSmall},
                                {cal::default_bending_path(), {}});
  const cal::Point p{0.5, 0.5, 0.25};
  cal::SceneEdit seed;
  seed.seed = 7;
  seed.position_jitter = 0.0005;
  cal::SceneRun first, again, other;
  {
    cal::RunJournal j(path, cal::RunKind::Scene, "v", false);
    first = j.runner()(forward, cal::SceneKind::Compression, p, seed);
    EXPECT_EQ(j.ran(), 1);
  }
  {
    cal::RunJournal j(path, cal::RunKind::Scene, "v", false);
    again = j.runner()(forward, cal::SceneKind::Compression, p, seed);
    EXPECT_EQ(j.reused(), 1);
    EXPECT_EQ(j.ran(), 0);
    seed.seed = 8;  // another variant is another run
    other = j.runner()(forward, cal::SceneKind::Compression, p, seed);
    EXPECT_EQ(j.ran(), 1);
  }
  ASSERT_EQ(first.status, dem::Status::Ok) << first.message;
  EXPECT_EQ(std::bit_cast<std::uint64_t>(again.peak_stress_MPa),
            std::bit_cast<std::uint64_t>(first.peak_stress_MPa));
  EXPECT_EQ(again.broken_tension, first.broken_tension);
  EXPECT_EQ(again.broken_shear, first.broken_shear);
  EXPECT_NE(other.peak_stress_MPa, first.peak_stress_MPa);

  edit(0, "status", std::int64_t{9});
  EXPECT_NE(refusal(cal::RunKind::Scene, "v")
                .find("validate run journal " + path +
                      ": row 0, column 'status': 9 is not a run status (0 to 4)"),
            std::string::npos)
      << refusal(cal::RunKind::Scene, "v");
  edit(0, "status", std::numeric_limits<std::int64_t>::max());
  EXPECT_NE(refusal(cal::RunKind::Scene, "v")
                .find("column 'status': 9223372036854775807 is not a run status"),
            std::string::npos)
      << refusal(cal::RunKind::Scene, "v");
  edit(0, "status", std::int64_t{0});
  edit(0, "scene", std::string("shear"));
  EXPECT_NE(refusal(cal::RunKind::Scene, "v").find("column 'scene': 'shear' is not compression"),
            std::string::npos);
}

// The seeds of fuzz_run_journal_h5 (journals `icedem invert --journal` and `validate --journal`
// wrote) resume as journals of the problem they hold, every row kept: the fuzzer starts from
// files the reader accepts, of both kinds.
TEST_F(RunJournal, TheFuzzSeedsResume) {
  int points = 0, scenes = 0;
  for (const auto& e :
       fs::directory_iterator(fs::path(ICEDEM_SOURCE_DIR) / "fuzz/seeds/run_journal_h5")) {
    fs::copy_file(e.path(), path, fs::copy_options::overwrite_existing);
    const io::TableFile raw = io::TableFile::open(path, "runs");
    const bool point = raw.spec().kind == "invert run journal";
    const cal::RunJournal j(path, point ? cal::RunKind::Point : cal::RunKind::Scene,
                            raw.spec().texts.at("problem"), false);
    EXPECT_GT(raw.rows(), 0u) << e.path();
    EXPECT_EQ(j.resumed(), raw.rows()) << e.path();
    ++(point ? points : scenes);
  }
  EXPECT_GT(points, 0);
  EXPECT_GT(scenes, 0);
}

}  // namespace
