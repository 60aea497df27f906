#include "calibrate/workflow/journal_check.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>

namespace cal {

namespace {

using Range = CellRange;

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
      return "an integer >= 1 and <= 2147483647";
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
    case Range::Count:  // read back into an int
      return v >= 1 && v <= std::numeric_limits<int>::max();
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
  refuse_cell(t, "calibration journal", row, column, why);
}

using Rule = CellRule;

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
    if (c.name == "sigma_confined_MPa" || c.name == "sigma_confined_sem_MPa" ||
        c.name == "sigma_confined_cv")
      out.push_back({c.name, Range::FiniteOrNaN});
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

[[noreturn]] void refuse_cell(const io::TableFile& t, const std::string& what, std::size_t row,
                              const std::string& column, const std::string& why) {
  throw io::TableDamaged(what + " " + t.path() + ": row " + std::to_string(row) + ", column '" +
                         column + "': " + why +
                         " (the file was edited or damaged after it was written; move it aside "
                         "and rerun with --restart, or mend the row)");
}

void check_cells(const io::TableFile& t, const std::string& what,
                 const std::vector<CellRule>& rules, const std::string& ok_column,
                 const std::function<void(std::size_t row)>& more) {
  std::vector<std::size_t> at;
  for (const CellRule& r : rules) at.push_back(t.column_index(r.column));
  const std::size_t i_ok = ok_column.empty() ? 0 : t.column_index(ok_column);
  for (std::size_t k = 0; k < t.rows(); ++k) {
    const io::Row& row = t.row(k);
    const bool ok = !ok_column.empty() && io::cell_number(row[i_ok]) == 1;
    for (std::size_t j = 0; j < rules.size(); ++j) {
      if (rules[j].only_if_ok && !ok) continue;
      const double v = io::cell_number(row[at[j]]);
      if (!allowed(rules[j].range, v))
        refuse_cell(t, what, k, rules[j].column, number(v) + " is not " + describe(rules[j].range));
    }
    if (more) more(k);
  }
}

void check_journal_rows(const io::TableFile& t, const ParameterSpace& space) {
  const std::size_t i_ok = t.column_index("ok"), i_run = t.column_index("run_ok");
  const std::size_t i_sn = t.column_index("sigma_n_MPa"), i_ss = t.column_index("sigma_s_MPa");
  const std::size_t i_mu = t.column_index("mu_b");
  check_cells(t, "calibration journal", rules(t, space), "ok", [&](std::size_t k) {
    const io::Row& row = t.row(k);
    if (io::cell_number(row[i_ok]) == 1 && io::cell_number(row[i_run]) != 1)
      refuse(t, k, "ok", "an accepted point (ok = 1) whose runs failed (run_ok = 0)");
    check_bounds(
        t, k,
        Point{io::cell_number(row[i_sn]), io::cell_number(row[i_ss]), io::cell_number(row[i_mu])},
        space);
  });
}

}  // namespace cal
