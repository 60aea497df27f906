#include "calibrate/problem/objective.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <thread>

#include "calibrate/problem/executor.h"

namespace cal {

namespace {
bool positive(double v) {
  return std::isfinite(v) && v > 0;
}
}  // namespace

void Targets::validate() const {
  if (count() == 0) throw std::invalid_argument("targets: none given (sigma_c, sigma_f or ratio)");
  if (sigma_c_MPa && !positive(*sigma_c_MPa))
    throw std::invalid_argument("targets: sigma_c must be > 0");
  if (sigma_f_MPa && !positive(*sigma_f_MPa))
    throw std::invalid_argument("targets: sigma_f must be > 0");
  if (ratio && !positive(*ratio)) throw std::invalid_argument("targets: ratio must be > 0");
  if (sigma_confined_MPa && !positive(*sigma_confined_MPa))
    throw std::invalid_argument("targets: sigma_confined must be > 0");
  if (!positive(w_c) || !positive(w_f) || !positive(w_ratio) || !positive(w_confined))
    throw std::invalid_argument("targets: weights must be finite and > 0");
}

int Targets::count() const {
  return int(sigma_c_MPa.has_value()) + int(sigma_f_MPa.has_value()) + int(ratio.has_value()) +
         int(sigma_confined_MPa.has_value());
}

std::vector<std::string> Targets::names() const {
  std::vector<std::string> n;
  if (sigma_c_MPa) n.push_back("sigma_c");
  if (sigma_f_MPa) n.push_back("sigma_f");
  if (ratio) n.push_back("ratio");
  if (sigma_confined_MPa) n.push_back("sigma_confined");
  return n;
}

std::vector<double> Targets::weights() const {
  std::vector<double> w;
  if (sigma_c_MPa) w.push_back(w_c);
  if (sigma_f_MPa) w.push_back(w_f);
  if (ratio) w.push_back(w_ratio);
  if (sigma_confined_MPa) w.push_back(w_confined);
  return w;
}

std::vector<double> residuals(const Targets& t, const Strengths& s) {
  // A strength that is missing, zero or negative cannot be compared: NaN marks it.
  auto rel = [](double achieved, double target, double w) {
    return positive(achieved) ? w * (achieved / target - 1.0) : kNaN;
  };
  std::vector<double> r;
  if (t.sigma_c_MPa) r.push_back(rel(s.sigma_c_MPa, *t.sigma_c_MPa, t.w_c));
  if (t.sigma_f_MPa) r.push_back(rel(s.sigma_f_MPa, *t.sigma_f_MPa, t.w_f));
  if (t.ratio) {
    const bool both = positive(s.sigma_c_MPa) && positive(s.sigma_f_MPa);
    r.push_back(both ? rel(s.sigma_c_MPa / s.sigma_f_MPa, *t.ratio, t.w_ratio) : kNaN);
  }
  if (t.sigma_confined_MPa)
    r.push_back(rel(s.sigma_confined_MPa, *t.sigma_confined_MPa, t.w_confined));
  return r;
}

bool within_tolerance(const std::vector<double>& r, double tol) {
  return !r.empty() && std::all_of(r.begin(), r.end(), [&](double x) { return std::abs(x) < tol; });
}

Objective::Objective(Forward forward, ParameterSpace space, Targets targets, Journal journal)
    : forward_(std::move(forward)),
      executor_(thread_executor(forward_)),
      space_(std::move(space)),
      targets_(std::move(targets)),
      journal_(std::move(journal)) {}

Evaluation Objective::assess(const Point& p, const std::vector<double>& u, const Strengths& s,
                             double wall_s) const {
  Evaluation e;
  e.point = p;
  e.unit = u;
  e.strengths = s;
  e.wall_s = wall_s;
  if (e.strengths.ok) {
    e.residuals = residuals(targets_, e.strengths);
    e.ok = std::all_of(e.residuals.begin(), e.residuals.end(),
                       [](double r) { return std::isfinite(r); });
    if (!e.ok) e.strengths.message = "a needed strength is missing, not positive or not finite";
  }
  if (e.ok) {
    e.cost = 0;
    for (double r : e.residuals) e.cost += 0.5 * r * r;
    e.noise = residual_noise(targets_, e.strengths);
  } else {
    e.residuals.clear();
  }
  return e;
}

Evaluation Objective::evaluate(const std::vector<double>& u) {
  return evaluate_batch({u}, 1).front();
}

struct Objective::Job {
  Point point;
  std::vector<double> unit;
  int index;
  std::promise<Evaluation> promise;
};

// Under the lock, in input order: hits (run, preloaded or in flight elsewhere) take the cached
// future; new points reserve an index and a cache entry, so that a concurrent request for the
// same point waits for this run instead of starting its own.
bool Objective::reserve(const std::vector<std::vector<double>>& us, std::vector<Job>& jobs,
                        std::vector<std::shared_future<Evaluation>>& results) {
  bool exhausted = false;
  std::lock_guard lock(mutex_);
  for (std::size_t i = 0; i < us.size(); ++i) {
    std::vector<double> u = space_.clamp(us[i]);
    const Point p = space_.resolve(u);
    auto it = cache_.find(key_of(p));
    if (it != cache_.end()) {
      if (!it->second.visited) {
        if (budget_ >= 0 && visited_ >= budget_) {
          exhausted = true;  // the rest still counts its hits, as single calls would
          continue;
        }
        it->second.visited = true;
        ++visited_;
      }
      ++hits_;
      results[i] = it->second.result;
      continue;
    }
    if (budget_ >= 0 && visited_ >= budget_) {
      exhausted = true;
      continue;
    }
    jobs.push_back(Job{p, std::move(u), next_index_++, {}});
    results[i] = jobs.back().promise.get_future().share();
    cache_[key_of(p)] = Entry{results[i], true};
    ++visited_;
  }
  return exhausted;
}

// The new points as one batch of the executor, each journalled as it finishes.
void Objective::run_jobs(std::vector<Job>& jobs, int threads) {
  std::vector<Point> points;
  for (const Job& j : jobs) points.push_back(j.point);
  std::vector<char> fulfilled(jobs.size(), 0);
  try {
    executor_(points, targets_.need_c(), targets_.need_f(), threads,
              [&](std::size_t k, const Strengths& s, double wall_s) {
                Job& j = jobs[k];
                Evaluation e = assess(j.point, j.unit, s, wall_s);
                e.index = j.index;
                {
                  std::lock_guard lock(mutex_);
                  ++runs_;
                  if (!e.ok) ++failures_;
                }
                j.promise.set_value(e);
                fulfilled[k] = 1;
                if (journal_) {
                  std::lock_guard lock(journal_mutex_);
                  journal_(e);
                }
              });
  } catch (...) {
    // The executor cannot go on (e.g. every MPI worker lost): waiters get the error too.
    for (std::size_t k = 0; k < jobs.size(); ++k)
      if (!fulfilled[k]) jobs[k].promise.set_exception(std::current_exception());
    throw;
  }
}

std::vector<Evaluation> Objective::evaluate_batch(const std::vector<std::vector<double>>& us,
                                                  int threads) {
  std::vector<Job> jobs;
  std::vector<std::shared_future<Evaluation>> results(us.size());
  const bool exhausted = reserve(us, jobs, results);
  if (!jobs.empty()) run_jobs(jobs, threads);
  if (exhausted) throw BudgetExhausted();
  // Results in input order (a hit in flight on another thread waits here).
  std::vector<Evaluation> out;
  out.reserve(us.size());
  for (const auto& r : results) out.push_back(r.get());
  return out;
}

std::optional<Evaluation> Objective::lookup(const std::vector<double>& u) const {
  const Point p = space_.resolve(space_.clamp(u));
  std::lock_guard lock(mutex_);
  auto it = cache_.find(key_of(p));
  if (it == cache_.end() ||
      it->second.result.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
    return std::nullopt;
  return it->second.result.get();
}

void Objective::preload(const std::vector<Evaluation>& journal) {
  std::lock_guard lock(mutex_);
  for (Evaluation e : journal) {
    if (cache_.count(key_of(e.point))) continue;
    if (e.unit.size() != static_cast<size_t>(space_.dim())) e.unit = space_.to_unit(e.point);
    if (e.ok) e.noise = residual_noise(targets_, e.strengths);  // from the journalled sems
    std::promise<Evaluation> ready;
    ready.set_value(e);
    cache_[key_of(e.point)] = Entry{ready.get_future().share(), false};
    next_index_ = std::max(next_index_, e.index + 1);
  }
}

void Objective::set_budget(int max_points) {
  std::lock_guard lock(mutex_);
  budget_ = max_points;
}

int Objective::remaining() const {
  std::lock_guard lock(mutex_);
  return budget_ < 0 ? INT_MAX : std::max(0, budget_ - visited_);
}

int Objective::runs() const {
  std::lock_guard lock(mutex_);
  return runs_;
}
int Objective::hits() const {
  std::lock_guard lock(mutex_);
  return hits_;
}
int Objective::failures() const {
  std::lock_guard lock(mutex_);
  return failures_;
}
int Objective::visited() const {
  std::lock_guard lock(mutex_);
  return visited_;
}

std::vector<Evaluation> Objective::history() const {
  std::vector<Evaluation> h;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [key, entry] : cache_)
      if (entry.visited &&
          entry.result.wait_for(std::chrono::seconds(0)) == std::future_status::ready)
        h.push_back(entry.result.get());
  }
  std::sort(h.begin(), h.end(), [](const auto& a, const auto& b) { return a.index < b.index; });
  return h;
}

