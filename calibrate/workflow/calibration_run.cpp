// run_calibration(): the start phase, the optimiser from the best point so far, the sensitivity
// at the result and the verdict, over one shared cache of forward points (calibration_config.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>

#include "calibrate/problem/report_text.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/response_table.h"
#include "io/config.h"

namespace cal {

namespace {

using io::ConfigError;

// The unit vector's value of free parameter i, and an initial value that maps back to it
// exactly (so that an optimiser started there hits the cache instead of re-running the
// point an ulp away).
double exact_initial(const ParameterSpace& s, int i, double u) {
  const double v = s.to_physical(i, u);
  double up = v, down = v;
  if (s.to_physical(i, s.to_unit(i, v)) == v) return v;
  for (int k = 0; k < 64; ++k) {
    up = std::nextafter(up, INFINITY);
    down = std::nextafter(down, -INFINITY);
    if (up <= s.free_spec(i).upper && s.to_physical(i, s.to_unit(i, up)) == v) return up;
    if (down >= s.free_spec(i).lower && s.to_physical(i, s.to_unit(i, down)) == v) return down;
  }
  return v;  // no exact preimage: the optimiser's first point runs once more
}

// The space with its initial point at unit coordinates u.
ParameterSpace space_starting_at(const ParameterSpace& s, const std::vector<double>& u) {
  std::vector<ParamSpec> specs = s.specs();
  int k = 0;
  for (ParamSpec& p : specs) {
    if (p.fixed) continue;
    p.initial = exact_initial(s, k, u.at(k));
    ++k;
  }
  return ParameterSpace(specs);
}

using Clock = std::chrono::steady_clock;

std::string describe(const Evaluation& e, const std::vector<std::string>& names) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "#%d sigma_n %.5g MPa, alpha %.4g, mu_b %.4g", e.index,
                e.point.sigma_n_MPa, e.point.alpha(), e.point.mu_b);
  std::string s = buf;
  if (!e.ok) return s + " -> rejected: " + e.strengths.message;
  std::snprintf(buf, sizeof buf, " -> sigma_c %.4g, sigma_f %.4g MPa, ratio %.4g;",
                e.strengths.sigma_c_MPa, e.strengths.sigma_f_MPa,
                e.strengths.sigma_c_MPa / e.strengths.sigma_f_MPa);
  s += buf;
  if (std::isfinite(e.strengths.sigma_confined_MPa))
    s += " sigma_confined " + formatted(e.strengths.sigma_confined_MPa, "%.4g") + " MPa;";
  for (size_t i = 0; i < names.size() && i < e.residuals.size(); ++i)
    s += " " + names[i] + " " + formatted(100 * e.residuals[i], "%+.2f") + " %";
  std::snprintf(buf, sizeof buf, " (%.1f s)", e.wall_s);
  return s + buf;
}

// The free shape parameter (mu_b or alpha) of a space, -1 if none.
int shape_index(const ParameterSpace& s) {
  const std::vector<Param> free = s.free_params();
  for (size_t i = 0; i < free.size(); ++i)
    if (free[i] == Param::MuB || free[i] == Param::Alpha) return static_cast<int>(i);
  return -1;
}

}  // namespace

