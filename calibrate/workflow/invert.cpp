#include "calibrate/workflow/invert.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "calibrate/dem/ensemble.h"
#include "calibrate/problem/executor.h"
#include "calibrate/problem/report_text.h"
#include "io/config.h"

namespace cal {

namespace {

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
  grid().validate();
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

TableGrid InvertOptions::grid() const {
  return TableGrid{shape, fixed_value, lower, upper, table_points};
}

namespace {

// The inversion's points and forward runs: t is the tabulated parameter, the other one fixed.
struct Inversion {
  Inversion(const InvertOptions& o, BatchExecutor exec, InvertReport& rep, const InvertLog& log)
      : o(o), exec(std::move(exec)), rep(rep), log(log) {}
  const InvertOptions& o;
  BatchExecutor exec;
  InvertReport& rep;
  const InvertLog& log;

  Point point_at(double sn, double t) const { return rep.table.grid.point_at(sn, t); }
  // Every forward pair of the inversion goes through here, a batch at a time; each pair of a
  // batch of several is logged as it ends, so that a long batch is never silent.
  std::vector<Strengths> run_batch(const std::vector<Point>& points) {
    rep.evaluations += static_cast<int>(points.size());
    std::vector<Strengths> out(points.size());
    std::mutex m;
    int done = 0;
    exec(points, true, true, o.threads, [&](std::size_t i, const Strengths& s, double wall_s) {
      std::lock_guard lock(m);
      out.at(i) = s;
      if (log && points.size() > 1)
        log("invert: forward pair " + std::to_string(++done) + " of " +
            std::to_string(points.size()) + " in this round: " +
            (s.ok ? "sigma_c " + cell(s.sigma_c_MPa, "%.4g") + ", sigma_f " +
                        cell(s.sigma_f_MPa, "%.4g") + " MPa"
                  : "failed") +
            " (" + cell(wall_s, "%.1f") + " s)");
    });
    return out;
  }
};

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
    const Strengths s = v.run_batch({o.grid().point_at(sn_probe, t_mid)}).front();
    if (s.ok && s.sigma_f_MPa > 0)
      sn_ref = std::exp(log_tf) / (s.sigma_f_MPa / sn_probe);
    else
      sn_ref = sn_probe;
    if (log)
      log("invert: probe at sigma_n " + cell(sn_probe, "%.4g") + " MPa, " + to_string(o.shape) +
          " " + cell(t_mid, "%.4g") + ": sigma_f / sigma_n = " +
          (s.ok ? cell(s.sigma_f_MPa / sn_probe, "%.4g") : "failed (" + s.message + ")") +
          "; reference sigma_n " + cell(sn_ref, "%.4g") + " MPa");
  }
  return std::clamp(sn_ref, o.sigma_n_lower, o.sigma_n_upper);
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

// A pair from the table alone: t from the ratio (or the nearest reachable t), then sigma_n; the
// row's point is at (sn, t).
InvertRow row_from_table(const Inversion& v, const MeasuredPair& pr, const std::string& note,
                         double& t, double& sn) {
  const InvertOptions& o = v.o;
  const ResponseTable& tab = v.rep.table;
  const std::string shape = to_string(tab.grid.shape);
  InvertRow row;
  row.pair = pr;
  const TableAnswer a =
      table_answer(tab, pr.sigma_c_MPa, pr.sigma_f_MPa, o.sigma_n_lower, o.sigma_n_upper);
  row.feasible = a.feasible;
  t = a.t, sn = a.sigma_n_MPa;
  const double R = pr.sigma_c_MPa / pr.sigma_f_MPa;
  std::string others;
  for (double root : a.roots)
    if (root != a.t) others += (others.empty() ? "" : ", ") + cell(root, "%.4g");
  // The range the table really covers: runs that failed (at mu_b = 1 the compression test
  // has no peak) are not in it, so name their t rather than the requested range.
  if (a.sigma_n_out_of_bounds)
    row.reason = "ratio " + cell(R, "%.4g") + " reached at " + shape + " = " + cell(t, "%.4g") +
                 (others.empty() ? "" : " (and " + others + ")") +
                 " only with sigma_n^b outside [" + cell(o.sigma_n_lower, "%.4g") + ", " +
                 cell(o.sigma_n_upper, "%.4g") +
                 "] MPa; nearest reachable point at sigma_n^b = " + cell(sn, "%.4g") + " MPa";
  else if (row.feasible && !others.empty())
    row.reason = "ratio " + cell(R, "%.4g") + " also reached at " + shape + " = " + others +
                 " (the table's ratio is not monotone there); answered at the first root with "
                 "sigma_n^b inside its bounds";
  else if (!row.feasible)
    row.reason = "ratio " + cell(R, "%.4g") + " outside the reachable range [" +
                 cell(a.ratio_lower, "%.4g") + ", " + cell(a.ratio_upper, "%.4g") + "] for " +
                 shape + " in [" + cell(tab.t.front(), "%.4g") + ", " + cell(tab.t.back(), "%.4g") +
                 "]" + note + "; nearest reachable point at " + shape + " = " + cell(t, "%.4g");
  row.point = a.point;
  return row;
}

struct Polish {  // a checked pair's Newton iteration between its checks
  double t = kNaN, sn = kNaN, best_cost = INFINITY;
  int step = 0;
  bool done = false;
};

// The error a check may show on each strength: the tolerance, or twice the standard error of
// (check - target) when larger. The first check of a table answer differs from the target by
// the check's noise and by the table's (the answer was placed by the table's means), as a
// fresh-seed validation differs from its fit (calibrate/dem/ensemble.h); after a Newton step the
// point was placed by the check's own runs, so only their noise is left. Single runs: the
// tolerance.
std::array<double, 2> allowed_errors(const InvertOptions& o, const ResponseTable& tab,
                                     const MeasuredPair& pr, const Strengths& s, const Polish& st) {
  const auto [tc, tf] = st.step == 0 ? table_relative_sems(tab, st.t) : std::array{0.0, 0.0};
  return {
      fresh_seed_allowance(s.sigma_c_sem_MPa, tc * pr.sigma_c_MPa, pr.sigma_c_MPa, o.rel_tolerance),
      fresh_seed_allowance(s.sigma_f_sem_MPa, tf * pr.sigma_f_MPa, pr.sigma_f_MPa,
                           o.rel_tolerance)};
}

// One check of a pair at p with result s: the best check so far kept, and while outside the
// allowed errors a Newton step in (log sn, t) from the scaling law column and the table's t
// slopes. An infeasible pair is not polished: its point is already the nearest reachable one.
void take_check(const Inversion& v, const MeasuredPair& pr, const Point& p, const Strengths& s,
                InvertRow& row, Polish& st) {
  const InvertOptions& o = v.o;
  const ResponseTable& tab = v.rep.table;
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
    const auto [ac, af] = allowed_errors(o, tab, pr, s, st);
    row.point = p, row.achieved = s, row.err_c = ec, row.err_f = ef;
    row.allowed_c = ac, row.allowed_f = af;
  }
  row.within_tolerance = std::abs(row.err_c) < row.allowed_c && std::abs(row.err_f) < row.allowed_f;
  if (row.within_tolerance || st.step == o.polish || !row.feasible) return;
  // Newton in (log sn, t): the scaling law column and the table's t slopes.
  const double gc = std::log(s.sigma_c_MPa / pr.sigma_c_MPa),
               gf = std::log(s.sigma_f_MPa / pr.sigma_f_MPa);
  const auto [a, b] = table_log_slopes(tab, st.t);
  double dt = 0;
  if (std::abs(a - b) > 1e-9) dt = -(gc - gf) / (a - b);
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
    log("invert: " + row.pair.id + " (ratio " + cell(R, "%.4g") + "): sigma_n " +
        cell(row.point.sigma_n_MPa, "%.4g") + " MPa, " + to_string(o.shape) + " " +
        cell(mu_shape ? row.point.mu_b : row.point.alpha(), "%.4g") +
        (row.achieved.ok
             ? ", checked: sigma_c " + cell(100 * row.err_c, "%+.2f") + " %, sigma_f " +
                   cell(100 * row.err_f, "%+.2f") + " % (" + std::to_string(row.checks) + " runs)"
             : ", check failed") +
        (row.feasible ? "" : " [infeasible]"));
  }
}

}  // namespace

