// The posterior over the free bond parameters given the targets (docs/calibration.md 8): how far
// to trust a fit. Method: iterative Bayesian filtering on a surrogate. Forward runs in batches
// (a design around the point fit, then batches drawn from the current posterior) train a
// quadratic response surface of log sigma_c, log sigma_f and (with a confined target) log
// sigma_confined in the unit box; importance
// sampling on that surface (a cheap function, tens of thousands of samples) gives weighted
// samples of the posterior; a last batch of forward runs at posterior draws is the predictive
// check. Every forward run goes through the Objective (its cache and journal), and every batch
// is a deterministic function of the runs before it, so an interrupted posterior replays its
// batches from the journal and runs nothing twice.
//
// The likelihood is lognormal: log(strength / target) ~ N(0, s^2 + m^2 + e^2) per target, s the
// target's relative scatter (measurement of one ice, divided by the target's weight), m the
// model's own scatter at a point (packing realizations), e the surrogate's fitting error. The
// prior is uniform in the unit box (log-uniform for a log-scaled parameter). Knows nothing of
// the DEM.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "calibrate/problem/objective.h"
#include "calibrate/problem/parameters.h"

namespace cal {

// The model's own scatter at one evaluated point: the relative 1-sigma of its strengths (the
// standard error of the mean over packing realizations when the forward averages several).
struct ModelScatter {
  double sigma_c = 0, sigma_f = 0, sigma_confined = 0;
};
// How an evaluation's model scatter is read. The default knows no realizations: zero.
using ModelScatterOf = std::function<ModelScatter(const Evaluation&)>;
ModelScatter no_model_scatter(const Evaluation&);

// The relative 1-sigma scatter of the targets and where it comes from.
struct TargetScatter {
  double sigma_c = 0.1, sigma_f = 0.1, ratio = 0.1;
  std::string source = "given";
  double sigma_confined = 0.1;  // the confined target's (docs/model.md 5.8)
};

struct PosteriorOptions {
  TargetScatter scatter;
  double model_scatter = 0;         // relative 1-sigma of every forward strength, in quadrature
  ModelScatterOf model_scatter_of;  // per evaluation, in quadrature (empty: none)
  std::optional<std::vector<double>> centre;  // unit coordinates of the point fit
  double design_width = 0.15;  // half-width of the first design around the centre, unit box
  int design_points = 8;       // first batch (the centre is added when given)
  int iterations = 3;          // refinement batches at most
  int batch = 6;               // forward points per refinement batch
  int predictive = 8;          // forward draws of the predictive check
  int samples = 20000;         // importance samples on the surrogate
  double mean_shift = 0.1;     // converged: every mean moved less than this many sd
  int threads = 2;
  unsigned seed = 1;

  // Counts >= 0 (design_points and samples > 0), widths in (0, 1]; throws std::invalid_argument.
  void validate() const;
};

// log sigma_c, log sigma_f and log sigma_confined (the outputs, in that order; a strength the
// targets do not need was not run and its output is 0) in the unit coordinates: a full
// quadratic (least squares) plus a
// Gaussian process on its residuals (squared-exponential kernel, isotropic length and noise
// chosen per output by marginal likelihood on a grid), so that the steps of a perfect lattice's
// cascade are followed near the forward points and the surface's own uncertainty is known
// between them.
class Surrogate {
 public:
  Surrogate() = default;
  // Fits to the ok evaluations. Needs at least as many as the quadratic's terms
  // (1 + k + k(k+1)/2); throws std::runtime_error.
  Surrogate(const std::vector<Evaluation>& data, int k);
  static int terms(int k) { return 1 + k + k * (k + 1) / 2; }
  static constexpr int kOutputs = 3;
  using Outputs = Eigen::Matrix<double, kOutputs, 1>;
  // The outputs at u, and the variance of each (the process's, noise included).
  Outputs predict(const std::vector<double>& u) const;
  Outputs variance(const std::vector<double>& u) const;
  const Outputs& rms() const { return rms_; }      // sd of the quadratic's residuals
  const Outputs& noise() const { return noise_; }  // the process's noise sd
  const Outputs& length() const { return length_; }
  int points() const { return static_cast<int>(x_.rows()); }