std::string converged_reason(const Targets& t, const Strengths& s, double tol) {
  const double implied = s.sigma_c_MPa / s.sigma_f_MPa;
  std::vector<std::string> names;
  std::vector<double> errors;  // relative, per target in the order of t.weights()
  if (t.sigma_c_MPa)
    names.push_back("sigma_c"), errors.push_back(s.sigma_c_MPa / *t.sigma_c_MPa - 1);
  if (t.sigma_f_MPa)
    names.push_back("sigma_f"), errors.push_back(s.sigma_f_MPa / *t.sigma_f_MPa - 1);
  if (t.ratio)
    names.push_back("the ratio sigma_c / sigma_f"), errors.push_back(implied / *t.ratio - 1);
  if (t.sigma_confined_MPa)
    names.push_back("sigma_confined"),
        errors.push_back(s.sigma_confined_MPa / *t.sigma_confined_MPa - 1);
  const std::vector<double> weights = t.weights();
  auto list = [](const std::vector<std::string>& v) {
    std::string r;
    for (size_t i = 0; i < v.size(); ++i)
      r += (i == 0 ? "" : i + 1 == v.size() ? " and " : ", ") + v[i];
    return r;
  };
  auto percents = [](const std::vector<double>& v, const char* format) {
    std::vector<std::string> out;
    for (double x : v) out.push_back(formatted(100 * x, format) + " %");
    return io::join(out, ", ");
  };
  // An ensemble reaches a target within max(tol, 2 sem) (calibrate/problem/noise.cpp); when an
  // error needed that allowance, the sentence says so and gives each target's 2 sem.
  const std::vector<double> noise = residual_noise(t, s);
  std::vector<double> two_sem;
  bool by_noise = false;
  for (size_t i = 0; i < errors.size() && i < noise.size(); ++i) {
    two_sem.push_back(weights[i] > 0 ? noise[i] / weights[i] : 0.0);
    if (std::abs(weights[i] * errors[i]) >= tol && noise[i] > tol) by_noise = true;
  }
  const bool weighted = t.w_c != 1 || t.w_f != 1 || t.w_ratio != 1 || t.w_confined != 1;
  const std::string bound = by_noise ? "max(" + formatted(100 * tol, "%.3g") + " %, 2 sem)"
                                     : formatted(100 * tol, "%.3g") + " %";
  std::string r = (names.size() == 1 ? names[0] + " is" : list(names) + " are") + " within " +
                  bound + " of " + (names.size() == 1 ? "its target" : "their targets") +
                  (weighted ? " (weighted errors)" : "") + " (" + percents(errors, "%+.2f") +
                  (by_noise ? "; 2 sem " + percents(two_sem, "%.2f") : "") + ")";
  // The ratio two strength targets imply is not a target of its own: their errors add in it.
  if (t.sigma_c_MPa && t.sigma_f_MPa && !t.ratio)
    r += "; the ratio sigma_c / sigma_f they imply (" +
         formatted(*t.sigma_c_MPa / *t.sigma_f_MPa, "%.4g") + ") is " +
         formatted(100 * (implied / (*t.sigma_c_MPa / *t.sigma_f_MPa) - 1), "%+.2f") +
         " % off, not a target (the two errors add in it)";
  return r;
}

namespace {

// The bookkeeping the phases share: the clock, the journal (resumed rows, appends, phase), when
// each point was run (for wall_to_tolerance) and the progress lines.
struct Session {
  Session(const CalibrationConfig& c, const Targets& targets, const ParameterSpace& space,
          const Forward& f, JournalFile* journal, const CalibrationLog& log,
          const BatchExecutor& executor)
      : c(c),
        targets(targets),
        space(space),
        f(f),
        journal(journal),
        log(log),
        executor(executor) {}
  const CalibrationConfig& c;
  const Targets& targets;
  const ParameterSpace& space;
  const Forward& f;
  JournalFile* journal;
  const CalibrationLog& log;
  const BatchExecutor& executor;
  Clock::time_point t0 = Clock::now();
  std::vector<Evaluation> previous;  // journal rows of an earlier run
  std::map<int, double> elapsed_at;  // evaluation index -> seconds into this calibration
  std::mutex elapsed_mutex;
  std::string phase = "start";
  Journal on_run;