InvertReport invert(const Forward& forward, const std::vector<MeasuredPair>& pairs,
                    const InvertOptions& o, const InvertLog& log, const BatchExecutor& executor,
                    const ResponseTable* table) {
  try {
    o.validate();
    if (table && (table->grid.shape != o.shape || table->grid.fixed_value != o.fixed_value ||
                  table->grid.lower != o.lower || table->grid.upper != o.upper ||
                  table->grid.points != o.table_points))
      throw std::invalid_argument(
          "the table tabulates " + to_string(table->grid.shape) + " with " +
          to_string(table->grid.fixed()) + " = " + cell(table->grid.fixed_value) + " over [" +
          cell(table->grid.lower) + ", " + cell(table->grid.upper) + "] (" +
          std::to_string(table->grid.points) + " points), not the options' grid");
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("invert: " + std::string(e.what()));
  }
  const auto t0 = std::chrono::steady_clock::now();
  InvertReport rep;
  const BatchExecutor runs = executor ? executor : thread_executor(forward);
  Inversion v{o, runs, rep, log};
  if (table) {
    rep.table = *table;
  } else {
    const std::vector<double> grid = o.grid().values();
    const double sn_ref = reference_sigma_n(v, pairs, grid, log);
    const TableLog table_log = [&](const std::string& line) {
      if (log) log("invert: " + line);
    };
    try {
      rep.table = build_response_table(v.exec, o.grid(), sn_ref, o.threads, table_log);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error("invert: " + std::string(e.what()));
    }
    rep.evaluations += o.table_points;
  }
  const std::vector<bool> check = checked_pairs(o, pairs.size());
  const std::string note = failed_points_note(rep.table);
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
// A two-target row whose ensemble check ran: the rows the fresh-seed verdict speaks of.
bool checked_pair(const InvertRow& row) {
  return !row.three_targets && row.checked && row.achieved.ok;
}
}  // namespace

