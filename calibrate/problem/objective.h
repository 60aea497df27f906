// The calibration objective: unit-box coordinates -> full bond parameters -> forward run ->
// weighted relative residuals. Owns the evaluation cache (a DEM run costs minutes, so the same
// point never runs twice, and a journal read back after an interruption seeds it) and the
// evaluation budget. Knows nothing of any optimiser: the NLopt and Ceres adapters translate a
// failed run (ok = false) into their own language (a penalty or forced stop; false).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <future>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "calibrate/problem/parameters.h"

namespace cal {

// What one forward run measured. ok = false is a rejected point (diverged, no peak, ...);
// a strength that was not asked for stays NaN.
struct Strengths {
  bool ok = false;
  std::string message;
  double sigma_c_MPa = kNaN;  // uniaxial compressive strength, Eq. 10 [MPa]
  double sigma_f_MPa = kNaN;  // flexural strength, Eq. 11 [MPa]
  // Axial strength of the confined prism (docs/model.md 5.8): run only by a forward that has the
  // confined scene (a sigma_confined target), NaN otherwise.
  double sigma_confined_MPa = kNaN;
  // An ensemble of realizations (calibrate/dem/ensemble.h): the strengths above are its means;
  // the standard error of each mean and the seed-to-seed coefficient of variation (sd / mean).
  // NaN for a single run.
  int realizations = 1;
  double sigma_c_sem_MPa = kNaN, sigma_f_sem_MPa = kNaN;
  double sigma_c_cv = kNaN, sigma_f_cv = kNaN;
  double sigma_confined_sem_MPa = kNaN, sigma_confined_cv = kNaN;  // the confined prism's
};

// The forward model: must be deterministic and thread-safe (batches call it side by side).
// need_c / need_f say which test the targets need, so an unneeded one is not run.
using Forward = std::function<Strengths(const Point& p, bool need_c, bool need_f)>;

// Called once per point of a batch as soon as its strengths are known, possibly from several
// threads at once (the caller serialises what needs it). wall_s: the point's forward time [s].
using PointDone = std::function<void(std::size_t i, const Strengths& s, double wall_s)>;

// Runs every point (need_c / need_f: which tests the targets need), `threads` points side by
// side where the executor runs threads, and returns when every point is done. A forward that
// throws is a rejected point (ok = false, "forward threw: ..."), never an exception here; an
// executor that cannot run at all (every MPI worker lost) throws std::runtime_error.
using BatchExecutor = std::function<void(const std::vector<Point>& points, bool need_c, bool need_f,
                                         int threads, const PointDone& done)>;

// Measured macro strengths to match. Residuals are weighted relative errors,
// w (achieved / target - 1), in the order sigma_c, sigma_f, ratio, sigma_confined for those
// present (the confined one last, so that the others keep their places).
struct Targets {
  std::optional<double> sigma_c_MPa, sigma_f_MPa;
  std::optional<double> ratio;               // sigma_c / sigma_f [-]
  std::optional<double> sigma_confined_MPa;  // axial strength of the confined prism [MPa]
  double w_c = 1, w_f = 1, w_ratio = 1, w_confined = 1;

  // At least one; targets and weights finite, > 0. Throws std::invalid_argument.
  void validate() const;
  int count() const;
  bool need_c() const { return sigma_c_MPa || ratio; }
  bool need_f() const { return sigma_f_MPa || ratio; }
  // The confined test is not a flag of Forward: a forward runs it when built with its scene.
  bool need_confined() const { return sigma_confined_MPa.has_value(); }
  std::vector<std::string> names() const;  // "sigma_c", "sigma_f", "ratio", "sigma_confined"
  std::vector<double> weights() const;
};

// Weighted relative residuals; NaN entries when a needed strength is missing or not positive
// (the caller turns that into a rejected point).
std::vector<double> residuals(const Targets& t, const Strengths& s);
bool within_tolerance(const std::vector<double>& r, double tol);  // every |r_i| < tol

// Twice the standard error of each residual of residuals(t, s), in the same weighted relative
// units: what an ensemble mean cannot resolve (calibrate/problem/noise.cpp). Zeros for single runs.
std::vector<double> residual_noise(const Targets& t, const Strengths& s);

// One forward run, as the journal records it.
struct Evaluation {
  int index = -1;            // order of completion, 0-based; a resumed run continues the count
  Point point;               // the cache key
  std::vector<double> unit;  // unit-box coordinates that produced it (recomputed if empty)
  Strengths strengths;
  std::vector<double> residuals;  // empty when !ok
  double cost = kNaN;             // 0.5 sum r_i^2; NaN when !ok (never handed to an optimiser)
  std::vector<double> noise;      // residual_noise() of each residual; empty: exact
  bool ok = false;
  double wall_s = 0;  // forward run time [s]
};

// The noise-aware stop rule: every |r_i| < max(tol, noise_i). A target is reached when the
// ensemble mean is within the tolerance or within twice its standard error of it: closer than
// that is noise, which another set of seeds would not reproduce.
bool within_tolerance(const Evaluation& e, double tol);

// The best of the reached points (within_tolerance(e, tol)), lowest cost first, else `best`: with
// noisy strengths a point within 2 sem can cost more than one outside it, and it is the answer.
std::optional<Evaluation> prefer_reached(const std::vector<Evaluation>& visited, double tol,
                                         std::optional<Evaluation> best);

using Journal = std::function<void(const Evaluation&)>;

// A new point was asked for after the budget of distinct points was spent.
struct BudgetExhausted : std::runtime_error {
  BudgetExhausted() : std::runtime_error("evaluation budget exhausted") {}
};

class Objective {
 public:
  // journal is called once per forward run (never for a cache hit), one call at a time.
  // The forward runs go through thread_executor(forward) unless set_executor() says otherwise.
  Objective(Forward forward, ParameterSpace space, Targets targets, Journal journal = {});
  Objective(const Objective&) = delete;
  Objective& operator=(const Objective&) = delete;

