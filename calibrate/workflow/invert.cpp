#include "calibrate/workflow/invert.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "calibrate/problem/executor.h"
#include "calibrate/problem/report_text.h"
#include "io/config.h"

namespace cal {

namespace {

// A CSV or report cell: empty when the value was not measured.
std::string fmt(double v, const char* f = "%.6g") {
  return shown(v, f, "");
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
        cell += '"', ++i;
      else if (c == '"')
        quoted = false;
      else
        cell += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cell), cell.clear();
    } else if (c != '\r') {
      cell += c;
    }
  }
  out.push_back(cell);
  return out;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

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

}  // namespace

std::span<const io::Field<MeasuredPair>> pair_columns() {
  static const std::vector<io::Field<MeasuredPair>> columns = {
      {"", "id", &MeasuredPair::id, io::kOne, io::kAny,
       "name of the pair in the output (default: row-<n>)"},
      {"",
       "sigma_c_MPa",
       &MeasuredPair::sigma_c_MPa,
       {"MPa", "MPa", 0},
       io::kIceStrengthMPa,
       "measured uniaxial compressive strength"},
      {"",
       "sigma_f_MPa",
       &MeasuredPair::sigma_f_MPa,
       {"MPa", "MPa", 0},
       io::kIceStrengthMPa,
       "measured flexural strength"},
      {"",
       "sigma_confined_MPa",
       &MeasuredPair::sigma_confined_MPa,
       {"MPa", "MPa", 0},
       io::kIceStrengthMPa,
       "measured axial strength of the confined prism (optional; an empty cell = none): a row "
       "with it is calibrated with three targets, nothing fixed"},
  };
  return columns;
}

std::vector<MeasuredPair> read_pairs_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw io::ConfigError(path, "", "cannot open the pairs file");
  std::string line;
  int n = 0;
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++n;
    if (!trim(line).empty() && trim(line)[0] != '#') {
      header = split_csv(line);
      break;
    }
  }
  if (header.empty())
    throw io::ConfigError(path, "",
                          "empty file: expected a header with sigma_c_MPa and sigma_f_MPa");
  int ic = -1, iff = -1, iid = -1, ik = -1;
  for (size_t i = 0; i < header.size(); ++i) {
    const std::string h = trim(header[i]);
    if (h == "sigma_c_MPa") ic = static_cast<int>(i);
    if (h == "sigma_f_MPa") iff = static_cast<int>(i);
    if (h == "sigma_confined_MPa") ik = static_cast<int>(i);
    if (h == "id") iid = static_cast<int>(i);
  }
  if (ic < 0)
    throw io::ConfigError(path, "sigma_c_MPa",
                          "no such column in the header (line " + std::to_string(n) + ")", n);
  if (iff < 0)
    throw io::ConfigError(path, "sigma_f_MPa",
                          "no such column in the header (line " + std::to_string(n) + ")", n);
  std::vector<MeasuredPair> out;
  while (std::getline(in, line)) {
    ++n;
    if (trim(line).empty() || trim(line)[0] == '#') continue;
    const std::vector<std::string> cells = split_csv(line);
    auto number = [&](int i, const char* col) {
      if (i >= static_cast<int>(cells.size()))
        throw io::ConfigError(path, col,
                              "line " + std::to_string(n) + " has no value in this column", n);
      const std::string s = trim(cells[i]);
      double v = 0;
      const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
      if (r.ec != std::errc() || r.ptr != s.data() + s.size())
        throw io::ConfigError(path, col,
                              "line " + std::to_string(n) + ": \"" + s + "\" is not a number", n);
      const std::string name = col;
      const dem::Range range = io::key_range(pair_columns()[name == "sigma_c_MPa"   ? 1
                                                            : name == "sigma_f_MPa" ? 2
                                                                                    : 3]);
      if (!range.contains(v))
        throw io::ConfigError(path, col,
                              "line " + std::to_string(n) + ": " + col + " = " + s +
                                  " is out of range (allowed: " + range.text() + ")",
                              n);
      return v;
    };
    MeasuredPair p;
    p.line = n;
    p.sigma_c_MPa = number(ic, "sigma_c_MPa");
    p.sigma_f_MPa = number(iff, "sigma_f_MPa");
    // Optional per row: an empty (or missing trailing) cell is no confined target.
    if (ik >= 0 && ik < static_cast<int>(cells.size()) && !trim(cells[ik]).empty())
      p.sigma_confined_MPa = number(ik, "sigma_confined_MPa");
    p.id = iid >= 0 && iid < static_cast<int>(cells.size())
               ? trim(cells[iid])
               : "row-" + std::to_string(out.size() + 1);
    out.push_back(p);
  }
  if (out.empty()) throw io::ConfigError(path, "", "no data rows after the header");
  return out;
}

