#include "calibrate/solvers/scaling_method.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "calibrate/problem/report_text.h"

namespace cal {

namespace {

// The paper's relations (Ji et al. 2016, alpha = 1): Eqs. 12, 13, 14.
constexpr double kEq12Slope = 6.59, kEq12Intercept = 1.57;   // sigma_c / sigma_f vs mu_b
constexpr double kEq13Slope = 13.27, kEq13Intercept = 3.19;  // sigma_c / sigma_b vs mu_b
constexpr double kEq14 = 2.03;                               // sigma_f / sigma_b

// The equations the iteration solves, in log form: log(achieved / target).
enum class Eq { C, F, Ratio };

struct Setup {
  int i_sn = -1, i_t = -1;  // indices into the unit vector; -1 = fixed
  Param t = Param::MuB;     // the shape parameter t (MuB or Alpha) when i_t >= 0
  std::vector<Eq> eqs;
  double tc = kNaN, tf = kNaN, tr = kNaN;  // targets [MPa], [-]
};

Setup make_setup(const ParameterSpace& space, const Targets& targets, std::string* why) {
  Setup s;
  auto no = [&](const std::string& m) {
    if (why) *why = m;
    s.eqs.clear();
    return s;
  };
  for (const Param q : space.free_params()) {
    if (q == Param::SigmaN) {
      s.i_sn = space.free_index(q);
    } else if (q == Param::MuB || q == Param::Alpha) {
      if (s.i_t >= 0)
        return no(
            "the scaling method solves for one shape parameter; both alpha and mu_b are "
            "free (fix one: the constraint)");
      s.i_t = space.free_index(q);
      s.t = q;
    } else {
      return no("the scaling method needs alpha, not sigma_s_MPa, as the free shear parameter");
    }
  }
  // Eqs. 12-14 relate sigma_c and sigma_f alone: the method would drop a third target.
  if (targets.sigma_confined_MPa)
    return no(
        "the scaling method matches sigma_c and sigma_f only; a sigma_confined target needs "
        "an optimiser (e.g. method bobyqa)");
  if (const auto pair = strength_pair(targets)) {
    s.eqs = {Eq::C, Eq::F};
    s.tc = pair->sigma_c_MPa;
    s.tf = pair->sigma_f_MPa;
  } else if (targets.sigma_c_MPa) {
    s.eqs = {Eq::C};
    s.tc = *targets.sigma_c_MPa;
  } else if (targets.sigma_f_MPa) {
    s.eqs = {Eq::F};
    s.tf = *targets.sigma_f_MPa;
  } else if (targets.ratio) {
    s.eqs = {Eq::Ratio};
    s.tr = *targets.ratio;
  }
  if (targets.ratio) s.tr = *targets.ratio;
  const int k = (s.i_sn >= 0) + (s.i_t >= 0);
  if (k > static_cast<int>(s.eqs.size()))
    return no("the targets cannot fix " + std::to_string(k) +
              " free parameters (give sigma_c and sigma_f, or one of them and the ratio)");
  if (s.i_sn >= 0 && s.eqs == std::vector<Eq>{Eq::Ratio})
    return no("the ratio alone cannot fix sigma_n_MPa (docs/model.md 9): add a strength target");
  return s;
}

// Log residuals of an evaluation, one per equation.
Eigen::VectorXd log_residuals(const Setup& s, const Strengths& st) {
  Eigen::VectorXd g(s.eqs.size());
  for (size_t i = 0; i < s.eqs.size(); ++i) {
    switch (s.eqs[i]) {
      case Eq::C:
        g(i) = std::log(st.sigma_c_MPa / s.tc);
        break;
      case Eq::F:
        g(i) = std::log(st.sigma_f_MPa / s.tf);
        break;
      case Eq::Ratio:
        g(i) = std::log(st.sigma_c_MPa / st.sigma_f_MPa / s.tr);
        break;
    }
  }
  return g;
}

// d g / d log sigma_n: the scaling law (strengths proportional to sigma_n, the ratio not).
Eigen::VectorXd sn_column(const Setup& s) {
  Eigen::VectorXd j(s.eqs.size());
  for (size_t i = 0; i < s.eqs.size(); ++i) j(i) = s.eqs[i] == Eq::Ratio ? 0.0 : 1.0;
  return j;
}

// d g / d mu_b from Eqs. 12-14 at mu_b (the prior before any secant exists).
Eigen::VectorXd paper_mu_column(const Setup& s, double mu) {
  Eigen::VectorXd j(s.eqs.size());
  for (size_t i = 0; i < s.eqs.size(); ++i) {
    switch (s.eqs[i]) {
      case Eq::C:
        j(i) = kEq13Slope / (kEq13Slope * mu + kEq13Intercept);
        break;
      case Eq::F:
        j(i) = 0.0;
        break;  // Eq. 14: sigma_f independent of mu_b
      case Eq::Ratio:
        j(i) = kEq12Slope / (kEq12Slope * mu + kEq12Intercept);
        break;
    }
  }
  return j;
}

// d g / dt from a response table's slopes of log sigma_c and log sigma_f.
Eigen::VectorXd table_column(const Setup& s, const std::array<double, 2>& slopes) {
  Eigen::VectorXd j(s.eqs.size());
  for (size_t i = 0; i < s.eqs.size(); ++i) {
    switch (s.eqs[i]) {
      case Eq::C:
        j(i) = slopes[0];
        break;
      case Eq::F:
        j(i) = slopes[1];
        break;
      case Eq::Ratio:
        j(i) = slopes[0] - slopes[1];
        break;
    }
  }
  return j;
}

// The residual that sigma_n cannot remove: the log ratio error (or the one equation when
// sigma_n is fixed). Its sign change brackets the root in t.
double shape_residual(const Setup& s, const Eigen::VectorXd& g) {
  if (s.eqs.size() == 2) return g(0) - g(1);
  return g(0);
}

struct Iterate {
  Evaluation e;
  double log_sn = kNaN, t = kNaN;  // physical
  double ut = kNaN;                // unit coordinate of t
  Eigen::VectorXd g;
};

// The largest |shape residual| (log) from which sigma_n^b can still bring every target within
// tol: with two strength equations a log ratio error R splits into errors R w_f / (w_c + w_f)
// and R w_c / (w_c + w_f), whose weighted sizes are both R w_c w_f / (w_c + w_f); a ratio
// target must itself be within tol. Conservative on the log scale (-log(1 - tol) > tol).
double shape_limit(const Setup& s, const Targets& t, double tol) {
  const double edge = -std::log1p(-tol);
  if (s.eqs.size() == 2) {
    double limit = edge * (1 / t.w_c + 1 / t.w_f);
    if (t.ratio && t.sigma_c_MPa && t.sigma_f_MPa) limit = std::min(limit, edge / t.w_ratio);
    return limit;
  }
  switch (s.eqs.front()) {
    case Eq::C:
      return edge / t.w_c;
    case Eq::F:
      return edge / t.w_f;
    case Eq::Ratio:
      return edge / t.w_ratio;
  }
  return edge;
}

// The shape quantity (the ratio with two equations, else the one target) of an iterate.
double shape_value(const Setup& s, const Strengths& st) {
  if (s.eqs.size() == 2) return st.sigma_c_MPa / st.sigma_f_MPa;
  switch (s.eqs.front()) {
    case Eq::C:
      return st.sigma_c_MPa;
    case Eq::F:
      return st.sigma_f_MPa;
    case Eq::Ratio:
      return st.sigma_c_MPa / st.sigma_f_MPa;
  }
  return kNaN;
}

ShapeStep make_step(const Setup& s, const Iterate& a, const Iterate& b) {
  // below = the end whose shape residual is negative.
  const bool a_below = shape_residual(s, a.g) < 0;
  const Iterate& lo = a_below ? a : b;
  const Iterate& hi = a_below ? b : a;
  ShapeStep st;
  st.parameter = s.t;
  st.below_t = lo.t, st.above_t = hi.t;
  st.below_value = shape_value(s, lo.e.strengths), st.above_value = shape_value(s, hi.e.strengths);
  st.below_sigma_n = lo.e.point.sigma_n_MPa, st.above_sigma_n = hi.e.point.sigma_n_MPa;
  if (s.eqs.size() == 2) {
    st.quantity = ShapeQuantity::Ratio, st.target = s.tc / s.tf;
  } else {
    switch (s.eqs.front()) {
      case Eq::C:
        st.quantity = ShapeQuantity::SigmaC, st.target = s.tc;
        break;
      case Eq::F:
        st.quantity = ShapeQuantity::SigmaF, st.target = s.tf;
        break;
      case Eq::Ratio:
        st.quantity = ShapeQuantity::Ratio, st.target = s.tr;
        break;
    }
  }
  return st;
}

std::string step_reason(const ParameterSpace& space, const Setup& s, const Targets& t,
                        const ShapeStep& st, double limit, double bracket_min_width,
                        const std::optional<Evaluation>& best, double tol) {
  std::string fixed;
  for (const ParamSpec& p : space.specs())
    if (p.fixed && (p.param == Param::Alpha || p.param == Param::MuB))
      fixed = " with " + to_string(p.param) + " = " + formatted(p.value);
  const std::string t_name = to_string(s.t);
  const bool ratio = st.quantity == ShapeQuantity::Ratio;
  const std::string q = ratio ? "the ratio sigma_c / sigma_f" : to_string(st.quantity);
  const std::string unit = ratio ? "" : " MPa";
  std::string r =
      "not reached: " + q + " jumps across its target " + formatted(st.target) + unit +
      " between " + t_name + " = " + formatted(st.below_t, "%.6g") + " (" +
      formatted(st.below_value) + unit + ", sigma_n^b " + formatted(st.below_sigma_n) +
      " MPa) and " + t_name + " = " + formatted(st.above_t, "%.6g") + " (" +
      formatted(st.above_value) + unit + ", sigma_n^b " + formatted(st.above_sigma_n) + " MPa)" +
      fixed + ", a step of the lattice's failure cascade (the bracket is narrower than " +
      formatted(100 * bracket_min_width, "%.3g") + " % of the " + t_name +
      " range); neither side comes within " + formatted(100 * (std::exp(limit) - 1), "%.3g") +
      " % of the target, as " +
      (s.eqs.size() == 2 ? "both strengths within " + formatted(100 * tol, "%.3g") + " % would need"
                         : "the tolerance needs");
  if (best && best->ok) {
    const Strengths& b = best->strengths;
    r += "; the nearest point found (sigma_n^b " + formatted(best->point.sigma_n_MPa) + " MPa, " +
         t_name + " " + formatted(value_of(best->point, s.t)) + ") has";
    std::string sep = " ";
    if (t.sigma_c_MPa)
      r += sep + "sigma_c " + formatted(100 * (b.sigma_c_MPa / *t.sigma_c_MPa - 1), "%+.2f") + " %",
          sep = ", ";
    if (t.sigma_f_MPa)
      r += sep + "sigma_f " + formatted(100 * (b.sigma_f_MPa / *t.sigma_f_MPa - 1), "%+.2f") + " %",
          sep = ", ";
    if (t.ratio)
      r += sep + "ratio " +
           formatted(100 * (b.sigma_c_MPa / b.sigma_f_MPa / *t.ratio - 1), "%+.2f") + " %";
  }
  r += ". Smooth the step with --replicas 0.75,0.8,0.85, try another constraint, or loosen "
       "--tolerance";
  return r;
}

}  // namespace

std::string to_string(ShapeQuantity q) {
  return std::string(kShapeQuantityNames.at(static_cast<std::size_t>(q)));
}

std::optional<StrengthPair> strength_pair(const Targets& t) {
  if (t.sigma_c_MPa && t.sigma_f_MPa) return StrengthPair{*t.sigma_c_MPa, *t.sigma_f_MPa};
  if (t.sigma_c_MPa && t.ratio) return StrengthPair{*t.sigma_c_MPa, *t.sigma_c_MPa / *t.ratio};
  if (t.sigma_f_MPa && t.ratio) return StrengthPair{*t.ratio * *t.sigma_f_MPa, *t.sigma_f_MPa};
  return std::nullopt;
}

Point paper_first_guess(const ParameterSpace& space, const Targets& targets) {
  Point p = space.resolve(space.initial_unit());
  const int i_mu = space.free_index(Param::MuB), i_sn = space.free_index(Param::SigmaN);
  const auto pair = strength_pair(targets);
  const std::optional<double> ratio =
      pair ? std::optional<double>(pair->sigma_c_MPa / pair->sigma_f_MPa) : targets.ratio;
  std::vector<double> u = space.initial_unit();
  if (i_mu >= 0 && ratio) {
    // Eq. 12 inverted.
    u[i_mu] = space.to_unit(i_mu, std::max(0.0, (*ratio - kEq12Intercept) / kEq12Slope));
    p = space.resolve(u);
  }
  if (i_sn >= 0) {
    // Eq. 13 from sigma_c and Eq. 14 from sigma_f; with both, their geometric mean (they agree
    // when the target ratio follows Eq. 12 inside the bounds).
    std::vector<double> est;
    const std::optional<double> tc = pair ? pair->sigma_c_MPa : targets.sigma_c_MPa;
    const std::optional<double> tf = pair ? pair->sigma_f_MPa : targets.sigma_f_MPa;
    if (tc) est.push_back(*tc / (kEq13Slope * p.mu_b + kEq13Intercept));
    if (tf) est.push_back(*tf / kEq14);
    if (!est.empty()) {
      double logsum = 0;
      for (double v : est) logsum += std::log(v);
      u[i_sn] = space.to_unit(i_sn, std::exp(logsum / est.size()));
      p = space.resolve(u);
    }
  }
  return p;
}

bool scaling_applicable(const ParameterSpace& space, const Targets& targets, std::string* why) {
  std::string w;
  const Setup s = make_setup(space, targets, &w);
  if (s.eqs.empty()) {
    if (why) *why = w.empty() ? "no target the scaling method can use" : w;
    return false;
  }
  return true;
}

namespace {

// An ensemble's mean: some residual carries a standard error.
bool noisy(const Evaluation& e) {
  return std::any_of(e.noise.begin(), e.noise.end(), [](double n) { return n > 0; });
}

// The scaling iteration's state: the iterates so far, the centre of the next step, and where to
// go next. Each iteration evaluates the next point and proposes the one after it.
class ScalingSolver {
 public:
  ScalingSolver(Objective& objective, const ScalingOptions& options,
                const ScalingProgress& progress)
      : objective_(objective),
        options_(options),
        progress_(progress),
        space_(objective.space()),
        tol_(options.rel_tolerance) {
    std::string why;
    s_ = make_setup(space_, objective.targets(), &why);
    if (s_.eqs.empty()) throw std::invalid_argument("method scaling: " + why);
    runs0_ = objective.runs();
    objective.set_budget(objective.visited() + options.max_evaluations);
    const Point guess = options.first_guess   ? *options.first_guess
                        : options.paper_guess ? paper_first_guess(space_, objective.targets())
                                              : space_.resolve(space_.initial_unit());
    res_.first_guess = guess;
    // Bounds of the iteration's variables.
    if (s_.i_sn >= 0)
      lsn_lo_ = std::log(space_.free_spec(s_.i_sn).lower),
      lsn_hi_ = std::log(space_.free_spec(s_.i_sn).upper);
    if (s_.i_t >= 0) t_lo_ = space_.free_spec(s_.i_t).lower, t_hi_ = space_.free_spec(s_.i_t).upper;
    next_lsn_ = std::log(guess.sigma_n_MPa);
    next_t_ = s_.i_t >= 0 ? value_of(guess, s_.t) : kNaN;
    note_ = options.first_guess   ? "first guess: the response table"
            : options.paper_guess ? "first guess: Eqs. 12-14"
                                  : "first guess: initial";
  }

