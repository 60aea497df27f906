#include "calibrate/solvers/posterior.h"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace cal {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDefensive = 0.2;  // share of uniform draws in the importance proposal
constexpr int kRounds = 3;          // adaptation rounds after the uniform one

// Weighted mean and covariance of rows x (N x k) under normalised weights w.
void moments(const std::vector<std::vector<double>>& x, const std::vector<double>& w,
             Eigen::VectorXd& mean, Eigen::MatrixXd& cov) {
  const int k = x.empty() ? 0 : static_cast<int>(x[0].size());
  mean = Eigen::VectorXd::Zero(k);
  cov = Eigen::MatrixXd::Zero(k, k);
  for (size_t n = 0; n < x.size(); ++n)
    for (int i = 0; i < k; ++i) mean(i) += w[n] * x[n][i];
  for (size_t n = 0; n < x.size(); ++n)
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < k; ++j) cov(i, j) += w[n] * (x[n][i] - mean(i)) * (x[n][j] - mean(j));
}

// Normalised weights from log weights (-inf: zero).
std::vector<double> normalise(const std::vector<double>& logw) {
  double top = -kInf;
  for (double l : logw) top = std::max(top, l);
  std::vector<double> w(logw.size(), 0.0);
  if (!std::isfinite(top)) return w;
  double sum = 0;
  for (size_t n = 0; n < logw.size(); ++n) sum += w[n] = std::exp(logw[n] - top);
  for (double& v : w) v /= sum;
  return w;
}

double log_likelihood(const Surrogate& s, const Targets& t, const TargetScatter& scatter,
                      const ModelScatter& model, const std::vector<double>& u) {
  const Surrogate::Outputs y = s.predict(u);
  const std::vector<double> sd = likelihood_sd(t, scatter, model, s.variance(u));
  double ll = 0;
  int i = 0;
  auto add = [&](double r) {
    ll -= 0.5 * (r / sd[i]) * (r / sd[i]) + std::log(sd[i]);
    ++i;
  };
  if (t.sigma_c_MPa) add(y(0) - std::log(*t.sigma_c_MPa));
  if (t.sigma_f_MPa) add(y(1) - std::log(*t.sigma_f_MPa));
  if (t.ratio) add(y(0) - y(1) - std::log(*t.ratio));
  if (t.sigma_confined_MPa) add(y(2) - std::log(*t.sigma_confined_MPa));
  return ll;
}

// Latin hypercube of n points in the box [lo, hi] (per coordinate).
std::vector<std::vector<double>> latin_hypercube(int n, const std::vector<double>& lo,
                                                 const std::vector<double>& hi,
                                                 std::mt19937_64& rng) {
  const size_t k = lo.size();
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<std::vector<double>> pts(n, std::vector<double>(k));
  for (size_t i = 0; i < k; ++i) {
    std::vector<int> perm(n);
    std::iota(perm.begin(), perm.end(), 0);
    std::shuffle(perm.begin(), perm.end(), rng);
    for (int m = 0; m < n; ++m) pts[m][i] = lo[i] + (hi[i] - lo[i]) * (perm[m] + uni(rng)) / n;
  }
  return pts;
}

}  // namespace

ModelScatter no_model_scatter(const Evaluation&) {
  return {};
}

void PosteriorOptions::validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("posterior: " + what); };
  for (double s : {scatter.sigma_c, scatter.sigma_f, scatter.ratio, scatter.sigma_confined})
    if (!(s > 0 && std::isfinite(s))) fail("target scatter must be finite and > 0");
  if (!(model_scatter >= 0 && std::isfinite(model_scatter)))
    fail("model_scatter must be finite and >= 0");
  if (!(design_width > 0 && design_width <= 1)) fail("design_width must be in (0, 1]");
  if (design_points < 1 || samples < 1) fail("design_points and samples must be >= 1");
  if (iterations < 0 || batch < 0 || predictive < 0)
    fail("iterations, batch and predictive must be >= 0");
  if (!(mean_shift > 0)) fail("mean_shift must be > 0");
}

// ---------------------------------------------------------------------------------------------
// Surrogate