void InvertOptions::validate() const {
  if (shape != Param::MuB && shape != Param::Alpha)
    throw std::invalid_argument("shape = '" + to_string(shape) + "' must be mu_b or alpha");
  if (shape == Param::MuB && !(fixed_value > 0))
    throw std::invalid_argument("alpha = " + fmt(fixed_value) + " must be > 0");
  if (shape == Param::Alpha && !(fixed_value >= 0))
    throw std::invalid_argument("mu_b = " + fmt(fixed_value) + " must be >= 0");
  if (!(upper > lower) || !(lower >= 0) || (shape == Param::Alpha && !(lower > 0)))
    throw std::invalid_argument("table range [" + fmt(lower) + ", " + fmt(upper) +
                                "] must be ordered, " +
                                (shape == Param::Alpha ? "alpha > 0" : "mu_b >= 0"));
  if (table_points < 2 || table_points > 100)
    throw std::invalid_argument("table_points = " + std::to_string(table_points) +
                                " must be in [2, 100]");
  if (!(reference_sigma_n >= 0))
    throw std::invalid_argument("reference_sigma_n must be >= 0 (0 = automatic)");
  if (check < -1) throw std::invalid_argument("check must be -1 (all), 0 (none) or a count");
  if (polish < 0 || polish > 20)
    throw std::invalid_argument("polish = " + std::to_string(polish) + " must be in [0, 20]");
  if (!(rel_tolerance > 0 && rel_tolerance < 1))
    throw std::invalid_argument("rel_tolerance must be in (0, 1)");
  if (!(sigma_n_lower > 0 && sigma_n_upper > sigma_n_lower))
    throw std::invalid_argument("sigma_n bounds must be ordered and > 0");
  if (threads < 1 || threads > 1024)
    throw std::invalid_argument("threads = " + std::to_string(threads) + " must be in [1, 1024]");
}

namespace {

// The inversion's points and forward runs: t is the tabulated parameter, the other one fixed.
struct Inversion {
  Inversion(const InvertOptions& o, BatchExecutor exec, InvertReport& rep)
      : o(o), exec(std::move(exec)), rep(rep), mu_shape(o.shape == Param::MuB) {}
  const InvertOptions& o;
  BatchExecutor exec;
  InvertReport& rep;
  bool mu_shape;