  // Where batches run (e.g. cal::farm_executor: over MPI ranks). Call before any evaluation.
  void set_executor(BatchExecutor executor) { executor_ = std::move(executor); }

  const ParameterSpace& space() const { return space_; }
  const Targets& targets() const { return targets_; }

  // The evaluation at unit coordinates u (clamped into the box). Thread-safe; a point already
  // run, preloaded or in flight on another thread is a hit. Throws BudgetExhausted.
  Evaluation evaluate(const std::vector<double>& u);
  // Several points as one batch of the executor (threads: up to that many runs at once on the
  // thread executor); results in input order. The new points take their indices in input order
  // before any runs, so the journal's indices do not depend on which run finished first. When
  // the budget runs out inside the batch, the points before are run and BudgetExhausted thrown.
  std::vector<Evaluation> evaluate_batch(const std::vector<std::vector<double>>& us, int threads);
  // The cached evaluation at u, without running or counting anything.
  std::optional<Evaluation> lookup(const std::vector<double>& u) const;

  // Seed the cache from a journal (e.g. after an interruption): those points are hits.
  void preload(const std::vector<Evaluation>& journal);

  // At most max_points distinct points visited (run or reused); < 0: unlimited. Counting
  // reused points too makes a resumed calibration replay the same trajectory to the same end.
  void set_budget(int max_points);
  int remaining() const;  // distinct points still allowed (INT_MAX when unlimited)

  int runs() const;      // forward runs made by this object
  int hits() const;      // requests served from the cache
  int failures() const;  // forward runs with ok = false
  int visited() const;   // distinct points visited (runs + reused preloaded points)

  std::optional<Evaluation> best() const;   // lowest cost among the visited ok points
  std::vector<Evaluation> history() const;  // the visited points, by index

 private:
  struct Entry {
    std::shared_future<Evaluation> result;
    bool visited = false;
  };
  using Key = std::tuple<double, double, double>;
  static Key key_of(const Point& p) { return {p.sigma_n_MPa, p.sigma_s_MPa, p.mu_b}; }
  // The evaluation of a finished forward run (residuals, cost), index not set.
  Evaluation assess(const Point& p, const std::vector<double>& u, const Strengths& s,
                    double wall_s) const;
  // The steps of evaluate_batch: a new point to run, the cache look-up and reservation of the
  // batch (true: the budget ran out), and the run of the new points.
  struct Job;
  bool reserve(const std::vector<std::vector<double>>& us, std::vector<Job>& jobs,
               std::vector<std::shared_future<Evaluation>>& results);
  void run_jobs(std::vector<Job>& jobs, int threads);

  Forward forward_;
  BatchExecutor executor_;
  ParameterSpace space_;
  Targets targets_;
  Journal journal_;

  mutable std::mutex mutex_;  // guards everything below
  std::map<Key, Entry> cache_;
  int budget_ = -1, visited_ = 0, runs_ = 0, hits_ = 0, failures_ = 0, next_index_ = 0;
  std::mutex journal_mutex_;  // one journal call at a time
};

// Central differences of the residuals at u with unit-box step h (stencil shifted inside the
// box at a bound; one-sided where one side fails), the 2k stencil points run as one batch. With
// noisy strengths (ensembles) the step doubles, at most twice, while step_below_noise().
// ok = false when the centre fails or both sides of some column fail.
struct Stencil {
  bool ok = false;
  Evaluation center;
  Eigen::MatrixXd jacobian;  // m x k, d r_i / d u_j
  std::vector<int> columns;  // the columns differenced; the others are zero (the caller's)
};
Stencil central_difference(Objective& objective, const std::vector<double>& u, double h,
                           int threads);
// The same on the listed columns only: 2 points per listed column (none: the centre alone).
Stencil central_difference(Objective& objective, const std::vector<double>& u, double h,
                           int threads, const std::vector<int>& columns);

// Some differenced column of s changes by no more than the centre's noise (2 sem) on every
// residual across span (the stencil's width in the unit box): that difference measured noise,
// not a slope.
bool step_below_noise(const Stencil& s, double span);

}  // namespace cal