Eigen::VectorXd Surrogate::basis(const std::vector<double>& u) {
  const int k = static_cast<int>(u.size());
  Eigen::VectorXd b(terms(k));
  int n = 0;
  b(n++) = 1;
  for (int i = 0; i < k; ++i) b(n++) = u[i];
  for (int i = 0; i < k; ++i)
    for (int j = i; j < k; ++j) b(n++) = u[i] * u[j];
  return b;
}

namespace {

constexpr double kLengths[] = {0.03, 0.06, 0.12, 0.25, 0.5};  // unit box
constexpr double kNoises[] = {1e-3, 3e-3, 0.01, 0.03};        // log strength

double squared_exponential(const Eigen::MatrixXd& x, int a, const std::vector<double>& u,
                           double length) {
  double d2 = 0;
  for (int i = 0; i < x.cols(); ++i) d2 += (x(a, i) - u[i]) * (x(a, i) - u[i]);
  return std::exp(-0.5 * d2 / (length * length));
}

}  // namespace

Surrogate::Surrogate(const std::vector<Evaluation>& data, int k) {
  const int p = terms(k);
  std::vector<const Evaluation*> ok;
  for (const Evaluation& e : data)
    if (e.ok) ok.push_back(&e);
  const int n = static_cast<int>(ok.size());
  if (n < p)
    throw std::runtime_error("surrogate: " + std::to_string(n) +
                             " successful forward points, a quadratic in " + std::to_string(k) +
                             " parameters needs " + std::to_string(p));
  Eigen::MatrixXd X(n, p), Y(n, kOutputs);
  x_.resize(n, k);
  // A strength the targets do not need was not run (NaN): its output stays 0.
  auto log_or_0 = [](double v) { return std::isfinite(v) && v > 0 ? std::log(v) : 0.0; };
  for (int r = 0; r < n; ++r) {
    X.row(r) = basis(ok[r]->unit).transpose();
    for (int i = 0; i < k; ++i) x_(r, i) = ok[r]->unit[i];
    Y(r, 0) = log_or_0(ok[r]->strengths.sigma_c_MPa);
    Y(r, 1) = log_or_0(ok[r]->strengths.sigma_f_MPa);
    Y(r, 2) = log_or_0(ok[r]->strengths.sigma_confined_MPa);
  }
  coef_ = X.colPivHouseholderQr().solve(Y);
  const Eigen::MatrixXd res = Y - X * coef_;
  alpha_ = Eigen::MatrixXd::Zero(n, kOutputs);
  chol_.assign(kOutputs, Eigen::MatrixXd::Identity(n, n));
  for (int o = 0; o < kOutputs; ++o) fit_process(res, o, p);
}

// The Gaussian process of output o on the quadratic's residuals: length and noise chosen on a
// grid by marginal likelihood. The confined output of a problem without the confined prism (all
// zeros) keeps no process: its grid search would cost as much as the others' for nothing. (The
// two others are fitted whatever they hold, as they always were.)
void Surrogate::fit_process(const Eigen::MatrixXd& res, int o, int p) {
  constexpr int kConfined = 2;
  const int n = static_cast<int>(res.rows());
  rms_(o) = std::sqrt(res.col(o).squaredNorm() / std::max(n - p, 1));
  signal_(o) = std::max(rms_(o), 1e-6);
  if (o == kConfined && res.col(o).isZero(0)) return;
  double best = kInf;
  for (double length : kLengths)
    for (double noise : kNoises) {
      Eigen::MatrixXd K(n, n);
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
          double d2 = (x_.row(a) - x_.row(b)).squaredNorm();
          K(a, b) = signal_(o) * signal_(o) * std::exp(-0.5 * d2 / (length * length)) +
                    (a == b ? noise * noise : 0.0);
        }
      const Eigen::LLT<Eigen::MatrixXd> llt(K);
      if (llt.info() != Eigen::Success) continue;
      const Eigen::VectorXd al = llt.solve(res.col(o));
      const Eigen::MatrixXd L = llt.matrixL();
      const double nll = 0.5 * res.col(o).dot(al) + L.diagonal().array().log().sum();
      if (nll < best) {
        best = nll;
        length_(o) = length;
        noise_(o) = noise;
        alpha_.col(o) = al;
        chol_[o] = L;
      }
    }
}

Eigen::VectorXd Surrogate::kernel_row(const std::vector<double>& u, int o) const {
  Eigen::VectorXd kr(x_.rows());
  for (int a = 0; a < x_.rows(); ++a)
    kr(a) = signal_(o) * signal_(o) * squared_exponential(x_, a, u, length_(o));
  return kr;
}