  Point point_at(double sn, double t) const {
    const double alpha = mu_shape ? o.fixed_value : t;
    const double mu = mu_shape ? t : o.fixed_value;
    return Point{sn, alpha * sn, mu};
  }
  // Every forward pair of the inversion goes through here, a batch at a time.
  std::vector<Strengths> run_batch(const std::vector<Point>& points) {
    rep.evaluations += static_cast<int>(points.size());
    return run_points(exec, points, true, true, o.threads);
  }
};

// The grid in t: linear for mu_b, logarithmic for alpha.
std::vector<double> table_grid(const InvertOptions& o, bool mu_shape) {
  std::vector<double> grid;
  for (int i = 0; i < o.table_points; ++i) {
    const double w = static_cast<double>(i) / (o.table_points - 1);
    grid.push_back(mu_shape ? o.lower + w * (o.upper - o.lower)
                            : o.lower * std::pow(o.upper / o.lower, w));
  }
  return grid;
}

// Reference sigma_n: the pairs' typical sigma_f over this model's sigma_f / sigma_n (one probe
// pair in mid-range), so that the table sits at the loading rates the pairs will see.
double reference_sigma_n(Inversion& v, const std::vector<MeasuredPair>& pairs,
                         const std::vector<double>& grid, const InvertLog& log) {
  const InvertOptions& o = v.o;
  double log_tf = 0;
  for (const MeasuredPair& p : pairs) log_tf += std::log(p.sigma_f_MPa) / pairs.size();
  double sn_ref = o.reference_sigma_n;
  if (!(sn_ref > 0)) {
    const double t_mid = grid[grid.size() / 2];
    const double sn_probe = std::exp(log_tf) / 2.03;  // Eq. 14 as the first guess
    const Strengths s = v.run_batch({v.point_at(sn_probe, t_mid)}).front();
    if (s.ok && s.sigma_f_MPa > 0)
      sn_ref = std::exp(log_tf) / (s.sigma_f_MPa / sn_probe);
    else
      sn_ref = sn_probe;
    if (log)
      log("invert: probe at sigma_n " + fmt(sn_probe, "%.4g") + " MPa, " + to_string(o.shape) +
          " " + fmt(t_mid, "%.4g") + ": sigma_f / sigma_n = " +
          (s.ok ? fmt(s.sigma_f_MPa / sn_probe, "%.4g") : "failed (" + s.message + ")") +
          "; reference sigma_n " + fmt(sn_ref, "%.4g") + " MPa");
  }
  return std::clamp(sn_ref, o.sigma_n_lower, o.sigma_n_upper);
}

// The table: its points are independent, one batch. Failed runs are dropped from it.
void build_table(Inversion& v, const std::vector<double>& grid, double sn_ref,
                 const InvertLog& log) {
  const InvertOptions& o = v.o;
  SurrogateTable& tab = v.rep.table;
  tab.sigma_n_ref = sn_ref;
  std::vector<Point> table_points;
  for (double t : grid) table_points.push_back(v.point_at(sn_ref, t));
  const std::vector<Strengths> table_runs = v.run_batch(table_points);
  for (size_t i = 0; i < grid.size(); ++i) {
    const double t = grid[i];
    const Strengths& s = table_runs[i];
    if (log)
      log("invert: table " + to_string(o.shape) + " " + fmt(t, "%.4g") + ": " +
          (s.ok ? "sigma_c " + fmt(s.sigma_c_MPa, "%.4g") + ", sigma_f " +
                      fmt(s.sigma_f_MPa, "%.4g") + " MPa, ratio " +
                      fmt(s.sigma_c_MPa / s.sigma_f_MPa, "%.4g")
                : "failed: " + s.message));
    if (!s.ok || !(s.sigma_c_MPa > 0 && s.sigma_f_MPa > 0)) continue;  // dropped from the table
    tab.t.push_back(t);
    tab.c_over_sn.push_back(s.sigma_c_MPa / sn_ref);
    tab.f_over_sn.push_back(s.sigma_f_MPa / sn_ref);
    tab.ratio.push_back(s.sigma_c_MPa / s.sigma_f_MPa);
  }
  if (tab.t.size() < 2) throw std::runtime_error("invert: fewer than two table runs succeeded");
}

// Which pairs are checked: all, none, or n spread over the file.
std::vector<bool> checked_pairs(const InvertOptions& o, size_t n_pairs) {
  std::vector<bool> check(n_pairs, o.check != 0);
  if (o.check > 0 && o.check < static_cast<int>(n_pairs)) {
    std::fill(check.begin(), check.end(), false);
    for (int k = 0; k < o.check; ++k)
      check[static_cast<size_t>(std::llround((k + 0.5) * n_pairs / o.check - 0.5))] = true;
  }
  return check;
}

// The table points whose runs failed, as a note for the infeasible rows ("" = none).
std::string failed_note(const InvertOptions& o, const std::vector<double>& grid,
                        const SurrogateTable& tab) {
  std::vector<std::string> failed;
  for (double t : grid)
    if (std::find(tab.t.begin(), tab.t.end(), t) == tab.t.end()) failed.push_back(fmt(t, "%.4g"));
  if (failed.empty()) return "";
  std::string l;
  for (size_t i = 0; i < failed.size(); ++i) l += (i ? ", " : "") + failed[i];
  return " (the table's run" + std::string(failed.size() > 1 ? "s" : "") + " at " +
         to_string(o.shape) + " = " + l + " failed; requested range [" + fmt(o.lower, "%.4g") +
         ", " + fmt(o.upper, "%.4g") + "])";
}

// A pair from the table alone: t from the ratio (or the nearest reachable t), then sigma_n; the
// row's point is at (sn, t).
InvertRow row_from_table(const Inversion& v, const MeasuredPair& pr, const std::string& note,
                         double& t, double& sn) {
  const InvertOptions& o = v.o;
  const SurrogateTable& tab = v.rep.table;
  InvertRow row;
  row.pair = pr;
  const double R = pr.sigma_c_MPa / pr.sigma_f_MPa;
  // t from the ratio: the first table segment that brackets it.
  t = kNaN;
  for (size_t i = 0; i + 1 < tab.t.size(); ++i) {
    const double a = tab.ratio[i] - R, b = tab.ratio[i + 1] - R;
    if (a * b <= 0) {
      t = a == b ? tab.t[i] : tab.t[i] + (tab.t[i + 1] - tab.t[i]) * a / (a - b);
      break;
    }
  }
  row.feasible = std::isfinite(t);
  if (!row.feasible) {
    const double r_lo = *std::min_element(tab.ratio.begin(), tab.ratio.end());
    const double r_hi = *std::max_element(tab.ratio.begin(), tab.ratio.end());
    size_t best = 0;
    for (size_t i = 1; i < tab.t.size(); ++i)
      if (std::abs(std::log(tab.ratio[i] / R)) < std::abs(std::log(tab.ratio[best] / R))) best = i;
    t = tab.t[best];
    // The range the table really covers: runs that failed (at mu_b = 1 the compression test
    // has no peak) are not in it, so name their t rather than the requested range.
    row.reason = "ratio " + fmt(R, "%.4g") + " outside the reachable range [" + fmt(r_lo, "%.4g") +
                 ", " + fmt(r_hi, "%.4g") + "] for " + to_string(o.shape) + " in [" +
                 fmt(tab.t.front(), "%.4g") + ", " + fmt(tab.t.back(), "%.4g") + "]" + note +
                 "; nearest reachable point at " + to_string(o.shape) + " = " + fmt(t, "%.4g");
  }
  // sigma_n balancing both strengths' errors (exact for both when the ratio matches).
  const double cs = interp(tab.t, tab.c_over_sn, t), fs = interp(tab.t, tab.f_over_sn, t);
  sn = std::clamp(std::sqrt(pr.sigma_c_MPa / cs * pr.sigma_f_MPa / fs), o.sigma_n_lower,
                  o.sigma_n_upper);
  row.point = v.point_at(sn, t);
  return row;
}

struct Polish {  // a checked pair's Newton iteration between its checks
  double t = kNaN, sn = kNaN, best_cost = INFINITY;
  int step = 0;
  bool done = false;
};

// One check of a pair at p with result s: the best check so far kept, and while outside the
// tolerance a Newton step in (log sn, t) from the scaling law column and the table's t slopes.
void take_check(const Inversion& v, const MeasuredPair& pr, const Point& p, const Strengths& s,
                InvertRow& row, Polish& st) {
  const InvertOptions& o = v.o;
  const SurrogateTable& tab = v.rep.table;
  ++row.checks;
  st.done = true;  // unless a Newton step follows
  if (!s.ok) {
    if (row.achieved.ok) return;  // keep the last good check
    row.achieved = s;
    row.reason += (row.reason.empty() ? "" : "; ") + std::string("check failed: ") + s.message;
    return;
  }
  const double ec = s.sigma_c_MPa / pr.sigma_c_MPa - 1, ef = s.sigma_f_MPa / pr.sigma_f_MPa - 1;
  const double cost = ec * ec + ef * ef;
  if (cost < st.best_cost) {
    st.best_cost = cost;
    row.point = p, row.achieved = s, row.err_c = ec, row.err_f = ef;
  }
  row.within_tolerance =
      std::abs(row.err_c) < o.rel_tolerance && std::abs(row.err_f) < o.rel_tolerance;
  if (row.within_tolerance || st.step == o.polish) return;
  // Newton in (log sn, t): the scaling law column and the table's t slopes.
  const double gc = std::log(s.sigma_c_MPa / pr.sigma_c_MPa),
               gf = std::log(s.sigma_f_MPa / pr.sigma_f_MPa);
  const double a = log_slope(tab.t, tab.c_over_sn, st.t), b = log_slope(tab.t, tab.f_over_sn, st.t);
  double dt = 0;
  if (row.feasible && std::abs(a - b) > 1e-9) dt = -(gc - gf) / (a - b);
  const double t_new = std::clamp(st.t + dt, tab.t.front(), tab.t.back());
  dt = t_new - st.t;
  const double dlsn = -0.5 * ((gc + a * dt) + (gf + b * dt));
  st.t = t_new;
  st.sn = std::clamp(st.sn * std::exp(dlsn), o.sigma_n_lower, o.sigma_n_upper);
  ++st.step;
  st.done = false;
}

// The checks in rounds: the next check of every pair still polishing, one batch per round.
// A pair's own chain (check, Newton step, check, ...) is exactly the one-by-one loop.
void run_checks(Inversion& v, const std::vector<MeasuredPair>& pairs, std::vector<Polish>& state) {
  for (;;) {
    std::vector<size_t> who;
    std::vector<Point> points;
    for (size_t k = 0; k < pairs.size(); ++k)
      if (!state[k].done) who.push_back(k), points.push_back(v.point_at(state[k].sn, state[k].t));
    if (who.empty()) break;
    const std::vector<Strengths> runs = v.run_batch(points);
    for (size_t n = 0; n < who.size(); ++n) {
      const size_t k = who[n];
      take_check(v, pairs[k], points[n], runs[n], v.rep.rows[k], state[k]);
    }
  }
}

void log_checks(const InvertReport& rep, const InvertOptions& o, const InvertLog& log) {
  const bool mu_shape = o.shape == Param::MuB;
  for (const InvertRow& row : rep.rows) {
    if (!row.checked) continue;
    const double R = row.pair.sigma_c_MPa / row.pair.sigma_f_MPa;
    log("invert: " + row.pair.id + " (ratio " + fmt(R, "%.4g") + "): sigma_n " +
        fmt(row.point.sigma_n_MPa, "%.4g") + " MPa, " + to_string(o.shape) + " " +
        fmt(mu_shape ? row.point.mu_b : row.point.alpha(), "%.4g") +
        (row.achieved.ok
             ? ", checked: sigma_c " + fmt(100 * row.err_c, "%+.2f") + " %, sigma_f " +
                   fmt(100 * row.err_f, "%+.2f") + " % (" + std::to_string(row.checks) + " runs)"
             : ", check failed") +
        (row.feasible ? "" : " [infeasible]"));
  }
}

}  // namespace

