#include "calibrate/solvers/nlopt_fit.h"

#include <algorithm>
#include <cmath>
#include <nlopt.hpp>
#include <optional>
#include <random>
#include <stdexcept>

namespace cal {

namespace {

// The NLopt algorithm of a method: local (Bobyqa .. NelderMead) or global (DirectL .. Esch);
// nullopt for multistart and the Ceres methods.
struct Algorithm {
  nlopt::algorithm id;
  bool global;
};
std::optional<Algorithm> nlopt_algorithm(Method m) {
  switch (m) {
    case Method::Bobyqa:
      return Algorithm{nlopt::LN_BOBYQA, false};
    case Method::Cobyla:
      return Algorithm{nlopt::LN_COBYLA, false};
    case Method::Sbplx:
      return Algorithm{nlopt::LN_SBPLX, false};
    case Method::NelderMead:
      return Algorithm{nlopt::LN_NELDERMEAD, false};
    case Method::DirectL:
      return Algorithm{nlopt::GN_DIRECT_L, true};
    case Method::Crs2:
      return Algorithm{nlopt::GN_CRS2_LM, true};
    case Method::Isres:
      return Algorithm{nlopt::GN_ISRES, true};
    case Method::Esch:
      return Algorithm{nlopt::GN_ESCH, true};
    default:
      return std::nullopt;
  }
}

// State shared by the stages of one run_nlopt call.
struct Context {
  Objective* objective = nullptr;
  double tol = 0;
  double floor_penalty = 0;  // see penalty()
  int all_fail_after = 0;    // stop when this many calls all failed
  int calls = 0, failed = 0;
  double worst_ok = 0;
  std::optional<Stop> reason;  // set just before a forced stop

