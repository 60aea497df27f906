#include "calibrate/workflow/journal_check.h"

#include <cmath>
#include <cstdint>
#include <cstdio>

namespace cal {

namespace {

// What a numeric cell may hold.
enum class Range {
  Positive,     // finite, > 0 (a strength parameter, alpha)
  NonNegative,  // finite, >= 0 (mu_b, times)
  Unit,         // finite, in [0, 1] (unit-box coordinates)
  Flag,         // 0 or 1
  Count,        // integer >= 1 (realizations)
  Index,        // integer >= 0
  FiniteOrNaN,  // finite, or NaN for "not measured" (strengths, standard errors, cv)
  Finite,       // finite (residuals and cost of an accepted row)
};

const char* describe(Range r) {
  switch (r) {
    case Range::Positive:
      return "a finite number > 0";
    case Range::NonNegative:
      return "a finite number >= 0";
    case Range::Unit:
      return "a number in [0, 1]";
    case Range::Flag:
      return "0 or 1";
    case Range::Count:
      return "an integer >= 1";
    case Range::Index:
      return "an integer >= 0";
    case Range::FiniteOrNaN:
      return "a finite number, or NaN when not measured";
    case Range::Finite:
      return "a finite number";
  }
  return "?";
}

bool allowed(Range r, double v) {
  switch (r) {
    case Range::Positive:
      return std::isfinite(v) && v > 0;
    case Range::NonNegative:
      return std::isfinite(v) && v >= 0;
    case Range::Unit:
      return std::isfinite(v) && v >= 0 && v <= 1;
    case Range::Flag:
      return v == 0 || v == 1;
    case Range::Count:
      return v >= 1;
    case Range::Index:
      return v >= 0;
    case Range::FiniteOrNaN:
      return std::isfinite(v) || std::isnan(v);
    case Range::Finite:
      return std::isfinite(v);
  }
  return false;
}

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

[[noreturn]] void refuse(const io::TableFile& t, std::size_t row, const std::string& column,
                         const std::string& why) {
  throw io::TableDamaged("calibration journal " + t.path() + ": row " + std::to_string(row) +
                         ", column '" + column + "': " + why +
                         " (the file was edited or damaged after it was written; move it aside "
                         "and rerun with --restart, or mend the row)");
}

double cell(const io::Row& r, std::size_t i) {
  return std::holds_alternative<double>(r[i]) ? std::get<double>(r[i])
                                              : static_cast<double>(std::get<std::int64_t>(r[i]));
}

struct Rule {
  std::string column;
  Range range;
  bool only_if_ok = false;  // residuals and cost mean something only for an accepted row
};

std::vector<Rule> rules(const io::TableFile& t, const ParameterSpace& space) {
  std::vector<Rule> out = {{"index", Range::Index},
                           {"sigma_n_MPa", Range::Positive},
                           {"sigma_s_MPa", Range::Positive},
                           {"mu_b", Range::NonNegative},
                           {"alpha", Range::Positive},
                           {"ok", Range::Flag},
                           {"run_ok", Range::Flag},
                           {"sigma_c_MPa", Range::FiniteOrNaN},
                           {"sigma_f_MPa", Range::FiniteOrNaN},
                           {"realizations", Range::Count},
                           {"sigma_c_sem_MPa", Range::FiniteOrNaN},
                           {"sigma_f_sem_MPa", Range::FiniteOrNaN},
                           {"sigma_c_cv", Range::FiniteOrNaN},
                           {"sigma_f_cv", Range::FiniteOrNaN},
                           {"cost", Range::Finite, true},
                           {"wall_s", Range::NonNegative},
                           {"elapsed_s", Range::NonNegative}};
  for (const std::string& n : space.free_names()) out.push_back({"u_" + n, Range::Unit});
  for (const io::Column& c : t.columns())
    if (c.name.rfind("r_", 0) == 0) out.push_back({c.name, Range::Finite, true});
  return out;
}

// The row's point against the problem: a free parameter within its bounds, a fixed one at its
// value (relative slack 1e-9 for the round trip through the unit box).
void check_bounds(const io::TableFile& t, std::size_t row, const Point& p,
                  const ParameterSpace& space) {
  for (const ParamSpec& s : space.specs()) {
    const double x = value_of(p, s.param);
    const double lo = s.fixed ? s.value : s.lower, hi = s.fixed ? s.value : s.upper;
    const double slack = 1e-9 * std::max(std::abs(lo), std::abs(hi));
    if (!(x >= lo - slack && x <= hi + slack))
      refuse(t, row, to_string(s.param),
             number(x) + " lies outside the problem's " +
                 (s.fixed ? "fixed value " + number(lo)
                          : "bounds [" + number(lo) + ", " + number(hi) + "]"));
  }
}

}  // namespace

void check_journal_rows(const io::TableFile& t, const ParameterSpace& space) {
  const std::vector<Rule> all = rules(t, space);
  std::vector<std::size_t> at;
  for (const Rule& r : all) at.push_back(t.column_index(r.column));
  const std::size_t i_ok = t.column_index("ok"), i_run = t.column_index("run_ok");
  const std::size_t i_sn = t.column_index("sigma_n_MPa"), i_ss = t.column_index("sigma_s_MPa");
  const std::size_t i_mu = t.column_index("mu_b");
  for (std::size_t k = 0; k < t.rows(); ++k) {
    const io::Row& row = t.row(k);
    const bool ok = cell(row, i_ok) == 1;
    for (std::size_t j = 0; j < all.size(); ++j) {
      if (all[j].only_if_ok && !ok) continue;
      const double v = cell(row, at[j]);
      if (!allowed(all[j].range, v))
        refuse(t, k, all[j].column, number(v) + " is not " + describe(all[j].range));
    }
    if (ok && cell(row, i_run) != 1)
      refuse(t, k, "ok", "an accepted point (ok = 1) whose runs failed (run_ok = 0)");
    check_bounds(t, k, Point{cell(row, i_sn), cell(row, i_ss), cell(row, i_mu)}, space);
  }
}

}  // namespace cal