  double seconds() const { return std::chrono::duration<double>(Clock::now() - t0).count(); }
  void set_phase(const std::string& p) {
    phase = p;
    if (journal) journal->set_phase(p);
  }
  // An objective over space sharing the journal, the executor and the points seen so far.
  void prepare(Objective& o, const std::vector<Evaluation>& seen) const {
    if (executor) o.set_executor(executor);
    o.preload(seen);
  }
};

// Journal rows of an earlier run: every one is a cache hit from now on.
void open_session(Session& s) {
  s.previous = s.journal ? s.journal->evaluations() : std::vector<Evaluation>{};
  for (const Evaluation& e : s.previous) s.elapsed_at[e.index] = 0.0;  // cost nothing this time
  if (!s.previous.empty() && s.log)
    s.log("resuming from " + s.journal->path() + ": " + std::to_string(s.previous.size()) +
          " evaluations journalled, reused from the cache");
  const std::vector<std::string> names = s.targets.names();
  s.on_run = [&s, names](const Evaluation& e) {
    const double t = s.seconds();
    {
      std::lock_guard lock(s.elapsed_mutex);
      s.elapsed_at[e.index] = t;
    }
    if (s.journal) s.journal->append(e, t);
    if (s.log) s.log("[" + s.phase + "] " + describe(e, names));
  };
}

// The targets and the space of c, each valid (else io::ConfigError naming the file and section).
std::string file_of(const CalibrationConfig& c) {
  return c.file.empty() ? "calibration" : c.file;
}

Targets checked_targets(const CalibrationConfig& c) {
  const Targets targets = make_targets(c);
  try {
    targets.validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(file_of(c), "targets",
                      std::string(e.what()) + " (give --target, --sigma-c, --sigma-f or --ratio)");
  }
  return targets;
}

ParameterSpace checked_space(const CalibrationConfig& c) {
  const ParameterSpace space = make_space(c);
  try {
    space.validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(file_of(c), "parameters", e.what());
  }
  return space;
}

// Where the optimiser starts, and whether the start phase already ended the calibration.
struct Start {
  ScalingResult sres;
  bool done = false;  // the start phase solved the problem (or is the method)
  std::vector<double> unit;
};

// The response table's answer for the targets (c.table_start), clamped into the bounds.
std::optional<Point> table_guess(const Session& s) {
  const CalibrationConfig& c = s.c;
  const std::optional<StrengthPair> pair = strength_pair(s.targets);
  if (!c.table_start || !pair) return std::nullopt;
  const TableAnswer a = table_answer(*c.table_start, pair->sigma_c_MPa, pair->sigma_f_MPa,
                                     c.sigma_n.lower, c.sigma_n.upper);
  if (s.log)
    s.log("start: the response table answers sigma_n^b " + formatted(a.sigma_n_MPa, "%.5g") +
          " MPa, " + to_string(c.table_start->grid.shape) + " " + formatted(a.t, "%.4g") +
          (a.feasible                ? ""
           : a.sigma_n_out_of_bounds ? " (the target ratio is reached only outside the sigma_n^b "
                                       "bounds: clamped)"
                                     : " (the target ratio is outside the table: its nearest "
                                       "point)"));
  return s.space.resolve(s.space.to_unit(a.point));
}

// The start phase: the scaling method (start_evaluations iterations, or all of the method), the
// paper's Eqs. 12-14 or the [parameters] initial values; a response table's answer in place of
// the first guess of each.
Start start_phase(Session& s, Objective& a, CalibrationOutcome& out) {
  const CalibrationConfig& c = s.c;
  Start st;
  st.unit = s.space.initial_unit();
  const std::optional<Point> from_table = table_guess(s);
  if (from_table && c.method != Method::Scaling && c.start != StartRule::Scaling) {
    out.first_guess = *from_table;
    st.unit = s.space.to_unit(*from_table);
  } else if (c.method == Method::Scaling || c.start == StartRule::Scaling) {
    s.set_phase(c.method == Method::Scaling ? "scaling" : "start");
    ScalingOptions so;
    so.max_evaluations = c.method == Method::Scaling
                             ? c.max_evaluations
                             : std::min(c.start_evaluations, c.max_evaluations);
    so.rel_tolerance = c.rel_tolerance;
    so.secant_min_step = c.secant_min_step;
    so.paper_guess = c.start != StartRule::Initial;
    if (from_table) {
      so.first_guess = from_table;
      const std::shared_ptr<const ResponseTable> table = c.table_start;
      so.prior_log_slopes = [table](double t) { return table_log_slopes(*table, t); };
    } else if (c.start_log_slopes) {
      so.prior_log_slopes = [k = *c.start_log_slopes](double) { return k; };
    }
    std::string why;
    if (scaling_applicable(s.space, s.targets, &why)) {
      st.sres = scaling_solve(a, so);
      out.first_guess = st.sres.first_guess;
      if (const auto b = a.best()) st.unit = b->unit;
      st.done = c.method == Method::Scaling || st.sres.converged;
    } else if (s.log) {
      s.log("start: the scaling start does not apply (" + why +
            "); starting from [parameters] initial");
    }
  } else if (c.start == StartRule::Paper) {
    out.first_guess = paper_first_guess(s.space, s.targets);
    st.unit = s.space.to_unit(out.first_guess);
  } else {
    out.first_guess = s.space.resolve(st.unit);
  }
  return st;
}

FitOptions search_options(const CalibrationConfig& c) {
  FitOptions fo;
  fo.method = c.method == Method::Scaling ? Method::Bobyqa : c.method;
  fo.rel_tolerance = c.rel_tolerance;
  fo.fd_step = c.fd_step;
  fo.threads = c.threads;
  fo.seed = static_cast<unsigned>(c.seed);
  fo.initial_step = c.initial_step;
  fo.global_share = c.global_share;
  fo.restarts = c.restarts;
  fo.scatter = c.scatter;
  fo.sensitivity = false;
  return fo;
}

// The points of the calibration: every one seen (journal included) and those visited by this
// problem's phases, and the best.
struct Points {
  std::vector<Evaluation> seen, visited;
  std::optional<Evaluation> best;
  Stop search;  // the optimiser's stop (no text: it did not run)
};

// Search phase: the optimiser from the start point, sharing the cache.
void search_phase(Session& s, const Start& st, int visited_so_far, const FitOptions& fo,
                  CalibrationOutcome& out, Points& pts) {
  s.set_phase("search");
  Objective b(s.f, space_starting_at(s.space, st.unit), s.targets, s.on_run);
  s.prepare(b, pts.seen);
  FitOptions o = fo;
  o.max_evaluations = std::max(1, s.c.max_evaluations - visited_so_far);
  const FitResult r = fit(b, o);
  pts.search = Stop(r.stop, r.stop_reason);
  out.search_evaluations = b.runs();
  for (const Evaluation& e : b.history()) {
    pts.seen.push_back(e);
    if (std::none_of(pts.visited.begin(), pts.visited.end(),
                     [&](const Evaluation& v) { return v.point == e.point; }))
      pts.visited.push_back(e);
  }
  if (const auto bb = b.best(); bb && (!pts.best || bb->cost < pts.best->cost)) pts.best = bb;
}

// Evaluations, reuse and the first point within tolerance, over the visited points in index
// order.
void count_evaluations(Session& s, Points& pts, CalibrationOutcome& out) {
  std::vector<Evaluation>& visited = pts.visited;
  std::sort(visited.begin(), visited.end(),
            [](const auto& x, const auto& y) { return x.index < y.index; });
  // The stop rule's point, not a noisier lower cost.
  pts.best = prefer_reached(visited, s.c.rel_tolerance, pts.best);
  out.evaluations = out.start_evaluations + out.search_evaluations;
  out.reused =
      static_cast<int>(std::count_if(visited.begin(), visited.end(), [&](const Evaluation& e) {
        return std::any_of(s.previous.begin(), s.previous.end(),
                           [&](const Evaluation& p) { return p.point == e.point; });
      }));
  out.wall_s = s.seconds();
  for (size_t i = 0; i < visited.size(); ++i)
    if (visited[i].ok && within_tolerance(visited[i], s.c.rel_tolerance)) {
      out.evaluations_to_tolerance = static_cast<int>(i) + 1;
      out.wall_to_tolerance =
          s.elapsed_at.count(visited[i].index) ? s.elapsed_at[visited[i].index] : 0.0;
      break;
    }
  out.history = visited;
}

// The fit's point, strengths and residuals those of e.
void take_point(FitResult& r, const Evaluation& e) {
  r.point = e.point;
  r.parameters = ParameterSpace::named(e.point);
  r.strengths = e.strengths;
  r.residuals = e.residuals;
  r.cost = e.cost;
  r.unit = e.unit;
}

// The result, with its sensitivity at the best point (a cache hit): Jacobian, condition number
// and Gauss-Newton uncertainty.
void result_phase(Session& s, const FitOptions& fo, const Points& pts, CalibrationOutcome& out) {
  const CalibrationConfig& c = s.c;
  const Evaluation& best = *pts.best;
  if (!c.sensitivity) {
    take_point(out.fit, best);
    out.fit.method = c.method;
    out.fit.evaluations = out.evaluations;
    out.fit.history = pts.visited;
    out.fit.wall_s = out.wall_s;
    return;
  }
  s.set_phase("sensitivity");
  Objective o(s.f, space_starting_at(s.space, best.unit), s.targets, s.on_run);
  s.prepare(o, pts.seen);
  FitOptions so = fo;
  so.sensitivity = c.sensitivity;
  // The DEM honours the scaling law (docs/model.md 9, 5.7), as the scaling method assumes: where
  // it fixes the sigma_n^b column, auto differences only the shape parameter.
  so.stencil = c.sensitivity_stencil;
  FitResult r = sensitivity_at_start(o, so);
  out.sensitivity_evaluations = o.runs();
  r.evaluations = out.evaluations;
  r.method = c.method;
  r.history = pts.visited;
  out.fit = r;
  if (r.point == best.point) {
    out.fit.wall_s = out.wall_s;
  } else {
    take_point(out.fit, best);  // no exact preimage of the best point: report the point itself
  }
}

// Not converged with a shape parameter at a bound whose ratio error points outwards: out of
// reach (status unreachable).
void bound_verdict(const Session& s, const Evaluation& best, CalibrationOutcome& out) {
  const int i = shape_index(s.space);
  // The ratio's Newton step needs one shape parameter against sigma_c and sigma_f alone.
  if (i < 0 || best.residuals.size() < 2 || !s.targets.sigma_c_MPa || !s.targets.sigma_f_MPa ||
      s.targets.sigma_confined_MPa)
    return;
  const double u = best.unit.at(i);
  const double shape = best.residuals[0] - best.residuals[1];  // ~ ratio error
  const bool at_upper = u > 1 - 1e-3, at_lower = u < 1e-3;
  if (!(at_upper || at_lower) || out.fit.jacobian.cols() <= i) return;
  const double slope = out.fit.jacobian(0, i) - out.fit.jacobian(1, i);
  const double du = -shape / slope;  // Newton step on the ratio error
  if ((at_upper && du > 0) || (at_lower && du < 0)) {
    out.reachable = false;
    out.status = Verdict::Unreachable;
    out.reason = "the ratio error " + formatted(100 * shape, "%+.2f") +
                 " % cannot be removed: " + s.space.free_names()[i] + " is at its " +
                 (at_upper ? "upper" : "lower") +
                 " bound and the slope points outside; the best point is the nearest reachable";
  }
}

// The verdict: status, reason, reachability.
void verdict(const Session& s, const Start& st, const Points& pts, CalibrationOutcome& out) {
  const CalibrationConfig& c = s.c;
  const double tol = c.rel_tolerance;
  const std::optional<Evaluation>& best = pts.best;
  const ScalingResult& sres = st.sres;
  out.fit.converged = best && within_tolerance(*best, tol);
  out.feasible = out.fit.converged;
  if (!best) {
    out.status = Verdict::Failed;
    out.reason = "no forward run succeeded";
    out.reachable = false;
  } else if (out.feasible) {
    out.status = Verdict::Converged;
    out.reason = converged_reason(s.targets, best->strengths, tol);
  } else if (c.method == Method::Scaling || sres.stop_reason == Verdict::Unreachable) {
    out.status =
        sres.stop_reason == Verdict::Converged ? Verdict::MaxEvaluations : sres.stop_reason;
    out.reachable = sres.reachable;
    out.step = sres.step;
    out.reason = !sres.reason.empty()
                     ? sres.reason
                     : "not converged (" + to_string(sres.stop_reason) + ") within " +
                           std::to_string(c.max_evaluations) + " evaluations";
  } else {
    out.status = pts.search.kind == FitStop::MaxEvaluations ? Verdict::MaxEvaluations
                                                            : Verdict::NotConverged;
    out.reason = "not converged: " + pts.search.text;
    bound_verdict(s, *best, out);
  }
}

}  // namespace

