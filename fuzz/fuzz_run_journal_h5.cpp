// The reader a resumed `icedem invert --journal` or `icedem validate --journal` trusts
// (cal::RunJournal on an existing file, through io::TableFile::open_or_create: the file's seal,
// its row checksums, then the row checks of calibrate/workflow/run_journal.cpp). The kind and the
// problem are the ones the file names (its `kind` attribute and /problem text), so the fuzzer
// reaches the row checks rather than stopping at "another problem". Refusals must be
// io::TableMismatch (its TableDamaged included) or, for a file HDF5 cannot read,
// std::runtime_error. Accepted rows must hold what the checks promise, and every row of an
// invert journal must answer its point from the journal, without a run, with the row's strengths.
//
// Nearly every byte-level mutation of a sealed file breaks its seal, so the rows behind it would
// hardly be reached: half of the mutations of a readable journal instead change one cell to a
// value at or beyond the edge of its range and write the file again through io::TableFile, row
// checksums and seal included (fuzz/table_mutator.h).
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>

#include "calibrate/workflow/run_journal.h"
#include "fuzz/fuzz_common.h"
#include "fuzz/table_mutator.h"
#include "io/table_file.h"

namespace {

using io::cell_number;

// The kind a file's `kind` attribute names, if it is a run journal.
std::optional<cal::RunKind> kind_of(const io::TableFile& t) {
  if (t.spec().kind == "invert run journal") return cal::RunKind::Point;
  if (t.spec().kind == "validate run journal") return cal::RunKind::Scene;
  return std::nullopt;
}

double number(const io::TableFile& t, std::size_t row, const char* column) {
  return cell_number(t.row(row)[t.column_index(column)]);
}

bool finite_or_nan(double v) {
  return std::isfinite(v) || std::isnan(v);
}

// A count the journal hands to an int (realizations, broken bonds): in [lowest, INT_MAX].
void check_count(const io::TableFile& t, std::size_t k, const char* column, double lowest) {
  const double v = number(t, k, column);
  if (!(v >= lowest && v <= std::numeric_limits<int>::max()))
    fuzz::violated("an accepted run journal row holds a count out of range", column);
}

void check_point_row(const io::TableFile& t, std::size_t k) {
  for (const char* c : {"sigma_n_MPa", "sigma_s_MPa"})
    if (!(std::isfinite(number(t, k, c)) && number(t, k, c) > 0))
      fuzz::violated("an accepted invert journal row holds a non-positive parameter", c);
  if (!(std::isfinite(number(t, k, "mu_b")) && number(t, k, "mu_b") >= 0))
    fuzz::violated("an accepted invert journal row holds a negative mu_b", std::to_string(k));
  for (const char* c : {"need_c", "need_f", "ok"})
    if (number(t, k, c) != 0 && number(t, k, c) != 1)
      fuzz::violated("an accepted invert journal row holds a flag that is not 0 or 1", c);
  check_count(t, k, "realizations", 1);
  for (const char* c : {"sigma_c_MPa", "sigma_f_MPa", "sigma_c_sem_MPa", "sigma_f_sem_MPa",
                        "sigma_c_cv", "sigma_f_cv"})
    if (!finite_or_nan(number(t, k, c)))
      fuzz::violated("an accepted invert journal row holds an infinite value", c);
  if (number(t, k, "ok") == 1)
    for (const char* test : {"c", "f"}) {
      const double v = number(t, k, (std::string("sigma_") + test + "_MPa").c_str());
      if (number(t, k, (std::string("need_") + test).c_str()) == 1 && !(v > 0))
        fuzz::violated("an accepted run (ok = 1) lacks a strength it was asked for", test);
    }
}

void check_scene_row(const io::TableFile& t, std::size_t k) {
  const std::string& scene = std::get<std::string>(t.row(k)[t.column_index("scene")]);
  if (scene != "compression" && scene != "bending")
    fuzz::violated("an accepted validate journal row names another scene", scene);
  const double status = number(t, k, "status");
  if (!(status >= 0 && status <= static_cast<double>(dem::Status::Cancelled)))
    fuzz::violated("an accepted validate journal row holds no run status", std::to_string(k));
  if (status == static_cast<double>(dem::Status::Ok) &&
      !std::isfinite(number(t, k, "peak_stress_MPa")))
    fuzz::violated("a completed run in the journal has no peak", std::to_string(k));
  check_count(t, k, "realizations", 1);
  check_count(t, k, "broken_tension", 0);
  check_count(t, k, "broken_shear", 0);
  if (std::get<std::string>(t.row(k)[t.column_index("config")]).empty())
    fuzz::violated("an accepted validate journal row has no configuration", std::to_string(k));
}

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// Every row's point, asked again with the row's tests, is answered from the journal (the inner
// executor must not run) with the strengths of the first row of that point.
void check_points_answered(cal::RunJournal& j, const io::TableFile& t) {
  const cal::BatchExecutor never = [](const std::vector<cal::Point>& points, bool, bool, int,
                                      const cal::PointDone&) {
    fuzz::violated("a point the journal holds was run again", std::to_string(points.size()));
  };
  const cal::BatchExecutor journaled = j.executor(never);
  for (std::size_t k = 0; k < t.rows(); ++k) {
    const cal::Point p{number(t, k, "sigma_n_MPa"), number(t, k, "sigma_s_MPa"),
                       number(t, k, "mu_b")};
    const bool need_c = number(t, k, "need_c") == 1, need_f = number(t, k, "need_f") == 1;
    std::size_t first = k;  // rows of the same point and tests: the journal keeps the first
    for (std::size_t i = 0; i < k && first == k; ++i)
      if (same_bits(number(t, i, "sigma_n_MPa"), p.sigma_n_MPa) &&
          same_bits(number(t, i, "sigma_s_MPa"), p.sigma_s_MPa) &&
          same_bits(number(t, i, "mu_b"), p.mu_b) && (number(t, i, "need_c") == 1) == need_c &&
          (number(t, i, "need_f") == 1) == need_f)
        first = i;
    journaled({p}, need_c, need_f, 1, [&](std::size_t, const cal::Strengths& s, double) {
      if (!same_bits(s.sigma_c_MPa, number(t, first, "sigma_c_MPa")) ||
          !same_bits(s.sigma_f_MPa, number(t, first, "sigma_f_MPa")) ||
          s.realizations != number(t, first, "realizations") ||
          s.ok != (number(t, first, "ok") == 1))
        fuzz::violated("a journaled point is answered with other strengths", std::to_string(k));
    });
  }
  if (j.reused() != static_cast<int>(t.rows()))
    fuzz::violated("the journal did not answer every row it holds", std::to_string(j.reused()));
}

}  // namespace

ICEDEM_FUZZ_TABLE_MUTATOR("runs")

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::write_input(data, size, "run_journal.h5");
  try {
    const io::TableFile raw = io::TableFile::open(path, "runs");
    const std::optional<cal::RunKind> kind = kind_of(raw);
    const auto problem = raw.spec().texts.find("problem");
    if (!kind || problem == raw.spec().texts.end()) return 0;
    cal::RunJournal j(path, *kind, problem->second, /*restart=*/false);
    if (j.rows() != raw.rows()) fuzz::violated("the journal lost rows", std::to_string(j.rows()));
    for (std::size_t k = 0; k < raw.rows(); ++k)
      *kind == cal::RunKind::Point ? check_point_row(raw, k) : check_scene_row(raw, k);
    if (*kind == cal::RunKind::Point) check_points_answered(j, raw);
  } catch (const io::TableMismatch&) {
  } catch (const std::runtime_error&) {  // not HDF5, not a table (io::OutputBusy cannot happen)
  }
  return 0;
}