  // Worse than every accepted point yet finite and of their order, so that model-based
  // methods (BOBYQA's quadratic) are not wrecked by a huge value. The floor is ten times the
  // cost of a run that measured nothing (every relative error -1).
  double penalty() const { return std::max(floor_penalty, 2 * worst_ok); }
};

// Runs the point and applies our stops (forced stop when done); false for a rejected point.
bool evaluate(Context& c, const double* x, unsigned n, Evaluation& e) {
  try {
    e = c.objective->evaluate(std::vector<double>(x, x + n));
  } catch (const BudgetExhausted&) {
    c.reason = Stop(FitStop::MaxEvaluations);
    throw nlopt::forced_stop();
  }
  ++c.calls;
  if (!e.ok) {
    ++c.failed;
    if (c.failed == c.calls && c.calls >= c.all_fail_after) {
      c.reason = Stop(FitStop::AllFailed);
      throw nlopt::forced_stop();
    }
    return false;
  }
  c.worst_ok = std::max(c.worst_ok, e.cost);
  // The exact criterion (every |r_i| < tol); the stopval set below is only sufficient.
  if (within_tolerance(e, c.tol)) {
    c.reason = Stop(FitStop::Converged);
    throw nlopt::forced_stop();
  }
  return true;
}

double cost_function(unsigned n, const double* x, double* /*grad: derivative-free only*/,
                     void* data) {
  Context& c = *static_cast<Context*>(data);
  Evaluation e;
  return evaluate(c, x, n, e) ? e.cost : c.penalty();
}

// COBYLA works on linear models of its objective and constraints, which fit a sum of squares
// badly (it crawls along the curved valley), so it gets the minimax form it was made for:
// minimise t subject to -t <= r_i(u) <= t, over (u, t). The residuals are each nearly linear.
double cobyla_objective(unsigned n, const double* x, double*, void*) {
  return x[n - 1];
}

void cobyla_constraints(unsigned m, double* result, unsigned n, const double* x, double*,
                        void* data) {
  Context& c = *static_cast<Context*>(data);
  Evaluation e;
  const double t = x[n - 1];
  if (!evaluate(c, x, n - 1, e)) {
    // Rejected: infeasible by a finite margin, so COBYLA steps away.
    std::fill(result, result + m, 10.0);
    return;
  }
  for (unsigned i = 0; i < m / 2; ++i) {
    result[2 * i] = e.residuals[i] - t;
    result[2 * i + 1] = -e.residuals[i] - t;
  }
}

Stop describe(nlopt::result r) {
  switch (r) {
    case nlopt::STOPVAL_REACHED:
      return Stop(FitStop::Converged);
    case nlopt::FTOL_REACHED:
      return {FitStop::Stalled, "ftol"};
    case nlopt::XTOL_REACHED:
      return {FitStop::Stalled, "xtol"};
    case nlopt::MAXEVAL_REACHED:
      return Stop(FitStop::MaxEvaluations);
    case nlopt::MAXTIME_REACHED:
      return {FitStop::Other, "max_time"};
    default:
      return {FitStop::Other, "nlopt result " + std::to_string(static_cast<int>(r))};
  }
}

// One NLopt run from x (updated in place) under the objective's current budget.
Stop run_stage(nlopt::algorithm algorithm, bool local, Context& c, std::vector<double> x,
               const FitOptions& options) {
  std::vector<double> step(x.size(), options.initial_step);
  const bool minimax = algorithm == nlopt::LN_COBYLA;
  if (minimax) {
    // t starts at the largest residual of the start point, with a step of half of it.
    Evaluation e;
    double t = 1.0;
    try {
      if (evaluate(c, x.data(), static_cast<unsigned>(x.size()), e))
        t = std::abs(
            *std::max_element(e.residuals.begin(), e.residuals.end(),
                              [](double a, double b) { return std::abs(a) < std::abs(b); }));
    } catch (const nlopt::forced_stop&) {
      return c.reason.value_or(Stop(FitStop::Forced));
    }
    x.push_back(t);
    step.push_back(std::max(0.5 * t, options.rel_tolerance));
  }
  nlopt::opt opt(algorithm, static_cast<unsigned>(x.size()));
  std::vector<double> lower(x.size(), 0.0), upper(x.size(), 1.0);
  if (minimax) upper.back() = 1e3;
  opt.set_lower_bounds(lower);
  opt.set_upper_bounds(upper);
  if (minimax) {
    opt.set_min_objective(cobyla_objective, nullptr);
    const unsigned m = 2 * static_cast<unsigned>(c.objective->targets().count());
    opt.add_inequality_mconstraint(cobyla_constraints, &c, std::vector<double>(m, 0.0));
  } else {
    opt.set_min_objective(cost_function, &c);
  }
  // cost < tol^2 / 2 implies every |r_i| < tol: a backstop to the exact test in evaluate().
  if (!minimax) opt.set_stopval(0.5 * options.rel_tolerance * options.rel_tolerance);
  // The budget is the objective's (distinct points); this only guards against a method
  // circling on cached points forever.
  opt.set_maxeval(4 * options.max_evaluations + 10);
  if (local) {
    opt.set_initial_step(step);
    // A step this small in the unit box is below any DEM jump: nothing more to learn.
    opt.set_xtol_abs(1e-4);
    // Minimax: t is the largest residual; a change below a tenth of the tolerance is noise.
    if (minimax) opt.set_ftol_abs(0.1 * options.rel_tolerance);
  }
  double f = 0;
  try {
    return describe(opt.optimize(x, f));
  } catch (const nlopt::forced_stop&) {
    return c.reason.value_or(Stop(FitStop::Forced));
  } catch (const BudgetExhausted&) {
    return Stop(FitStop::MaxEvaluations);
  } catch (const std::exception& e) {
    return {FitStop::Other, std::string("nlopt: ") + e.what()};
  }
}

// A stop that NLopt chose itself (step or change below its tolerance, another result), not ours.
bool natural_stop(FitStop s) {
  return s == FitStop::Stalled || s == FitStop::Other;
}

// A local method from x, restarted from the best point with a full initial step after a
// natural stop: on a staircase response a model-based method's trust region shrinks onto a
// plateau and it stops believing it converged. Restarts end when one brings no progress.
Stop run_local(nlopt::algorithm algorithm, Context& c, std::vector<double> x,
               const FitOptions& options) {
  Stop reason = run_stage(algorithm, true, c, std::move(x), options);
  for (int i = 0; i < options.restarts && natural_stop(reason.kind); ++i) {
    const auto before = c.objective->best();
    if (!before || c.objective->remaining() == 0) break;
    reason = run_stage(algorithm, true, c, before->unit, options);
    if (!(c.objective->best()->cost < (1 - 1e-3) * before->cost)) break;
  }
  return reason;
}

// A Latin hypercube of n points in the k-dimensional unit box, from a fixed generator (the
// same points on every platform and in every process: mt19937 is fully specified, and the
// draws are turned into numbers here rather than by a standard-library distribution).
std::vector<std::vector<double>> latin_hypercube(int n, int k, unsigned seed) {
  std::mt19937 rng(seed);
  auto uniform = [&] { return (static_cast<double>(rng()) + 0.5) / 4294967296.0; };
  std::vector<std::vector<double>> x(n, std::vector<double>(k));
  for (int j = 0; j < k; ++j) {
    std::vector<int> perm(n);
    for (int i = 0; i < n; ++i) perm[i] = i;
    for (int i = n - 1; i > 0; --i)
      std::swap(perm[i], perm[std::min(i, static_cast<int>(uniform() * (i + 1)))]);
    for (int i = 0; i < n; ++i) x[i][j] = (perm[i] + uniform()) / n;
  }
  return x;
}

// "multistart": a population first, then local searches. The start point and a Latin hypercube
// over the box (global_share of the budget in all) run as ONE batch, the population the
// executor can spread over threads or MPI ranks; then BOBYQA (with its restarts) from the best
// member, then from the next best, while the budget lasts and the tolerance is not met.
Stop run_multistart(Context& c, const FitOptions& options) {
  Objective& objective = *c.objective;
  const int k = objective.space().dim();
  const int population =
      std::clamp(static_cast<int>(std::lround(options.global_share * options.max_evaluations)), 1,
                 std::max(1, objective.remaining()));
  std::vector<std::vector<double>> design{objective.space().initial_unit()};
  for (auto& u : latin_hypercube(population - 1, k, options.seed)) design.push_back(u);
  std::vector<Evaluation> members;
  try {
    members = objective.evaluate_batch(design, options.threads);
  } catch (const BudgetExhausted&) {
    return {FitStop::MaxEvaluations, "multistart: max_evaluations in the population"};
  }
  std::string reason = "multistart: population of " + std::to_string(population);
  // Starts by cost, the failed members last (never a start); ties keep the design order.
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < members.size(); ++i)
    if (members[i].ok) order.push_back(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return members[a].cost < members[b].cost; });
  if (order.empty()) return {FitStop::AllFailed, reason + ": every forward run failed"};
  FitStop last = FitStop::Stalled;
  for (std::size_t n = 0; n < order.size(); ++n) {
    const auto best = objective.best();
    if (best && within_tolerance(*best, c.tol)) return {FitStop::Converged, reason + "; converged"};
    if (objective.remaining() == 0) return {FitStop::MaxEvaluations, reason + "; max_evaluations"};
    const Stop local = run_local(nlopt::LN_BOBYQA, c, members[order[n]].unit, options);
    reason += "; bobyqa from member " + std::to_string(order[n]) + ": " + local.text;
    last = local.kind;
    if (last == FitStop::Converged || last == FitStop::MaxEvaluations || last == FitStop::AllFailed)
      return {last, reason};
  }
  return {last, reason};
}

}  // namespace