 private:
  static Eigen::VectorXd basis(const std::vector<double>& u);
  Eigen::VectorXd kernel_row(const std::vector<double>& u, int o) const;
  void fit_process(const Eigen::MatrixXd& residuals, int o, int p);
  Eigen::MatrixXd coef_;               // terms x kOutputs
  Eigen::MatrixXd x_;                  // n x k training points
  Eigen::MatrixXd alpha_;              // n x kOutputs: K^-1 residuals
  std::vector<Eigen::MatrixXd> chol_;  // per output: lower Cholesky factor of K
  Outputs rms_ = Outputs::Zero(), noise_ = Outputs::Zero();
  Outputs length_ = Outputs::Ones(), signal_ = Outputs::Zero();
};

// Weighted samples and their summary, in physical units (sigma_n_MPa, alpha, mu_b as free).
struct PosteriorSamples {
  std::vector<std::vector<double>> unit;      // N x k
  std::vector<std::vector<double>> physical;  // N x k
  std::vector<double> weights;                // N, sum 1
  std::vector<double> mean, sd, q025, q50, q975;
  Eigen::MatrixXd correlation;  // k x k
  double ess = 0;               // (sum w)^2 / sum w^2
};

// The log-likelihood's standard deviations per target (targets.names() order), given the
// surrogate's variance (of its outputs) at the point.
std::vector<double> likelihood_sd(const Targets& t, const TargetScatter& s, const ModelScatter& m,
                                  const Surrogate::Outputs& surrogate_variance);

// Importance sampling of the posterior on a surrogate: uniform draws, then three rounds of a
// defensive mixture (20 % uniform, 80 % a Gaussian of the last round's weighted moments, twice
// their spread); the last round's samples. Deterministic for a given rng state.
PosteriorSamples sample_surrogate(const Surrogate& s, const ParameterSpace& space, const Targets& t,
                                  const TargetScatter& scatter, const ModelScatter& model,
                                  int samples, std::mt19937_64& rng);

// `n` distinct points drawn from weighted samples by systematic resampling (fewer when the
// samples hold fewer distinct points), in unit coordinates.
std::vector<std::vector<double>> draw(const PosteriorSamples& p, int n, std::mt19937_64& rng);

// Quantiles of forward strengths at posterior draws beside the targets.
struct Quantiles {
  double q025 = kNaN, q50 = kNaN, q975 = kNaN;
};
struct PredictiveCheck {
  std::vector<Evaluation> runs;  // the forward runs at the draws, ok or not
  Quantiles sigma_c, sigma_f;    // over the ok runs [MPa]
  Quantiles sigma_confined;      // over the ok runs that ran the confined prism [MPa]
  // The surrogate's error at the draws: rms of (surrogate - forward) in log strength.
  double surrogate_error_c = kNaN, surrogate_error_f = kNaN, surrogate_error_confined = kNaN;
};

struct PosteriorResult {
  PosteriorSamples samples;
  Surrogate surrogate;
  std::vector<double> sd;                // the likelihood's, per target, at the posterior mean
  ModelScatter model;                    // the model scatter used (relative)
  int iterations = 0;                    // refinement batches run
  bool converged = false;                // the means settled before the last allowed batch
  int design_runs = 0, refine_runs = 0;  // distinct points of each phase
  int evaluations = 0;           // distinct forward points the posterior used (predictive included)
  int runs = 0;                  // of which forward runs made now (the rest from the cache/journal)
  int failures = 0;              // rejected points among them
  std::vector<Evaluation> data;  // the surrogate's training points, in batch order
  PredictiveCheck predictive;
};

// Phase names for the journal: "posterior-design", "posterior", "predictive".
using PhaseHook = std::function<void(const std::string&)>;

// The posterior of objective's problem. The objective carries the space, the targets, the
// cache and the journal; its budget should be unlimited (the options fix the cost:
// design_points + 1 + iterations x batch + predictive forward points at most).
PosteriorResult sample_posterior(Objective& objective, const PosteriorOptions& o,
                                 const PhaseHook& phase = {});

// Several problems over one space (e.g. one per measured pair), sharing the forward runs: each
// problem's design and draws go out in the same batches, one surrogate is trained on all runs,
// and each problem samples it with its own targets (o.centre is ignored: each problem has its
// own). The results' run counts, data and surrogate are the shared ones.
struct PosteriorProblem {
  Targets targets;
  std::optional<std::vector<double>> centre;  // unit coordinates of its point fit
};
std::vector<PosteriorResult> sample_posteriors(Objective& objective,
                                               const std::vector<PosteriorProblem>& problems,
                                               const PosteriorOptions& o,
                                               const PhaseHook& phase = {});

// Quantile q of values under weights (sum 1); values in any order.
double weighted_quantile(std::vector<double> values, std::vector<double> weights, double q);

}  // namespace cal