  // One iteration; the result when it ends the solve.
  std::optional<ScalingResult> iterate(int iter);

  ScalingResult finish(Verdict stop, const std::string& reason) {
    res_.stop_reason = stop;
    if (!reason.empty()) res_.reason = reason;
    res_.best = objective_.best();
    res_.converged = res_.best && within_tolerance(*res_.best, tol_);
    if (res_.converged) res_.stop_reason = Verdict::Converged;
    res_.runs = objective_.runs() - runs0_;
    return res_;
  }
  const std::string& reason() const { return res_.reason; }

 private:
  struct Slope {
    Eigen::VectorXd jt;  // d(log residuals)/dt
    bool known = false;
  };

  std::vector<double> unit_of(double log_sn, double t) const;
  Iterate make_iterate(const Evaluation& e) const;
  std::optional<ScalingResult> retreat(const Evaluation& e);
  void accept(const Evaluation& e);
  Slope slope_in_t();
  void newton_step(const Slope& sl, double& dlsn, double& dt);
  std::optional<ScalingResult> shape_step(const Slope& sl, double& dlsn, double& dt, double& t_new,
                                          bool& clamped);
  std::optional<ScalingResult> advance(double dlsn, double t_new, bool clamped);
  std::optional<Eigen::VectorXd> reached_box() const;
  double boxed_sn_step(const Eigen::VectorXd& predicted, double dlsn) const;
  std::string out_of_reach_reason() const;