InvertReport invert(const Forward& forward, const std::vector<MeasuredPair>& pairs,
                    const InvertOptions& o, const InvertLog& log, const BatchExecutor& executor) {
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("invert: " + std::string(e.what()));
  }
  const auto t0 = std::chrono::steady_clock::now();
  InvertReport rep;
  Inversion v{o, executor ? executor : thread_executor(forward), rep};
  const std::vector<double> grid = table_grid(o, v.mu_shape);
  build_table(v, grid, reference_sigma_n(v, pairs, grid, log), log);
  const std::vector<bool> check = checked_pairs(o, pairs.size());
  const std::string note = failed_note(o, grid, rep.table);
  std::vector<Polish> state(pairs.size());
  for (size_t k = 0; k < pairs.size(); ++k) {
    double t = kNaN, sn = kNaN;
    InvertRow row = row_from_table(v, pairs[k], note, t, sn);
    row.checked = check[k];
    state[k] = Polish{t, sn, INFINITY, 0, !check[k]};
    rep.rows.push_back(row);
  }
  run_checks(v, pairs, state);
  if (log) log_checks(rep, o, log);
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

namespace {

bool any_three_targets(const InvertReport& r) {
  return std::any_of(r.rows.begin(), r.rows.end(),
                     [](const InvertRow& row) { return row.three_targets; });
}

// The confined columns' cells of a row (after its reason): empty for a table row.
std::string confined_cells(const InvertRow& row) {
  const bool ach = row.three_targets && row.achieved.ok;
  return "," + (row.three_targets ? fmt(row.pair.sigma_confined_MPa, "%.17g") : "") + "," +
         (ach ? fmt(row.achieved.sigma_confined_MPa) : "") + "," +
         (ach ? fmt(row.err_confined) : "") + "," + (row.three_targets ? "true" : "false");
}

}  // namespace