bool needs_validation_run(const InvertRow& row) {
  return checked_pair(row) && row.checks > 1 && row.feasible;
}

void validate_polished_rows(InvertReport& rep, const InvertOptions& o, const BatchExecutor& fresh,
                            const InvertLog& log) {
  rep.fresh_checks = true;
  std::vector<size_t> who;
  std::vector<Point> points;
  for (size_t k = 0; k < rep.rows.size(); ++k) {
    InvertRow& row = rep.rows[k];
    if (checked_pair(row) && row.checks == 1)
      row.validated = row.within_tolerance;  // a check at fresh seeds
    if (needs_validation_run(row)) who.push_back(k), points.push_back(row.point);
  }
  if (who.empty() || !fresh) return;
  const auto t0 = std::chrono::steady_clock::now();
  if (log)
    log("invert: validating " + std::to_string(who.size()) +
        " polished row(s) at seeds neither the table nor the checks used");
  rep.evaluations += static_cast<int>(points.size());
  const std::vector<Strengths> runs = run_points(fresh, points, true, true, o.threads);
  for (size_t n = 0; n < who.size(); ++n) {
    InvertRow& row = rep.rows[who[n]];
    Targets targets;
    targets.sigma_c_MPa = row.pair.sigma_c_MPa, targets.sigma_f_MPa = row.pair.sigma_f_MPa;
    FreshSeedCheck& v = row.validation.emplace();
    judge_fresh_seeds(runs[n], targets, o.rel_tolerance, fit_sems(row.achieved), v);
    row.validated = v.agrees;
    if (log && runs[n].ok)
      log("invert: " + row.pair.id + " validated at fresh seeds: sigma_c " +
          cell(100 * v.err_c, "%+.2f") + " % (allowed " + cell(100 * v.allowed_c, "%.2f") +
          "), sigma_f " + cell(100 * v.err_f, "%+.2f") + " % (allowed " +
          cell(100 * v.allowed_f, "%.2f") + ")" + (row.validated ? "" : ": does not agree"));
  }
  rep.wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

namespace {

bool any_three_targets(const InvertReport& r) {
  return std::any_of(r.rows.begin(), r.rows.end(),
                     [](const InvertRow& row) { return row.three_targets; });
}

// The confined columns' cells of a row (after its reason): empty for a table row.
std::string confined_cells(const InvertRow& row) {
  const bool ach = row.three_targets && row.achieved.ok;
  return "," + (row.three_targets ? cell(row.pair.sigma_confined_MPa, "%.17g") : "") + "," +
         (ach ? cell(row.achieved.sigma_confined_MPa) : "") + "," +
         (ach ? cell(row.err_confined) : "") + "," + (row.three_targets ? "true" : "false");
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
    s += csv_cell(row.pair.id) + "," + cell(row.pair.sigma_c_MPa, "%.17g") + "," +
         cell(row.pair.sigma_f_MPa, "%.17g") + "," +
         cell(row.pair.sigma_c_MPa / row.pair.sigma_f_MPa) + "," +
         (row.feasible ? "true" : "false") + "," + cell(row.point.sigma_n_MPa, "%.17g") + "," +
         cell(row.point.sigma_s_MPa, "%.17g") + "," + cell(row.point.alpha(), "%.17g") + "," +
         cell(row.point.mu_b, "%.17g") + "," + (row.checked ? "true" : "false") + "," +
         (ach ? cell(row.achieved.sigma_c_MPa) : "") + "," +
         (ach ? cell(row.achieved.sigma_f_MPa) : "") + "," + (ach ? cell(row.err_c) : "") + "," +
         (ach ? cell(row.err_f) : "") + "," +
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
        .add("allowed_sigma_c", r.allowed_c)
        .add("allowed_sigma_f", r.allowed_f)
        .add("checks", r.checks)
        .add("reason", r.reason);
    if (rep.fresh_checks) row.add("validated", r.validated);
    if (const auto& v = r.validation)
      row.add("validation", io::Json()
                                .add("sigma_c_MPa", v->strengths.sigma_c_MPa)
                                .add("sigma_f_MPa", v->strengths.sigma_f_MPa)
                                .add("err_sigma_c", v->err_c)
                                .add("err_sigma_f", v->err_f)
                                .add("allowed_sigma_c", v->allowed_c)
                                .add("allowed_sigma_f", v->allowed_f));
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
    n.feasible += r.feasible, n.within_tolerance += r.within_tolerance, n.checked += r.checked,
        n.validated += r.validated;
  return n;
}

io::Json invert_json(const InvertReport& rep, const InvertOptions& /*o: the table holds its grid*/,
                     const std::string& out, const std::vector<io::Json>& row_posteriors) {
  io::Json j;
  const io::Json table = response_table_json(rep.table);
  const InvertCounts n = rep.counts();
  j.add("pairs", static_cast<int>(rep.rows.size()))
      .add("feasible", n.feasible)
      .add("checked", n.checked)
      .add("within_tolerance", n.within_tolerance)
      .add("evaluations", rep.evaluations);
  if (rep.fresh_checks) j.add("validated", n.validated);
  j.add("wall_s", rep.wall_s).add("table", table).add("rows", rows_json(rep, row_posteriors));
  if (!out.empty()) j.add("out", out);
  return j;
}

std::string invert_report(const InvertReport& rep, const InvertOptions& o, const std::string& out) {
  const InvertCounts n = rep.counts();
  std::string s;
  const std::string tol = shown(100 * o.rel_tolerance, "%.3g") + " %";
  appendf(s,
          "inverted %zu pairs with %s = %s: %d feasible, %d of %d checked within %s%s; %d "
          "forward pairs, %.1f s\n",
          rep.rows.size(), fixed_name(o).c_str(), shown(o.fixed_value).c_str(), n.feasible,
          n.within_tolerance, n.checked,
          (rep.table.realizations > 1 ? "max(" + tol + ", 2 sem)" : tol).c_str(),
          rep.fresh_checks
              ? (", " + std::to_string(n.validated) + " validated at fresh seeds").c_str()
              : "",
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
