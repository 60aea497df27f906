// A calibration journal read back is checked as strictly as a file a user wrote
// (calibrate/workflow/journal_check.h, io/table_file.h, io/file_seal.h): damaged journals of the
// kinds a long calibration meets (a NaN bond strength, an infinite strength, a negative count, a
// point outside the bounds, a torn row, an edited or cut file) are refused with the file, the row
// and the column; a journal written before rows carried checksums, or before files were sealed, is
// still read. (Tests that edit the file with the HDF5 library reseal it, so that the row checks
// behind the seal are reached.)
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include "calibrate/workflow/journal.h"
#include "io/file_seal.h"
#include "io/table_file.h"

namespace {

namespace fs = std::filesystem;

cal::ParameterSpace space() {
  return cal::ParameterSpace({{cal::Param::SigmaN, 0.2, 2.0, 0.5, true, false, 0},
                              {cal::Param::Alpha, 0, 0, 0, false, true, 0.5},
                              {cal::Param::MuB, 0.0, 0.6, 0.3, false, false, 0}});
}

cal::Targets targets() {
  cal::Targets t;
  t.sigma_c_MPa = 3.1;
  t.sigma_f_MPa = 1.25;
  return t;
}

// Closed-form strengths: sigma_c = 4 sigma_n (1 + mu_b), sigma_f = 1.6 sigma_n.
cal::Strengths linear(const cal::Point& p, bool, bool) {
  cal::Strengths s;
  s.ok = true;
  s.sigma_c_MPa = 4 * p.sigma_n_MPa * (1 + p.mu_b);
  s.sigma_f_MPa = 1.6 * p.sigma_n_MPa;
  return s;
}

struct JournalTest : ::testing::Test {
  fs::path dir =
      fs::temp_directory_path() /
      ("icedem_test_journal_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
       "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  std::string path = (dir / "journal.h5").string();

  void SetUp() override {
    fs::create_directories(dir);
    cal::Objective o(linear, space(), targets());
    cal::JournalFile j(path, space(), targets(), "journal-test", {}, /*restart=*/true);
    for (const std::vector<double>& u : {std::vector<double>{0.5, 0.5}, {0.2, 0.7}, {0.8, 0.1}})
      j.append(o.evaluate(u), 1.0);
  }
  void TearDown() override { fs::remove_all(dir); }

  cal::JournalFile reopen() const {
    return cal::JournalFile(path, space(), targets(), "journal-test", {}, /*restart=*/false);
  }

  // Rewrites the journal through io::TableFile (so its checksums are valid) with one cell
  // replaced: what a writer bug would leave.
  void rewrite_cell(std::size_t row, const std::string& column, io::Cell value) const {
    const io::TableFile old = io::TableFile::open(path, "journal");
    std::vector<io::Row> rows;
    for (std::size_t k = 0; k < old.rows(); ++k) rows.push_back(old.row(k));
    rows.at(row).at(old.column_index(column)) = std::move(value);
    io::TableFile t = io::TableFile::create(path, old.spec());
    t.append_many(rows);
  }

  // Overwrites one float64 cell in place with the HDF5 library, checksums untouched: a torn
  // or edited row.
  void poke(std::size_t row, const std::string& column, double value) const {
    std::vector<double> v = io::TableFile::open(path, "journal").column_doubles(column);
    v.at(row) = value;
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t d = H5Dopen2(f, ("journal/" + column).c_str(), H5P_DEFAULT);
    ASSERT_GE(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
    H5Dclose(d);
    H5Fclose(f);
  }

  // The message the journal is refused with (empty if it is accepted).
  std::string refusal() const {
    try {
      reopen();
    } catch (const io::TableDamaged& e) {
      return e.what();
    }
    return "";
  }
};

void expect_names(const std::string& message, const std::string& path, const std::string& row,
                  const std::string& column) {
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find("row " + row), std::string::npos) << message;
  EXPECT_NE(message.find("'" + column + "'"), std::string::npos) << message;
}

TEST_F(JournalTest, AnIntactJournalIsReadBack) {
  EXPECT_EQ(refusal(), "");
  EXPECT_EQ(reopen().evaluations().size(), 3u);
}

TEST_F(JournalTest, ANaNBondStrengthIsRefused) {
  rewrite_cell(1, "sigma_n_MPa", std::numeric_limits<double>::quiet_NaN());
  expect_names(refusal(), path, "1", "sigma_n_MPa");
}

TEST_F(JournalTest, AnInfiniteStrengthIsRefused) {
  rewrite_cell(2, "sigma_c_MPa", std::numeric_limits<double>::infinity());
  expect_names(refusal(), path, "2", "sigma_c_MPa");
}

TEST_F(JournalTest, ANegativeRealizationCountIsRefused) {
  rewrite_cell(0, "realizations", std::int64_t{-5});
  expect_names(refusal(), path, "0", "realizations");
}

// A count an int cannot hold (the calibration reads realizations into one): 2^63 - 1 would
// otherwise come back as -1.
TEST_F(JournalTest, ARealizationCountBeyondAnIntIsRefused) {
  rewrite_cell(0, "realizations", std::numeric_limits<std::int64_t>::max());
  expect_names(refusal(), path, "0", "realizations");
  EXPECT_NE(refusal().find("is not an integer >= 1 and <= 2147483647"), std::string::npos)
      << refusal();
}

TEST_F(JournalTest, APointOutsideTheBoundsIsRefused) {
  // mu_b = 0.9 against bounds [0, 0.6]; its unit coordinate stays inside [0, 1].
  rewrite_cell(1, "mu_b", 0.9);
  const std::string m = refusal();
  expect_names(m, path, "1", "mu_b");
  EXPECT_NE(m.find("bounds"), std::string::npos) << m;
}

TEST_F(JournalTest, AFixedParameterOffItsValueIsRefused) {
  // alpha is fixed at 0.5: a sigma_s that is not half of sigma_n is not this problem's point.
  rewrite_cell(0, "sigma_s_MPa", 0.9);
  expect_names(refusal(), path, "0", "alpha");
}

TEST_F(JournalTest, AnEditedFileFailsItsSealBeforeHdf5ReadsIt) {
  poke(1, "sigma_f_MPa", 1.2500001);
  const std::string m = refusal();
  EXPECT_NE(m.find(path), std::string::npos) << m;
  EXPECT_NE(m.find("whole-file checksum"), std::string::npos) << m;
}

TEST_F(JournalTest, ATornRowFailsItsChecksum) {
  // The file resealed after the edit (as if the seal had been forged): the row checksum still
  // finds the changed cell.
  poke(1, "sigma_f_MPa", 1.2500001);
  io::seal_file(path);
  const std::string m = refusal();
  EXPECT_NE(m.find(path), std::string::npos) << m;
  EXPECT_NE(m.find("row 1 does not match its checksum"), std::string::npos) << m;
}

TEST_F(JournalTest, ACutFileFailsItsSeal) {
  fs::resize_file(path, fs::file_size(path) - 100);
  EXPECT_NE(refusal().find("whole-file checksum"), std::string::npos) << refusal();
}

// A file written before seals (no user block: the HDF5 signature at byte 0), such as the fuzz
// seeds, is read as it is.
TEST(JournalSeal, AnUnsealedFileIsRead) {
  const std::string seed = std::string(ICEDEM_SOURCE_DIR) + "/fuzz/seeds/h5/lattice.h5";
  std::string why;
  ASSERT_EQ(io::check_seal(seed, why), io::Seal::Unsealed);
  EXPECT_GT(io::TableFile::open(seed, "journal").rows(), 0u);
}

TEST_F(JournalTest, ALostChecksumIsFound) {
  // One row more than checksums: a row appended by hand, or a file cut and pasted.
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(H5Ldelete(f, io::checksum_dataset("journal").c_str(), H5P_DEFAULT), 0);
  const std::int64_t one = 0;
  const hsize_t n = 1;
  const hid_t sp = H5Screate_simple(1, &n, nullptr);
  const hid_t d = H5Dcreate2(f, io::checksum_dataset("journal").c_str(), H5T_STD_I64LE, sp,
                             H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &one);
  H5Dclose(d);
  H5Sclose(sp);
  H5Fclose(f);
  io::seal_file(path);
  EXPECT_NE(refusal().find("1 checksums for 3 rows"), std::string::npos) << refusal();
}

// A journal without checksums (as written before rows carried them) is read, its values still
// checked, and the checksums are added by its next write.
TEST_F(JournalTest, AJournalWithoutChecksumsIsReadAndGainsThem) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(H5Ldelete(f, io::checksum_dataset("journal").c_str(), H5P_DEFAULT), 0);
  H5Fclose(f);
  io::seal_file(path);
  {
    cal::JournalFile j = reopen();
    ASSERT_EQ(j.evaluations().size(), 3u);
    cal::Objective o(linear, space(), targets());
    j.append(o.evaluate({0.4, 0.4}), 2.0);
  }
  poke(3, "cost", 0.123);
  io::seal_file(path);
  EXPECT_NE(refusal().find("row 3 does not match its checksum"), std::string::npos);
}

TEST_F(JournalTest, AJournalWithoutChecksumsIsStillRangeChecked) {
  rewrite_cell(2, "sigma_n_MPa", -1.0);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(H5Ldelete(f, io::checksum_dataset("journal").c_str(), H5P_DEFAULT), 0);
  H5Fclose(f);
  io::seal_file(path);
  expect_names(refusal(), path, "2", "sigma_n_MPa");
}

}  // namespace