std::string fitted_csv(const InvertReport& r) {
  // The confined columns only when a row gives a confined strength: a table of pairs alone
  // keeps its layout.
  const bool confined = any_three_targets(r);
  std::string s =
      "id,sigma_c_MPa,sigma_f_MPa,ratio,feasible,sigma_n_MPa,sigma_s_MPa,alpha,mu_b,checked,"
      "achieved_sigma_c_MPa,achieved_sigma_f_MPa,err_sigma_c,err_sigma_f,within_tolerance,checks,"
      "reason" +
      std::string(confined ? ",sigma_confined_MPa,achieved_sigma_confined_MPa,err_sigma_confined,"
                             "three_targets"
                           : "") +
      "\n";
  for (const InvertRow& row : r.rows) {
    const bool ach = row.checked && row.achieved.ok;
    s += csv_cell(row.pair.id) + "," + fmt(row.pair.sigma_c_MPa, "%.17g") + "," +
         fmt(row.pair.sigma_f_MPa, "%.17g") + "," +
         fmt(row.pair.sigma_c_MPa / row.pair.sigma_f_MPa) + "," +
         (row.feasible ? "true" : "false") + "," + fmt(row.point.sigma_n_MPa, "%.17g") + "," +
         fmt(row.point.sigma_s_MPa, "%.17g") + "," + fmt(row.point.alpha(), "%.17g") + "," +
         fmt(row.point.mu_b, "%.17g") + "," + (row.checked ? "true" : "false") + "," +
         (ach ? fmt(row.achieved.sigma_c_MPa) : "") + "," +
         (ach ? fmt(row.achieved.sigma_f_MPa) : "") + "," + (ach ? fmt(row.err_c) : "") + "," +
         (ach ? fmt(row.err_f) : "") + "," +
         (row.checked ? (row.within_tolerance ? "true" : "false") : "") + "," +
         std::to_string(row.checks) + "," + csv_cell(row.reason) +
         (confined ? confined_cells(row) : std::string()) + "\n";
  }
  return s;
}