  Objective& objective_;
  const ScalingOptions& options_;
  const ScalingProgress& progress_;
  const ParameterSpace& space_;
  const double tol_;
  Setup s_;
  ScalingResult res_;
  int runs0_ = 0;
  double lsn_lo_ = 0, lsn_hi_ = 0, t_lo_ = 0, t_hi_ = 0;
  std::vector<Iterate> done_;     // ok iterates of this solve, in order
  std::vector<double> tried_ut_;  // unit coordinate of t of every point asked for, failed or not
  Iterate center_;
  int consecutive_failures_ = 0, stuck_ = 0;
  double next_lsn_ = 0, next_t_ = kNaN;
  std::string note_;
};

std::vector<double> ScalingSolver::unit_of(double log_sn, double t) const {
  std::vector<double> u(space_.dim());
  if (s_.i_sn >= 0) u[s_.i_sn] = space_.to_unit(s_.i_sn, std::exp(log_sn));
  if (s_.i_t >= 0) u[s_.i_t] = space_.to_unit(s_.i_t, t);
  return u;
}

Iterate ScalingSolver::make_iterate(const Evaluation& e) const {
  Iterate it;
  it.e = e;
  it.log_sn = std::log(e.point.sigma_n_MPa);
  if (s_.i_t >= 0) {
    it.t = value_of(e.point, s_.t);
    it.ut = space_.to_unit(s_.i_t, it.t);
  }
  if (e.ok) it.g = log_residuals(s_, e.strengths);
  return it;
}

std::optional<ScalingResult> ScalingSolver::iterate(int iter) {
  const std::vector<double> u = unit_of(next_lsn_, next_t_);
  const int known = objective_.visited();
  const bool cached = objective_.lookup(u).has_value();
  const Evaluation e = objective_.evaluate(u);
  if (s_.i_t >= 0) tried_ut_.push_back(space_.to_unit(s_.i_t, value_of(e.point, s_.t)));
  if (progress_) progress_(e, note_);
  if (cached && objective_.visited() == known && iter > 0 && !done_.empty() &&
      e.point == done_.back().e.point)
    return finish(Verdict::Stalled, "the iteration proposed the same point twice (noise floor)");
  if (e.ok && within_tolerance(e, tol_)) return finish(Verdict::Converged, "");
  if (!e.ok) return retreat(e);
  consecutive_failures_ = 0;
  accept(e);
  const Slope sl = slope_in_t();
  double dlsn = 0, dt = 0;
  newton_step(sl, dlsn, dt);
  bool clamped = false;
  double t_new = center_.t;
  if (s_.i_t >= 0)
    if (auto r = shape_step(sl, dlsn, dt, t_new, clamped)) return r;
  if (s_.i_sn >= 0) dlsn = std::clamp(dlsn, -std::log(4.0), std::log(4.0));
  return advance(dlsn, t_new, clamped);
}

// A failed run: step back halfway towards the last good point.
std::optional<ScalingResult> ScalingSolver::retreat(const Evaluation& e) {
  if (++consecutive_failures_ > 3 || done_.empty())
    return finish(Verdict::Failed, "forward runs failed near the iterate: " + e.strengths.message);
  next_lsn_ = 0.5 * (next_lsn_ + center_.log_sn);
  if (s_.i_t >= 0) next_t_ = 0.5 * (next_t_ + center_.t);
  note_ = "retreat after a failed run";
  return std::nullopt;
}

// Newton from the latest point, unless it is far worse than the best one.
void ScalingSolver::accept(const Evaluation& e) {
  Iterate cur = make_iterate(e);
  done_.push_back(cur);
  center_ = cur;
  // Far worse in what sigma_n cannot mend: with sigma_n free the scaling law removes any common
  // error of the strengths in one step, so on ensembles only the shape residual tells points
  // apart (a noisy sigma_c makes the cost a poor judge). Exact evaluations (lattices) keep the
  // cost, whose paths docs/validation.md 17 records.
  const bool by_shape = s_.i_sn >= 0 && s_.i_t >= 0 && s_.eqs.size() == 2 && noisy(e);
  auto badness = [&](const Iterate& d) {
    return by_shape ? shape_residual(s_, d.g) * shape_residual(s_, d.g) : d.e.cost;
  };
  for (const Iterate& d : done_)
    if (badness(d) < 0.25 * badness(center_)) center_ = d;
}

// The t column of the Jacobian in (log sn, t).
ScalingSolver::Slope ScalingSolver::slope_in_t() {
  const int m = static_cast<int>(s_.eqs.size());
  Slope sl{Eigen::VectorXd::Zero(m), false};
  if (s_.i_t < 0) return sl;
  // Secant from the centre and the most recent point at least secant_min_step away in t
  // (the most recent carries the newest information: a centre kept from earlier must
  // not reuse the slope that proposed the last point, or it proposes it again).
  const Iterate* partner = nullptr;
  for (auto d = done_.rbegin(); d != done_.rend() && !partner; ++d)
    if (std::abs(d->ut - center_.ut) >= options_.secant_min_step) partner = &*d;
  if (partner) {
    const Eigen::VectorXd dg = center_.g - partner->g;
    const double dlsn = center_.log_sn - partner->log_sn;
    const Eigen::VectorXd scaled =
        s_.i_sn >= 0 ? Eigen::VectorXd(sn_column(s_) * dlsn) : Eigen::VectorXd::Zero(m);
    sl.jt = (dg - scaled) / (center_.t - partner->t);
    sl.known = true;
    note_ = "secant";
  } else if (options_.prior_log_slopes) {
    sl.jt = table_column(s_, options_.prior_log_slopes(center_.t));
    sl.known = true;
    note_ = "slope given at the start";
  } else if (s_.t == Param::MuB) {
    sl.jt = paper_mu_column(s_, center_.t);
    sl.known = true;
    note_ = "slope from Eqs. 12-13";
  }
  return sl;
}

// The step: least squares on J [dlsn, dt] = -g0, J the scaling law column and the t column;
// without a slope in t yet (alpha), a probe step inward.
void ScalingSolver::newton_step(const Slope& sl, double& dlsn, double& dt) {
  const int m = static_cast<int>(s_.eqs.size());
  std::vector<int> cols;  // which variables take part
  Eigen::MatrixXd J(m, 0);
  if (s_.i_sn >= 0) {
    J.conservativeResize(m, J.cols() + 1);
    J.col(J.cols() - 1) = sn_column(s_);
    cols.push_back(0);
  }
  if (s_.i_t >= 0 && sl.known) {
    J.conservativeResize(m, J.cols() + 1);
    J.col(J.cols() - 1) = sl.jt;
    cols.push_back(1);
  }
  if (J.cols() > 0) {
    const Eigen::VectorXd d =
        J.jacobiSvd(Eigen::ComputeThinU | Eigen::ComputeThinV).solve(-center_.g);
    for (size_t c = 0; c < cols.size(); ++c) (cols[c] == 0 ? dlsn : dt) = d(c);
  }
  if (s_.i_t >= 0 && !sl.known) {
    // No slope in t yet (alpha): a probe step inward, sigma_n balanced meanwhile.
    const double ut =
        center_.ut + (center_.ut + options_.probe_step <= 1 ? 1 : -1) * options_.probe_step;
    dt = space_.to_physical(s_.i_t, ut) - center_.t;
    note_ = "probe step in " + to_string(s_.t);
  }
}

// The step in t: at most half the box, inside a bracket of the shape residual when there is
// one (false position), and sigma_n for the step actually taken. Ends the solve on a collapsed
// bracket whose ends both miss (a step of the cascade, not a root).
std::optional<ScalingResult> ScalingSolver::shape_step(const Slope& sl, double& dlsn, double& dt,
                                                       double& t_new, bool& clamped) {
  // At most half the box in one step: the secant is local.
  const double span = t_hi_ - t_lo_;
  dt = std::clamp(dt, -0.5 * span, 0.5 * span);
  t_new = center_.t + dt;
  if (t_new < t_lo_ || t_new > t_hi_) clamped = true;
  t_new = std::clamp(t_new, t_lo_, t_hi_);
  // Bracket on the shape residual: the closest pair of opposite signs.
  const Iterate *a = nullptr, *b = nullptr;
  for (const Iterate& p : done_)
    for (const Iterate& q : done_) {
      const double sp = shape_residual(s_, p.g), sq = shape_residual(s_, q.g);
      if (!(sp < 0 && sq > 0)) continue;
      if (!a || std::abs(p.t - q.t) < std::abs(a->t - b->t)) a = &p, b = &q;
    }
  if (a && b) {
    // A collapsed bracket whose ends both miss: a step of the cascade, not a root.
    if (std::abs(a->ut - b->ut) < options_.bracket_min_width) {
      const double sa = shape_residual(s_, a->g), sb = shape_residual(s_, b->g);
      const double limit = shape_limit(s_, objective_.targets(), tol_);
      if (std::min(std::abs(sa), std::abs(sb)) > limit) {
        res_.reachable = false;
        res_.step = make_step(s_, *a, *b);
        return finish(Verdict::Discontinuous,
                      step_reason(space_, s_, objective_.targets(), *res_.step, limit,
                                  options_.bracket_min_width, objective_.best(), tol_));
      }
    }
    const double lo = std::min(a->t, b->t), hi = std::max(a->t, b->t);
    if (!(t_new > lo && t_new < hi)) {
      const double sa = shape_residual(s_, a->g), sb = shape_residual(s_, b->g);
      t_new = a->t - sa * (b->t - a->t) / (sb - sa);  // false position
      if (!(t_new > lo && t_new < hi)) t_new = 0.5 * (lo + hi);
      note_ = "false position in the bracket [" + formatted(lo) + ", " + formatted(hi) + "]";
    }
    clamped = false;
  }
  // A ratio error that sigma_n can split into errors the stop rule accepts: sigma_n alone (the
  // scaling law is exact); a step in t would chase the ratio's noise.
  if (const auto box = reached_box(); box && s_.i_sn >= 0) {
    if (std::abs(shape_residual(s_, center_.g)) < (*box)(0) + (*box)(1)) {
      t_new = center_.t;
      clamped = false;  // staying put is not a bound's verdict
      note_ = "sigma_n^b alone (the ratio is within the noise)";
    }
  }
  dt = t_new - center_.t;
  // sigma_n for the step actually taken: least squares with dt fixed.
  if (s_.i_sn >= 0) {
    const Eigen::VectorXd js = sn_column(s_);
    const Eigen::VectorXd rhs = sl.known ? Eigen::VectorXd(center_.g + sl.jt * dt) : center_.g;
    dlsn = boxed_sn_step(rhs, -js.dot(rhs) / js.squaredNorm());
  }
  return std::nullopt;
}

// The log residuals' half-widths that the stop rule accepts at the centre, max(tol, 2 sem) of
// each strength (calibrate/problem/noise.cpp), shrunk by a margin for the next point's own
// noise; nullopt for exact evaluations (lattices: the least-squares balance is then the box's
// centre already) and for targets other than sigma_c and sigma_f.
std::optional<Eigen::VectorXd> ScalingSolver::reached_box() const {
  const Targets& t = objective_.targets();
  const std::vector<double>& noise = center_.e.noise;
  if (s_.eqs != std::vector<Eq>{Eq::C, Eq::F} || t.ratio || noise.size() != 2) return std::nullopt;
  if (!(noise[0] > tol_ || noise[1] > tol_)) return std::nullopt;
  constexpr double kMargin = 0.75;
  const std::array<double, 2> w{t.w_c, t.w_f};
  Eigen::VectorXd b(2);
  for (int i = 0; i < 2; ++i) b(i) = std::log1p(kMargin * std::max(tol_, noise[i]) / w[i]);
  return b;
}

// sigma_n from the predicted log residuals: the least-squares balance splits the errors
// evenly, but with a noisy sigma_c (2 sem 5-8 % of a random prism's mean at 4 seeds) and an
// exact sigma_f the stop rule gives sigma_c far more room: the centre of the interval of log
// sigma_n steps that puts every predicted residual inside its box, when there is one.
double ScalingSolver::boxed_sn_step(const Eigen::VectorXd& predicted, double dlsn) const {
  const auto box = reached_box();
  if (!box) return dlsn;
  const double lo = std::max(-predicted(0) - (*box)(0), -predicted(1) - (*box)(1));
  const double hi = std::min(-predicted(0) + (*box)(0), -predicted(1) + (*box)(1));
  return lo <= hi ? 0.5 * (lo + hi) : dlsn;
}

std::string ScalingSolver::out_of_reach_reason() const {
  const double sh = shape_residual(s_, center_.g);
  const double ratio = center_.e.strengths.sigma_c_MPa / center_.e.strengths.sigma_f_MPa;
  const double target_ratio = s_.eqs.size() == 2 ? s_.tc / s_.tf : s_.tr;
  return "the target " + std::string(s_.eqs.size() == 2 ? "ratio sigma_c / sigma_f = " : "") +
         formatted(target_ratio) + " is out of reach: at " + to_string(s_.t) + " = " +
         formatted(center_.t) + " (its " + (center_.t >= t_hi_ ? "upper" : "lower") +
         " bound) the model gives " + formatted(ratio) + ", still " + (sh < 0 ? "below" : "above") +
         " the target; the nearest reachable point has " + to_string(s_.t) + " at that bound";
}

// The next point; at a bound of t, the other end of the range first, then the verdict that the
// ratio is beyond reach.
std::optional<ScalingResult> ScalingSolver::advance(double dlsn, double t_new, bool clamped) {
  // A ratio beyond reach: t sits at a bound and the step still points outside. The ratio
  // need not be monotone in t (with mu_b = 0 it dips near alpha = 1 and then rises), so
  // the other end of the range is tried before the verdict.
  const bool at_bound =
      s_.i_t >= 0 && clamped && std::abs(t_new - center_.t) < 1e-12 * (1 + std::abs(t_new));
  // (Tried counts failed runs too: a failed end is not tried again.)
  const double other_ut = center_.ut > 0.5 ? 0.0 : 1.0;
  const bool other_end_known = std::any_of(tried_ut_.begin(), tried_ut_.end(),
                                           [&](double u) { return std::abs(u - other_ut) < 1e-9; });
  if (at_bound && !other_end_known) {
    t_new = space_.to_physical(s_.i_t, other_ut);
    if (s_.i_sn >= 0) {
      const Eigen::VectorXd js = sn_column(s_);
      dlsn = std::clamp(-js.dot(center_.g) / js.squaredNorm(), -std::log(4.0), std::log(4.0));
    }
    next_lsn_ = s_.i_sn >= 0 ? std::clamp(center_.log_sn + dlsn, lsn_lo_, lsn_hi_) : center_.log_sn;
    next_t_ = t_new;
    note_ = "the other end of the " + to_string(s_.t) + " range (no bracket at this one)";
    return std::nullopt;
  }
  if (at_bound) {
    ++stuck_;
    res_.reachable = false;
    res_.reason = out_of_reach_reason();
    if (std::abs(dlsn) < 0.25 * tol_ || stuck_ >= 3) return finish(Verdict::Unreachable, "");
  } else {
    stuck_ = 0;
    res_.reachable = true;
    res_.reason.clear();
  }
  next_lsn_ = s_.i_sn >= 0 ? std::clamp(center_.log_sn + dlsn, lsn_lo_, lsn_hi_) : center_.log_sn;
  next_t_ = t_new;
  if (!(s_.i_t >= 0) && std::abs(dlsn) < 1e-12)
    return finish(Verdict::Stalled, "no step left (the remaining residual is not reducible)");
  return std::nullopt;
}

}  // namespace

ScalingResult scaling_solve(Objective& objective, const ScalingOptions& options,
                            const ScalingProgress& progress) {
  ScalingSolver z(objective, options, progress);
  try {
    for (int iter = 0; iter < 4 * options.max_evaluations + 8; ++iter)
      if (auto r = z.iterate(iter)) return *r;
    return z.finish(Verdict::Stalled, "iteration limit");
  } catch (const BudgetExhausted&) {
    return z.finish(Verdict::MaxEvaluations, z.reason());
  }
}

}  // namespace cal
