#include "calibrate/workflow/invert_confined.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "calibrate/problem/executor.h"
#include "calibrate/problem/report_text.h"

namespace cal {

bool any_confined(const std::vector<MeasuredPair>& pairs) {
  return std::any_of(pairs.begin(), pairs.end(),
                     [](const MeasuredPair& p) { return p.confined(); });
}

CalibrationConfig confined_row_config(const CalibrationConfig& c, const MeasuredPair& pair,
                                      int threads) {
  CalibrationConfig r = c;
  r.dataset.clear();
  r.ratio = 0;
  r.modulus_GPa = 0;
  r.sigma_c_MPa = pair.sigma_c_MPa;
  r.sigma_f_MPa = pair.sigma_f_MPa;
  r.sigma_confined_MPa = pair.sigma_confined_MPa;
  r.fix = Fix::None;  // three tests fix three unknowns
  resolve_method(r);  // the default method becomes the three-target one
  r.threads = threads;
  return r;
}

namespace {

// One row's three-target calibration as an inversion row.
InvertRow confined_row(const CalibrationConfig& c, const DemForward& forward,
                       const MeasuredPair& pair, const InvertOptions& o, int& evaluations,
                       const InvertLog& log, const BatchExecutor& executor) {
  const CalibrationConfig rc = confined_row_config(c, pair, o.threads);
  const CalibrationLog row_log = [&](const std::string& line) {
    if (log) log("invert: " + pair.id + ": " + line);
  };
  const CalibrationOutcome r = run_calibration(rc, forward, nullptr, row_log, executor);
  evaluations += r.evaluations + r.sensitivity_evaluations;
  InvertRow row;
  row.pair = pair;
  row.three_targets = true;
  row.checked = true;
  row.checks = r.evaluations + r.sensitivity_evaluations;
  row.point = r.fit.point;
  row.achieved = r.fit.strengths;
  row.feasible = row.within_tolerance = r.feasible;
  if (r.fit.strengths.ok) {
    row.err_c = r.fit.strengths.sigma_c_MPa / pair.sigma_c_MPa - 1;
    row.err_f = r.fit.strengths.sigma_f_MPa / pair.sigma_f_MPa - 1;
    row.err_confined = r.fit.strengths.sigma_confined_MPa / pair.sigma_confined_MPa - 1;
  }
  row.reason = r.feasible ? std::string() : std::string(to_string(r.status)) + ": " + r.reason;
  if (log)
    log("invert: " + pair.id + " (three targets): sigma_n " + shown(row.point.sigma_n_MPa, "%.4g") +
        " MPa, alpha " + shown(row.point.alpha(), "%.4g") + ", mu_b " +
        shown(row.point.mu_b, "%.4g") + ", errors sigma_c " + shown(100 * row.err_c, "%+.2f") +
        " %, sigma_f " + shown(100 * row.err_f, "%+.2f") + " %, sigma_confined " +
        shown(100 * row.err_confined, "%+.2f") + " % (" + std::to_string(row.checks) + " runs)" +
        (r.feasible ? "" : " [not within tolerance]"));
  return row;
}

}  // namespace

std::vector<CalibrationPosterior> row_posteriors(const CalibrationConfig& c,
                                                 const DemForward& forward,
                                                 const std::vector<InvertRow>& rows,
                                                 const CalibrationLog& log,
                                                 const BatchExecutor& executor) {
  std::vector<InvertRow> table_rows;
  for (const InvertRow& r : rows)
    if (!r.three_targets) table_rows.push_back(r);
  const std::vector<CalibrationPosterior> shared =
      run_pair_posteriors(c, forward, table_rows, log, executor);
  std::vector<CalibrationPosterior> out;
  std::size_t next = 0;
  for (const InvertRow& r : rows) {
    if (!r.three_targets) {
      out.push_back(shared.at(next++));
      continue;
    }
    // Around the row's fit, as `icedem calibrate --posterior` is around its own.
    const CalibrationConfig rc = confined_row_config(c, r.pair, c.threads);
    CalibrationOutcome fit;
    if (r.achieved.ok) {
      fit.fit.point = r.point;
      fit.fit.strengths = r.achieved;
      fit.fit.parameters = ParameterSpace::named(r.point);
    }
    const CalibrationLog row_log = [&](const std::string& line) {
      if (log) log(r.pair.id + ": " + line);
    };
    out.push_back(run_posterior(rc, forward, fit, nullptr, row_log, executor));
  }
  return out;
}

InvertReport invert_rows(const CalibrationConfig& c, const DemForward& forward,
                         const std::vector<MeasuredPair>& pairs, const InvertOptions& o,
                         const InvertLog& log, const BatchExecutor& executor,
                         const ResponseTable* table) {
  const auto t0 = std::chrono::steady_clock::now();
  if (any_confined(pairs) && !forward.has_confined())
    throw std::invalid_argument("invert: rows with sigma_confined_MPa need the confined scene");
  const BatchExecutor exec = executor ? executor : thread_executor(forward.forward());
  std::vector<MeasuredPair> table_pairs;
  for (const MeasuredPair& p : pairs)
    if (!p.confined()) table_pairs.push_back(p);
  InvertReport rep;
  if (!table_pairs.empty()) rep = invert(forward.forward(), table_pairs, o, log, exec, table);
  std::vector<InvertRow> rows;
  std::size_t next = 0;  // the next table row, in the table pairs' order
  for (const MeasuredPair& p : pairs)
    rows.push_back(p.confined() ? confined_row(c, forward, p, o, rep.evaluations, log, exec)
                                : rep.rows.at(next++));
  rep.rows = std::move(rows);
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace cal