namespace {

std::vector<io::Json> rows_json(const InvertReport& rep, const std::vector<io::Json>& posteriors) {
  std::vector<io::Json> rows;
  for (size_t i = 0; i < rep.rows.size(); ++i) {
    const auto& r = rep.rows[i];
    io::Json row;
    row.add("id", r.pair.id)
        .add("sigma_c_MPa", r.pair.sigma_c_MPa)
        .add("sigma_f_MPa", r.pair.sigma_f_MPa)
        .add("feasible", r.feasible)
        .add("sigma_n_MPa", r.point.sigma_n_MPa)
        .add("sigma_s_MPa", r.point.sigma_s_MPa)
        .add("alpha", r.point.alpha())
        .add("mu_b", r.point.mu_b)
        .add("checked", r.checked)
        .add("within_tolerance", r.within_tolerance)
        .add("err_sigma_c", r.err_c)
        .add("err_sigma_f", r.err_f)
        .add("checks", r.checks)
        .add("reason", r.reason);
    if (r.three_targets)
      row.add("three_targets", true)
          .add("sigma_confined_MPa", r.pair.sigma_confined_MPa)
          .add("achieved_sigma_confined_MPa", r.achieved.sigma_confined_MPa)
          .add("err_sigma_confined", r.err_confined);
    if (i < posteriors.size()) row.add("posterior", posteriors[i]);
    rows.push_back(row);
  }
  return rows;
}

// The parameter the constraint fixes: the one not tabulated.
std::string fixed_name(const InvertOptions& o) {
  return to_string(o.shape == Param::MuB ? Param::Alpha : Param::MuB);
}

}  // namespace