Surrogate::Outputs Surrogate::predict(const std::vector<double>& u) const {
  Outputs y = coef_.transpose() * basis(u);
  for (int o = 0; o < kOutputs; ++o) y(o) += kernel_row(u, o).dot(alpha_.col(o));
  return y;
}

Surrogate::Outputs Surrogate::variance(const std::vector<double>& u) const {
  Outputs v;
  for (int o = 0; o < kOutputs; ++o) {
    const Eigen::VectorXd w = chol_[o].triangularView<Eigen::Lower>().solve(kernel_row(u, o));
    v(o) = std::max(signal_(o) * signal_(o) - w.squaredNorm(), 0.0) + noise_(o) * noise_(o);
  }
  return v;
}

// ---------------------------------------------------------------------------------------------
// Sampling

std::vector<double> likelihood_sd(const Targets& t, const TargetScatter& s, const ModelScatter& m,
                                  const Surrogate::Outputs& v) {
  std::vector<double> sd;
  auto q = [](double a, double b, double var) { return std::sqrt(a * a + b * b + var); };
  if (t.sigma_c_MPa) sd.push_back(q(s.sigma_c / t.w_c, m.sigma_c, v(0)));
  if (t.sigma_f_MPa) sd.push_back(q(s.sigma_f / t.w_f, m.sigma_f, v(1)));
  if (t.ratio) sd.push_back(q(s.ratio / t.w_ratio, std::hypot(m.sigma_c, m.sigma_f), v(0) + v(1)));
  if (t.sigma_confined_MPa)
    sd.push_back(q(s.sigma_confined / t.w_confined, m.sigma_confined, v(2)));
  return sd;
}

double weighted_quantile(std::vector<double> values, std::vector<double> weights, double q) {
  std::vector<size_t> order(values.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return values[a] < values[b]; });
  double total = std::accumulate(weights.begin(), weights.end(), 0.0), cum = 0;
  for (size_t i : order) {
    cum += weights[i];
    if (cum >= q * total) return values[i];
  }
  return order.empty() ? kNaN : values[order.back()];
}

PosteriorSamples sample_surrogate(const Surrogate& s, const ParameterSpace& space, const Targets& t,
                                  const TargetScatter& scatter, const ModelScatter& model,
                                  int samples, std::mt19937_64& rng) {
  auto log_lik = [&](const std::vector<double>& u) {
    return log_likelihood(s, t, scatter, model, u);
  };
  const int k = space.dim();
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<std::vector<double>> u(samples, std::vector<double>(k));
  std::vector<double> logw(samples);
  for (int n = 0; n < samples; ++n) {
    for (int i = 0; i < k; ++i) u[n][i] = uni(rng);
    logw[n] = log_lik(u[n]);
  }
  std::vector<double> w = normalise(logw);
  for (int round = 0; round < kRounds; ++round) {
    Eigen::VectorXd m;
    Eigen::MatrixXd cov;
    moments(u, w, m, cov);
    cov = 4 * cov + 1e-6 * Eigen::MatrixXd::Identity(k, k);
    const Eigen::MatrixXd L = cov.llt().matrixL();
    const double log_norm = -0.5 * k * std::log(2 * M_PI) - L.diagonal().array().log().sum();
    for (int n = 0; n < samples; ++n) {
      Eigen::VectorXd x(k);
      if (uni(rng) < kDefensive) {
        for (int i = 0; i < k; ++i) x(i) = uni(rng);
      } else {
        Eigen::VectorXd z(k);
        for (int i = 0; i < k; ++i) z(i) = normal(rng);
        x = m + L * z;
      }
      const Eigen::VectorXd z = L.triangularView<Eigen::Lower>().solve(x - m);
      const double q = kDefensive + (1 - kDefensive) * std::exp(log_norm - 0.5 * z.squaredNorm());
      for (int i = 0; i < k; ++i) u[n][i] = x(i);
      const bool inside = (x.array() >= 0).all() && (x.array() <= 1).all();
      logw[n] = inside ? log_lik(u[n]) - std::log(q) : -kInf;
    }
    w = normalise(logw);
  }

  PosteriorSamples out;
  for (int n = 0; n < samples; ++n) {
    if (!(w[n] > 0)) continue;
    out.unit.push_back(u[n]);
    std::vector<double> x(k);
    for (int i = 0; i < k; ++i) x[i] = space.to_physical(i, u[n][i]);
    out.physical.push_back(x);
    out.weights.push_back(w[n]);
  }
  double sum2 = 0;
  for (double v : out.weights) sum2 += v * v;
  out.ess = sum2 > 0 ? 1 / sum2 : 0;
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
  moments(out.physical, out.weights, mean, cov);
  out.correlation = Eigen::MatrixXd::Identity(k, k);
  for (int i = 0; i < k; ++i) {
    out.mean.push_back(mean(i));
    out.sd.push_back(std::sqrt(cov(i, i)));
    std::vector<double> col;
    for (const auto& x : out.physical) col.push_back(x[i]);
    out.q025.push_back(weighted_quantile(col, out.weights, 0.025));
    out.q50.push_back(weighted_quantile(col, out.weights, 0.5));
    out.q975.push_back(weighted_quantile(col, out.weights, 0.975));
    for (int j = 0; j < k; ++j)
      if (i != j && cov(i, i) > 0 && cov(j, j) > 0)
        out.correlation(i, j) = cov(i, j) / std::sqrt(cov(i, i) * cov(j, j));
  }
  return out;
}