CalibrationOutcome run_calibration(const CalibrationConfig& c, const Forward& f,
                                   JournalFile* journal, const CalibrationLog& log,
                                   const BatchExecutor& executor) {
  const Targets targets = checked_targets(c);
  const ParameterSpace space = checked_space(c);
  Session s(c, targets, space, f, journal, log, executor);

  CalibrationOutcome out;
  out.method = c.method;
  out.start = c.start;
  out.identifiable = identifiable(space, targets);
  out.fit.identifiability = identifiability_report(space, targets);
  out.fit.identifiable = out.identifiable;
  out.fit.free_names = space.free_names();
  out.fit.residual_names = targets.names();
  if (!out.identifiable) {
    out.status = Verdict::NotIdentifiable;
    out.reason = out.fit.identifiability;
    return out;
  }
  std::string error;
  if (c.method == Method::Scaling && !scaling_applicable(space, targets, &error))
    throw ConfigError(file_of(c), "method.name", "scaling cannot solve this problem: " + error);
  if (c.sensitivity && c.sensitivity_stencil == SensitivityStencil::ScalingLaw &&
      choose_stencil(space, targets) != SensitivityStencil::ScalingLaw)
    throw ConfigError(file_of(c), "method.sensitivity_stencil",
                      "\"scaling_law\" needs sigma_n_MPa free with at most one of alpha, mu_b "
                      "and no sigma_confined target (allowed here: \"auto\", \"central\")");
  open_session(s);

  Objective a(f, space, targets, s.on_run);
  s.prepare(a, s.previous);
  const Start st = start_phase(s, a, out);
  out.start_evaluations = a.runs();

  const FitOptions fo = search_options(c);
  Points pts;
  pts.seen = s.previous;
  for (const Evaluation& e : a.history()) pts.seen.push_back(e);
  pts.visited = a.history();
  pts.best = a.best();
  if (!st.done) search_phase(s, st, a.visited(), fo, out, pts);
  count_evaluations(s, pts, out);
  if (pts.best) result_phase(s, fo, pts, out);
  out.total_wall_s = s.seconds();
  verdict(s, st, pts, out);
  return out;
}

CalibrationOutcome run_calibration(const CalibrationConfig& given, const DemForward& forward,
                                   JournalFile* journal, const CalibrationLog& log,
                                   const BatchExecutor& executor) {
  CalibrationConfig c = given;
  resolve_constraint(c, forward);
  resolve_method(c);
  CalibrationOutcome out = run_calibration(c, forward.forward(), journal, log, executor);
  if (!out.fit.parameters.empty()) out.run_overrides = forward.run_overrides(out.fit.point);
  return out;
}

}  // namespace cal