InvertCounts InvertReport::counts() const {
  InvertCounts n;
  for (const auto& r : rows)
    n.feasible += r.feasible, n.within_tolerance += r.within_tolerance, n.checked += r.checked;
  return n;
}

io::Json invert_json(const InvertReport& rep, const InvertOptions& o, const std::string& out,
                     const std::vector<io::Json>& row_posteriors) {
  io::Json j;
  io::Json table;
  table.add("parameter", to_string(o.shape))
      .add("fixed", fixed_name(o))
      .add("fixed_value", o.fixed_value)
      .add("sigma_n_ref_MPa", rep.table.sigma_n_ref)
      .add("t", rep.table.t)
      .add("sigma_c_over_sigma_n", rep.table.c_over_sn)
      .add("sigma_f_over_sigma_n", rep.table.f_over_sn)
      .add("ratio", rep.table.ratio);
  const InvertCounts n = rep.counts();
  j.add("pairs", static_cast<int>(rep.rows.size()))
      .add("feasible", n.feasible)
      .add("checked", n.checked)
      .add("within_tolerance", n.within_tolerance)
      .add("evaluations", rep.evaluations)
      .add("wall_s", rep.wall_s)
      .add("table", table)
      .add("rows", rows_json(rep, row_posteriors));
  if (!out.empty()) j.add("out", out);
  return j;
}

std::string invert_report(const InvertReport& rep, const InvertOptions& o, const std::string& out) {
  const InvertCounts n = rep.counts();
  std::string s;
  appendf(s,
          "inverted %zu pairs with %s = %s: %d feasible, %d of %d checked within %s %%; %d "
          "forward pairs, %.1f s\n",
          rep.rows.size(), fixed_name(o).c_str(), shown(o.fixed_value).c_str(), n.feasible,
          n.within_tolerance, n.checked, shown(100 * o.rel_tolerance, "%.3g").c_str(),
          rep.evaluations, rep.wall_s);
  appendf(s, "  %-10s %8s %8s %7s %8s %10s %8s %9s %9s\n", "id", "sigma_c", "sigma_f", "ratio",
          "feasible", "sigma_n", to_string(o.shape).c_str(), "err_c %", "err_f %");
  for (const auto& r : rep.rows)
    appendf(s, "  %-10s %8.4g %8.4g %7.4g %8s %10.4g %8.4g %9s %9s\n", r.pair.id.c_str(),
            r.pair.sigma_c_MPa, r.pair.sigma_f_MPa, r.pair.sigma_c_MPa / r.pair.sigma_f_MPa,
            r.feasible ? "yes" : "no", r.point.sigma_n_MPa, value_of(r.point, o.shape),
            r.checked ? shown(100 * r.err_c, "%+.2f").c_str() : "-",
            r.checked ? shown(100 * r.err_f, "%+.2f").c_str() : "-");
  for (const auto& r : rep.rows)
    if (r.three_targets)
      appendf(s,
              "  %-10s three targets (sigma_confined %.4g MPa, nothing fixed): alpha %.4g, "
              "mu_b %.4g, err_confined %s %%\n",
              r.pair.id.c_str(), r.pair.sigma_confined_MPa, r.point.alpha(), r.point.mu_b,
              shown(100 * r.err_confined, "%+.2f").c_str());
  if (!out.empty()) appendf(s, "  fitted           %s\n", out.c_str());
  return s;
}

}  // namespace cal
