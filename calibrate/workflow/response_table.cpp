#include "calibrate/workflow/response_table.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "calibrate/problem/report_text.h"

namespace cal {

namespace {

// Piecewise-linear interpolation of y at x in the ascending table xs.
double interp(const std::vector<double>& xs, const std::vector<double>& ys, double x) {
  if (x <= xs.front()) return ys.front();
  if (x >= xs.back()) return ys.back();
  const size_t i = std::upper_bound(xs.begin(), xs.end(), x) - xs.begin() - 1;
  const double w = (x - xs[i]) / (xs[i + 1] - xs[i]);
  return ys[i] + w * (ys[i + 1] - ys[i]);
}

// Slope of log y over the table segment holding x.
double log_slope(const std::vector<double>& xs, const std::vector<double>& ys, double x) {
  size_t i = std::upper_bound(xs.begin(), xs.end(), x) - xs.begin();
  i = std::clamp<size_t>(i, 1, xs.size() - 1) - 1;
  return (std::log(ys[i + 1]) - std::log(ys[i])) / (xs[i + 1] - xs[i]);
}

// The progress line of one table point.
std::string point_line(const TableGrid& g, double t, const Strengths& s, double wall_s) {
  return "table " + to_string(g.shape) + " " + cell(t, "%.4g") + ": " +
         (s.ok ? "sigma_c " + cell(s.sigma_c_MPa, "%.4g") + ", sigma_f " +
                     cell(s.sigma_f_MPa, "%.4g") + " MPa, ratio " +
                     cell(s.sigma_c_MPa / s.sigma_f_MPa, "%.4g") + " (" + cell(wall_s, "%.1f") +
                     " s)"
               : "failed: " + s.message);
}

}  // namespace

void TableGrid::validate() const {
  if (shape != Param::MuB && shape != Param::Alpha)
    throw std::invalid_argument("shape = '" + to_string(shape) + "' must be mu_b or alpha");
  if (shape == Param::MuB && !(fixed_value > 0))
    throw std::invalid_argument("alpha = " + cell(fixed_value) + " must be > 0");
  if (shape == Param::Alpha && !(fixed_value >= 0))
    throw std::invalid_argument("mu_b = " + cell(fixed_value) + " must be >= 0");
  if (!(upper > lower) || !(lower >= 0) || (shape == Param::Alpha && !(lower > 0)))
    throw std::invalid_argument("table range [" + cell(lower) + ", " + cell(upper) +
                                "] must be ordered, " +
                                (shape == Param::Alpha ? "alpha > 0" : "mu_b >= 0"));
  if (points < 2 || points > 100)
    throw std::invalid_argument("table_points = " + std::to_string(points) +
                                " must be in [2, 100]");
}

std::vector<double> TableGrid::values() const {
  std::vector<double> grid;
  for (int i = 0; i < points; ++i) {
    const double w = static_cast<double>(i) / (points - 1);
    grid.push_back(shape == Param::MuB ? lower + w * (upper - lower)
                                       : lower * std::pow(upper / lower, w));
  }
  return grid;
}

Point TableGrid::point_at(double sn, double t) const {
  const bool mu_shape = shape == Param::MuB;
  const double alpha = mu_shape ? fixed_value : t;
  const double mu = mu_shape ? t : fixed_value;
  return Point{sn, alpha * sn, mu};
}

ResponseTable build_response_table(const BatchExecutor& executor, const TableGrid& grid,
                                   double sn_ref, int threads, const TableLog& log) {
  ResponseTable tab;
  tab.grid = grid;
  tab.sigma_n_ref = sn_ref;
  const std::vector<double> ts = grid.values();
  std::vector<Point> points;
  for (double t : ts) points.push_back(grid.point_at(sn_ref, t));
  // The points are independent: one batch, each logged as it ends.
  std::vector<Strengths> runs(points.size());
  std::mutex m;
  executor(points, true, true, threads, [&](std::size_t i, const Strengths& s, double wall_s) {
    std::lock_guard lock(m);
    runs.at(i) = s;
    if (log) log(point_line(grid, ts[i], s, wall_s));
  });
  for (size_t i = 0; i < ts.size(); ++i) {
    const Strengths& s = runs[i];
    if (!s.ok || !(s.sigma_c_MPa > 0 && s.sigma_f_MPa > 0)) continue;  // dropped from the table
    tab.realizations = s.realizations;
    tab.t.push_back(ts[i]);
    tab.c_over_sn.push_back(s.sigma_c_MPa / sn_ref);
    tab.c_over_sn_sem.push_back(s.sigma_c_sem_MPa / sn_ref);
    tab.f_over_sn.push_back(s.sigma_f_MPa / sn_ref);
    tab.f_over_sn_sem.push_back(s.sigma_f_sem_MPa / sn_ref);
    tab.ratio.push_back(s.sigma_c_MPa / s.sigma_f_MPa);
  }
  if (tab.t.size() < 2) throw std::runtime_error("fewer than two table runs succeeded");
  return tab;
}

TableAnswer table_answer(const ResponseTable& tab, double sigma_c, double sigma_f, double sn_lower,
                         double sn_upper) {
  TableAnswer a;
  const double R = sigma_c / sigma_f;
  // sigma_n balancing both strengths' errors at t (exact for both when the ratio matches).
  const auto balancing_sigma_n = [&](double t) {
    return std::sqrt(sigma_c / interp(tab.t, tab.c_over_sn, t) * sigma_f /
                     interp(tab.t, tab.f_over_sn, t));
  };
  const auto in_bounds = [&](double sn) { return sn >= sn_lower && sn <= sn_upper; };
  // Every table segment that brackets the ratio gives a root (a ratio curve that is not
  // monotone has several); the answer is the first whose sigma_n^b needs no clamp.
  for (size_t i = 0; i + 1 < tab.t.size(); ++i) {
    const double lo = tab.ratio[i] - R, hi = tab.ratio[i + 1] - R;
    if (lo * hi > 0) continue;
    const double t = lo == hi ? tab.t[i] : tab.t[i] + (tab.t[i + 1] - tab.t[i]) * lo / (lo - hi);
    if (!a.roots.empty() && a.roots.back() == t) continue;  // a root on a grid point, once
    a.roots.push_back(t);
    if (!std::isfinite(a.t) && in_bounds(balancing_sigma_n(t))) a.t = t;
  }
  a.feasible = std::isfinite(a.t);
  a.ratio_lower = *std::min_element(tab.ratio.begin(), tab.ratio.end());
  a.ratio_upper = *std::max_element(tab.ratio.begin(), tab.ratio.end());
  a.sigma_n_out_of_bounds = !a.feasible && !a.roots.empty();
  if (a.sigma_n_out_of_bounds) {
    a.t = a.roots.front();  // the ratio is reached, but not inside the sigma_n^b bounds
  } else if (!a.feasible) {
    size_t best = 0;
    for (size_t i = 1; i < tab.t.size(); ++i)
      if (std::abs(std::log(tab.ratio[i] / R)) < std::abs(std::log(tab.ratio[best] / R))) best = i;
    a.t = tab.t[best];
  }
  a.sigma_n_MPa = std::clamp(balancing_sigma_n(a.t), sn_lower, sn_upper);
  a.point = tab.grid.point_at(a.sigma_n_MPa, a.t);
  return a;
}

std::array<double, 2> table_relative_sems(const ResponseTable& tab, double t) {
  return {interp(tab.t, tab.c_over_sn_sem, t) / interp(tab.t, tab.c_over_sn, t),
          interp(tab.t, tab.f_over_sn_sem, t) / interp(tab.t, tab.f_over_sn, t)};
}

std::array<double, 2> table_log_slopes(const ResponseTable& tab, double t) {
  return {log_slope(tab.t, tab.c_over_sn, t), log_slope(tab.t, tab.f_over_sn, t)};
}

std::string failed_points_note(const ResponseTable& tab) {
  std::vector<std::string> failed;
  for (double t : tab.grid.values())
    if (std::find(tab.t.begin(), tab.t.end(), t) == tab.t.end()) failed.push_back(cell(t, "%.4g"));
  if (failed.empty()) return "";
  std::string l;
  for (size_t i = 0; i < failed.size(); ++i) l += (i ? ", " : "") + failed[i];
  const TableGrid& g = tab.grid;
  return " (the table's run" + std::string(failed.size() > 1 ? "s" : "") + " at " +
         to_string(g.shape) + " = " + l + " failed; requested range [" + cell(g.lower, "%.4g") +
         ", " + cell(g.upper, "%.4g") + "])";
}

io::Json response_table_json(const ResponseTable& tab) {
  const TableGrid& g = tab.grid;
  io::Json j;
  j.add("parameter", to_string(g.shape))
      .add("fixed", to_string(g.fixed()))
      .add("fixed_value", g.fixed_value)
      .add("range", std::vector<double>{g.lower, g.upper})
      .add("points", g.points)
      .add("sigma_n_ref_MPa", tab.sigma_n_ref)
      .add("realizations", tab.realizations)
      .add("seed_compression", static_cast<long long>(tab.seed_c))
      .add("seed_bending", static_cast<long long>(tab.seed_f))
      .add("fingerprint", tab.fingerprint)
      .add("t", tab.t)
      .add("sigma_c_over_sigma_n", tab.c_over_sn)
      .add("sigma_c_over_sigma_n_sem", tab.c_over_sn_sem)
      .add("sigma_f_over_sigma_n", tab.f_over_sn)
      .add("sigma_f_over_sigma_n_sem", tab.f_over_sn_sem)
      .add("ratio", tab.ratio);
  return j;
}

std::string response_table_text(const ResponseTable& tab) {
  const TableGrid& g = tab.grid;
  std::string s;
  appendf(s,
          "response table of %s in [%s, %s] (%zu of %d points) with %s = %s at sigma_n^b %s MPa, "
          "%d realization%s\n",
          to_string(g.shape).c_str(), cell(g.lower, "%.4g").c_str(), cell(g.upper, "%.4g").c_str(),
          tab.t.size(), g.points, to_string(g.fixed()).c_str(), cell(g.fixed_value).c_str(),
          cell(tab.sigma_n_ref, "%.4g").c_str(), tab.realizations,
          tab.realizations == 1 ? "" : "s");
  appendf(s, "  %8s %12s %10s %12s %10s %8s\n", to_string(g.shape).c_str(), "sigma_c/sn", "sem",
          "sigma_f/sn", "sem", "ratio");
  for (size_t i = 0; i < tab.t.size(); ++i)
    appendf(s, "  %8.4g %12.5g %10s %12.5g %10s %8.4g\n", tab.t[i], tab.c_over_sn[i],
            cell(tab.c_over_sn_sem[i], "%.2g").c_str(), tab.f_over_sn[i],
            cell(tab.f_over_sn_sem[i], "%.2g").c_str(), tab.ratio[i]);
  return s;
}

}  // namespace cal