Stop run_nlopt(Objective& objective, const FitOptions& options) {
  const int k = objective.space().dim();
  Context c;
  c.objective = &objective;
  c.tol = options.rel_tolerance;
  c.all_fail_after = 2 * k + 1;  // BOBYQA's initial design: by then the failure is no accident
  double nothing = 0;
  for (double w : objective.targets().weights()) nothing += 0.5 * w * w;
  c.floor_penalty = 10 * nothing;

  if (options.method == Method::Multistart) return run_multistart(c, options);
  const auto algorithm = nlopt_algorithm(options.method);
  if (!algorithm)
    throw std::invalid_argument("run_nlopt: " + to_string(options.method) +
                                " is not an NLopt method");
  if (!algorithm->global)
    return run_local(algorithm->id, c, objective.space().initial_unit(), options);

  // Global: the search gets a share of the budget, the BOBYQA polish the rest.
  const int search =
      std::max(1, static_cast<int>(std::lround(options.global_share * options.max_evaluations)));
  // NLopt's random generator is process-wide: seeding it here makes one fit reproducible.
  nlopt::srand(options.seed);
  const int base = objective.visited();
  objective.set_budget(base + std::min(options.max_evaluations, search));
  const Stop first = run_stage(algorithm->id, false, c, objective.space().initial_unit(), options);
  objective.set_budget(base + options.max_evaluations);
  const auto best = objective.best();
  const std::string name = to_string(options.method) + ": ";
  if (first.kind == FitStop::Converged || first.kind == FitStop::AllFailed || !best ||
      objective.remaining() == 0)
    return {first.kind, name + first.text};
  const Stop polish = run_local(nlopt::LN_BOBYQA, c, best->unit, options);
  // A global method has no convergence test of its own: it ends on its share of the budget, and
  // the fit was then bounded by the budget whatever the polish did, unless the polish converged.
  const bool budget = first.kind == FitStop::MaxEvaluations && polish.kind != FitStop::Converged;
  return {budget ? FitStop::MaxEvaluations : polish.kind,
          name + first.text + "; bobyqa polish: " + polish.text};
}

}  // namespace cal