std::optional<Evaluation> Objective::best() const {
  std::optional<Evaluation> best;
  // Ties (a plateau of a jumpy response) go to the earliest point, so the answer is stable.
  for (const Evaluation& e : history())
    if (e.ok && (!best || e.cost < best->cost)) best = e;
  return best;
}

namespace {

Stencil difference_at(Objective& objective, const std::vector<double>& u_in, double h, int threads,
                      const std::vector<int>& columns) {
  const std::vector<double> u = objective.space().clamp(u_in);
  h = std::clamp(h, 1e-12, 0.5);  // the shifted stencil needs 2h <= 1
  const int k = static_cast<int>(u.size());
  // Stencil: the centre, then lo_j and hi_j per listed column, shifted inside the box at a
  // bound so that the span stays 2h (h <= 0.5).
  std::vector<std::vector<double>> points{u};
  std::vector<double> lo(k), hi(k);
  for (const int j : columns) {
    lo[j] = std::clamp(u[j] - h, 0.0, 1.0 - 2 * h);
    hi[j] = lo[j] + 2 * h;
    if (u[j] - h >= 0 && u[j] + h <= 1) lo[j] = u[j] - h, hi[j] = u[j] + h;
    for (double x : {lo[j], hi[j]}) {
      points.push_back(u);
      points.back()[j] = x;
    }
  }
  const std::vector<Evaluation> e = objective.evaluate_batch(points, threads);
  Stencil s;
  s.center = e[0];
  s.columns = columns;
  if (!s.center.ok) return s;
  const int m = static_cast<int>(s.center.residuals.size());
  s.jacobian.setZero(m, k);
  auto r = [&](const Evaluation& x) {
    return Eigen::Map<const Eigen::VectorXd>(x.residuals.data(), m);
  };
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const int j = columns[c];
    const Evaluation& a = e[1 + 2 * c];
    const Evaluation& b = e[2 + 2 * c];
    if (a.ok && b.ok) {
      s.jacobian.col(j) = (r(b) - r(a)) / (hi[j] - lo[j]);
    } else if (a.ok || b.ok) {
      // One side failed (e.g. diverged): a one-sided difference from the centre.
      const Evaluation& good = a.ok ? a : b;
      const double du = (a.ok ? lo[j] : hi[j]) - u[j];
      if (du == 0) return s;
      s.jacobian.col(j) = (r(good) - r(s.center)) / du;
    } else {
      return s;
    }
  }
  s.ok = true;
  return s;
}

}  // namespace

Stencil central_difference(Objective& objective, const std::vector<double>& u, double h,
                           int threads, const std::vector<int>& columns) {
  // An ensemble's difference is kept above its noise: a column whose change across the stencil
  // is within the centre's noise (2 sem) on every residual is measured again at twice the step,
  // up to twice (calibrate/problem/noise.cpp). Exact strengths never widen.
  Stencil s = difference_at(objective, u, h, threads, columns);
  for (int widen = 0; widen < 2 && s.ok && step_below_noise(s, 2 * h) && 2 * h <= 0.25; ++widen) {
    h *= 2;
    s = difference_at(objective, u, h, threads, columns);
  }
  return s;
}

Stencil central_difference(Objective& objective, const std::vector<double>& u, double h,
                           int threads) {
  std::vector<int> every(u.size());
  for (std::size_t j = 0; j < every.size(); ++j) every[j] = static_cast<int>(j);
  return central_difference(objective, u, h, threads, every);
}

}  // namespace cal