std::vector<std::vector<double>> draw(const PosteriorSamples& p, int n, std::mt19937_64& rng) {
  std::vector<std::vector<double>> out;
  if (n <= 0 || p.weights.empty()) return out;
  const double start = std::uniform_real_distribution<double>(0.0, 1.0 / n)(rng);
  double cum = 0;
  size_t i = 0, last = p.weights.size();
  for (int m = 0; m < n; ++m) {
    const double target = start + static_cast<double>(m) / n;
    while (i + 1 < p.weights.size() && cum + p.weights[i] < target) cum += p.weights[i++];
    if (i != last) out.push_back(p.unit[i]);
    last = i;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// The filter

namespace {

std::vector<double> mean_unit(const PosteriorSamples& p) {
  Eigen::VectorXd m;
  Eigen::MatrixXd cov;
  moments(p.unit, p.weights, m, cov);
  return std::vector<double>(m.data(), m.data() + m.size());
}

ModelScatter model_scatter(const std::vector<Evaluation>& data, const PosteriorOptions& o) {
  double c2 = 0, f2 = 0, k2 = 0;
  int n = 0;
  if (o.model_scatter_of)
    for (const Evaluation& e : data) {
      if (!e.ok) continue;
      const ModelScatter m = o.model_scatter_of(e);
      c2 += m.sigma_c * m.sigma_c;
      f2 += m.sigma_f * m.sigma_f;
      k2 += m.sigma_confined * m.sigma_confined;
      ++n;
    }
  const double base = o.model_scatter * o.model_scatter;
  return {std::sqrt(base + (n ? c2 / n : 0)), std::sqrt(base + (n ? f2 / n : 0)),
          std::sqrt(base + (n ? k2 / n : 0))};
}

Quantiles quantiles(std::vector<double> v) {
  if (v.empty()) return {};
  const std::vector<double> w(v.size(), 1.0);
  return {weighted_quantile(v, w, 0.025), weighted_quantile(v, w, 0.5),
          weighted_quantile(v, w, 0.975)};
}

}  // namespace

namespace {

// What the steps of sample_posteriors share: the objective, the runs so far and their counts,
// one random stream (the steps draw from it in order), and the surrogate of all runs.
struct Sampler {
  Objective& objective;
  const PosteriorOptions& o;
  const PhaseHook& phase;
  const ParameterSpace& space;
  const int k;
  std::mt19937_64 rng;
  PosteriorResult shared;  // the runs and counts all problems share
  Surrogate surrogate;
  ModelScatter model;

  Sampler(Objective& objective_, const PosteriorOptions& o_, const PhaseHook& phase_)
      : objective(objective_),
        o(o_),
        phase(phase_),
        space(objective_.space()),
        k(space.dim()),
        rng(o_.seed) {}

  // A batch; its new successful points train the surrogate unless it is the predictive check.
  std::vector<Evaluation> run(const std::vector<std::vector<double>>& pts, bool train = true) {
    std::vector<Evaluation> evs = objective.evaluate_batch(pts, o.threads);
    for (Evaluation& e : evs) {
      if (e.unit.empty()) e.unit = space.to_unit(e.point);
      ++shared.evaluations;
      const bool known = std::any_of(shared.data.begin(), shared.data.end(),
                                     [&](const Evaluation& d) { return d.point == e.point; });
      if (train && e.ok && !known) shared.data.push_back(e);
    }
    return evs;
  }

  void refit() {
    surrogate = Surrogate(shared.data, k);
    model = model_scatter(shared.data, o);
  }

  PosteriorSamples resample(const Targets& t) {
    return sample_surrogate(surrogate, space, t, o.scatter, model, o.samples, rng);
  }

  void run_design(const std::vector<PosteriorProblem>& problems);
  std::vector<bool> refine(const std::vector<PosteriorProblem>& problems,
                           std::vector<PosteriorSamples>& post);
  std::vector<Evaluation> run_predictive(const std::vector<PosteriorSamples>& post,
                                         std::vector<std::vector<std::vector<double>>>& draws);
};

// The design: each problem's centre (its point fit) and a Latin hypercube around it, and one
// hypercube over the whole box for all problems without a centre; in all enough points for
// the quadratic with two to spare, split between the groups; one batch.
void Sampler::run_design(const std::vector<PosteriorProblem>& problems) {
  const int p = Surrogate::terms(k);
  if (phase) phase("posterior-design");
  std::vector<std::vector<double>> design;
  std::vector<std::pair<std::vector<double>, std::vector<double>>> groups;  // boxes (lo, hi)
  bool whole_box = false;
  for (const PosteriorProblem& pr : problems) {
    if (!pr.centre) {
      whole_box = true;
      continue;
    }
    design.push_back(space.clamp(*pr.centre));
    std::vector<double> lo(k), hi(k);
    for (int i = 0; i < k; ++i) {
      lo[i] = std::max(0.0, design.back()[i] - o.design_width);
      hi[i] = std::min(1.0, design.back()[i] + o.design_width);
    }
    groups.emplace_back(lo, hi);
  }
  if (whole_box) groups.emplace_back(std::vector<double>(k, 0.0), std::vector<double>(k, 1.0));
  const int n_groups = static_cast<int>(groups.size());
  const int wanted = std::max(o.design_points, p + 2 - static_cast<int>(design.size()));
  const int n_lhs = (wanted + n_groups - 1) / n_groups;
  auto hypercubes = [&] {
    std::vector<std::vector<double>> pts;
    for (const auto& [lo, hi] : groups)
      for (auto& u : latin_hypercube(n_lhs, lo, hi, rng)) pts.push_back(u);
    return pts;
  };
  for (auto& u : hypercubes()) design.push_back(u);
  run(design);
  shared.design_runs = static_cast<int>(design.size());
  // Rejected points (no peak, diverged) leave the surrogate short: up to three more batches.
  for (int extra = 0; extra < 3 && static_cast<int>(shared.data.size()) < p + 2; ++extra) {
    const auto more = hypercubes();
    run(more);
    shared.design_runs += static_cast<int>(more.size());
  }
}

// One surrogate of all runs; each problem samples it with its own targets. Batches drawn from
// the unsettled posteriors refine it until each mean moves less than o.mean_shift of its sd.
// Returns which problems settled.
std::vector<bool> Sampler::refine(const std::vector<PosteriorProblem>& problems,
                                  std::vector<PosteriorSamples>& post) {
  const size_t np = problems.size();
  std::vector<bool> settled(np, false);
  refit();
  for (size_t j = 0; j < np; ++j) post[j] = resample(problems[j].targets);
  for (int it = 0; it < o.iterations && o.batch > 0; ++it) {
    if (phase) phase("posterior");
    std::vector<std::vector<double>> pts;
    for (size_t j = 0; j < np; ++j)
      if (!settled[j])
        for (auto& u : draw(post[j], o.batch, rng)) pts.push_back(u);
    run(pts);
    shared.refine_runs += static_cast<int>(pts.size());
    ++shared.iterations;
    refit();
    bool all = true;
    for (size_t j = 0; j < np; ++j) {
      if (settled[j]) continue;
      PosteriorSamples next = resample(problems[j].targets);
      double shift = 0;
      for (int i = 0; i < k; ++i)
        shift =
            std::max(shift, std::abs(next.mean[i] - post[j].mean[i]) / std::max(next.sd[i], 1e-12));
      post[j] = std::move(next);
      settled[j] = shift < o.mean_shift;
      all = all && settled[j];
    }
    if (all) break;
  }
  return settled;
}

// The predictive checks: forward runs at each posterior's draws (draws[j]), one batch.
std::vector<Evaluation> Sampler::run_predictive(
    const std::vector<PosteriorSamples>& post,
    std::vector<std::vector<std::vector<double>>>& draws) {
  std::vector<std::vector<double>> pts;
  if (o.predictive > 0) {
    if (phase) phase("predictive");
    for (size_t j = 0; j < post.size(); ++j) {
      draws[j] = draw(post[j], o.predictive, rng);
      pts.insert(pts.end(), draws[j].begin(), draws[j].end());
    }
  }
  return pts.empty() ? std::vector<Evaluation>{} : run(pts, false);
}

// The predictive check of n runs from pred[next] on: their strengths' quantiles and the
// surrogate's rms error in log strength at them.
void summarise_predictive(PredictiveCheck& pc, const std::vector<Evaluation>& pred, size_t& next,
                          size_t n, const Surrogate& surrogate) {
  std::vector<double> c, fl, kc;
  double ec = 0, ef = 0, ek = 0;
  for (size_t m = 0; m < n; ++m) {
    const Evaluation& e = pred[next++];
    pc.runs.push_back(e);
    if (!e.ok) continue;
    c.push_back(e.strengths.sigma_c_MPa);
    fl.push_back(e.strengths.sigma_f_MPa);
    const Surrogate::Outputs y = surrogate.predict(e.unit);
    ec += std::pow(y(0) - std::log(e.strengths.sigma_c_MPa), 2);
    ef += std::pow(y(1) - std::log(e.strengths.sigma_f_MPa), 2);
    if (!std::isfinite(e.strengths.sigma_confined_MPa)) continue;
    kc.push_back(e.strengths.sigma_confined_MPa);
    ek += std::pow(y(2) - std::log(e.strengths.sigma_confined_MPa), 2);
  }
  pc.sigma_c = quantiles(c);
  pc.sigma_f = quantiles(fl);
  pc.sigma_confined = quantiles(kc);
  if (!c.empty()) {
    pc.surrogate_error_c = std::sqrt(ec / c.size());
    pc.surrogate_error_f = std::sqrt(ef / c.size());
  }
  if (!kc.empty()) pc.surrogate_error_confined = std::sqrt(ek / kc.size());
}

}  // namespace

std::vector<PosteriorResult> sample_posteriors(Objective& objective,
                                               const std::vector<PosteriorProblem>& problems,
                                               const PosteriorOptions& o, const PhaseHook& phase) {
  o.validate();
  if (objective.space().dim() < 1) throw std::invalid_argument("posterior: no free parameter");
  const size_t np = problems.size();
  Sampler sm(objective, o, phase);
  const int runs0 = objective.runs(), failures0 = objective.failures();
  sm.run_design(problems);
  std::vector<PosteriorSamples> post(np);
  const std::vector<bool> settled = sm.refine(problems, post);
  std::vector<std::vector<std::vector<double>>> draws(np);
  const std::vector<Evaluation> pred = sm.run_predictive(post, draws);
  sm.shared.runs = objective.runs() - runs0;
  sm.shared.failures = objective.failures() - failures0;

  std::vector<PosteriorResult> out(np, sm.shared);
  size_t next = 0;
  for (size_t j = 0; j < np; ++j) {
    PosteriorResult& r = out[j];
    r.samples = post[j];
    r.surrogate = sm.surrogate;
    r.model = sm.model;
    r.converged = settled[j];
    r.sd = likelihood_sd(problems[j].targets, o.scatter, sm.model,
                         sm.surrogate.variance(mean_unit(post[j])));
    summarise_predictive(r.predictive, pred, next, draws[j].size(), sm.surrogate);
  }
  return out;
}

PosteriorResult sample_posterior(Objective& objective, const PosteriorOptions& o,
                                 const PhaseHook& phase) {
  return sample_posteriors(objective, {{objective.targets(), o.centre}}, o, phase).front();
}

}  // namespace cal
