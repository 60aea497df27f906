#include "calibrate/workflow/calibration_config.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <span>

#include "datasets/bohai.h"
#include "datasets/errors.h"
#include "io/config.h"

namespace cal {

namespace {

using io::ConfigError;

// The parameters a calibration file lists, [parameters.<name>] (sigma_s^b is alpha sigma_n^b).
constexpr Param kFileParams[] = {Param::SigmaN, Param::Alpha, Param::MuB};
constexpr std::string_view kDatasets[] = {"", "bohai-mean", "bohai-max"};
constexpr std::string_view kSectionRules[] = {"nominal", "envelope",
                                              "tributary"};  // dem::SectionRule

using C = CalibrationConfig;
using io::Field;
// The calibration structs hold MPa as the file does: no shift.
constexpr io::Unit kMPa{"MPa", "MPa", 0};
constexpr io::Unit kGPa{"GPa", "GPa", 0};

// Physical ranges. The bond strength and friction take dem's (a point outside them could not
// run); a target strength is ice's, a few decades around the Bohai values.
dem::Range mpa(const dem::Range& si) {
  return io::to_file(si, io::kMPa);
}
const dem::Range kSigmaN = mpa(*dem::range_of<dem::Material>("sigma_n"));
constexpr dem::Range kFitSem = io::closed(0, 1e3).in("MPa");  // a standard error of a strength
const dem::Range kMuB = *dem::range_of<dem::Material>("mu_b");
constexpr dem::Range kAlpha = io::open_closed(0, 100);
constexpr dem::Range kStrength = io::off_or(0, io::kIceStrengthMPa);
constexpr dem::Range kUnitStep = io::open_closed(0, 0.5);

// The six keys of [parameters.<name>] for the ParamEntry at member P.
template <auto P>
void add_parameter(std::vector<Field<C>>& out, std::string_view section, io::Unit u, dem::Range r,
                   std::array<std::string_view, 6> docs) {
  out.push_back({section, "lower", io::path<P, &ParamEntry::lower>(), u, r, docs[0]});
  out.push_back({section, "upper", io::path<P, &ParamEntry::upper>(), u, r, docs[1]});
  out.push_back({section, "initial", io::path<P, &ParamEntry::initial>(), u, r, docs[2]});
  out.push_back({section, "log", io::path<P, &ParamEntry::log>(), io::kOne, io::kAny, docs[3]});
  out.push_back({section, "fixed", io::path<P, &ParamEntry::fixed>(), io::kOne, io::kAny, docs[4]});
  out.push_back({section, "value", io::path<P, &ParamEntry::value>(), u, r, docs[5]});
}

// [targets], [scenes] and [constraint]: what is matched, on which scenes, with what fixed.
std::vector<Field<C>> problem_fields() {
  return {
      {"targets", "dataset", &C::dataset, io::kOne, io::kAny,
       "field statistics to match: \"bohai-mean\" (sigma_c 2.56, sigma_f 1.08 MPa), \"bohai-max\" "
       "(5.98, 2.42: the largest sigma_c and the largest sigma_f, from different specimens, so it "
       "describes no single ice), or \"\" (only the values below)",
       "", kDatasets},
      {"targets", "sigma_c_MPa", &C::sigma_c_MPa, kMPa, kStrength,
       "uniaxial compressive strength to match; 0 = not a target (or the dataset's)"},
      {"targets", "sigma_f_MPa", &C::sigma_f_MPa, kMPa, kStrength,
       "flexural strength to match; 0 = not a target (or the dataset's)"},
      {"targets", "ratio", &C::ratio, io::kOne, io::off_or(0, io::kStrengthRatio),
       "sigma_c / sigma_f to match; 0 = not a target (implied when both strengths are targets)"},
      {"targets", "sigma_confined_MPa", &C::sigma_confined_MPa, kMPa, kStrength,
       "axial strength of the confined prism (scenes.confined) to match; 0 = not a target. With "
       "sigma_c and sigma_f it fixes sigma_n^b, alpha and mu_b together (constraint none)"},
      {"targets", "modulus_GPa", &C::modulus_GPa, kGPa, io::off_or(0, io::kIceModulusGPa),
       "compression modulus to match, gauged inside the sample, by fitting the particle E "
       "(material.E_GPa) before the strengths; 0 = not a target"},
      {"targets", "weight_sigma_c", &C::weight_sigma_c, io::kOne, io::open_closed(0, 1000),
       "weight of the sigma_c relative error"},
      {"targets", "weight_sigma_f", &C::weight_sigma_f, io::kOne, io::open_closed(0, 1000),
       "weight of the sigma_f relative error"},
      {"targets", "weight_ratio", &C::weight_ratio, io::kOne, io::open_closed(0, 1000),
       "weight of the ratio relative error"},
      {"targets", "weight_sigma_confined", &C::weight_sigma_confined, io::kOne,
       io::open_closed(0, 1000), "weight of the sigma_confined relative error"},
      {"targets", "scatter", &C::scatter, io::kOne, io::open_closed(0, 10),
       "relative 1-sigma scatter of each target, for the parameters' uncertainty"},
      {"scenes", "compression", &C::compression, io::kOne, io::kAny,
       "base run configuration of the compression test, relative to this file; \"\" = "
       "examples/compression.toml of the source tree"},
      {"scenes", "bending", &C::bending, io::kOne, io::kAny,
       "base run configuration of the bending test, relative to this file; \"\" = "
       "examples/bending.toml of the "
       "source tree"},
      {"scenes", "confined", &C::confined, io::kOne, io::kAny,
       "base run configuration of the confined compression test (servo side walls, docs/model.md "
       "5.8), run only for a sigma_confined target, relative to this file; \"\" = "
       "examples/confined.toml of the source tree"},
      {"scenes", "set", &C::set, io::kOne, io::kAny,
       "overrides applied to both bases, as icedem run --set takes them, e.g. "
       "[\"compression.diameter_mm=40\"]"},
      {"scenes", "section", &C::section, io::kOne, io::kAny,
       "section rule of both tests (docs/model.md 5.6), applied to both bases after the overrides, "
       "so that "
       "sigma_c and sigma_f divide by the same kind of section",
       "", kSectionRules},
      {"scenes", "spheres_across", &C::spheres_across, io::kOne, io::off_or(0, io::closed(2, 200)),
       "resolution of both tests, applied after the overrides: 0 = the bases' diameter_mm; N = D "
       "is each section's shorter side over N (h / D = N; the parameters belong to that size)"},
      {"scenes", "replica_dt_fractions", &C::replica_dt_fractions, io::kOne, io::open_closed(0, 1),
       "[] = one run per test and point; else every point is the mean over runs at these time-step "
       "fractions (a "
       "perfect lattice's peak jumps with tiny changes), at that many times the cost"},
      {"scenes", "realizations", &C::realizations, io::kOne, io::closed(1, 1000),
       "samples per test and point, seeds seed, seed + 1, ... of each scene file "
       "(calibrate/dem/ensemble.h): each strength is their mean, a target reached within "
       "max(rel_tolerance, 2 "
       "standard errors); > 1 needs scenes whose seed draws the sample (lattice = \"random\" or "
       "imperfections)"},
      {"constraint", "fix", io::choice<&C::fix>(kFixNames), io::kOne, io::kAny,
       "two targets cannot fix three unknowns (docs/calibration.md): \"auto\" = alpha = 1 on "
       "lattices, mu_b = 0 on random packings (the wider range of ratios on each), or fix "
       "\"alpha\" or \"mu_b\" at the value below, or \"none\" ([parameters] fixed flags decide); "
       "with a sigma_confined target \"auto\" = \"none\" (three tests fix three unknowns)"},
      {"constraint", "value", &C::fix_value, io::kOne, io::closed(0, 100),
       "value of the fixed parameter (alpha > 0, mu_b >= 0; not read under \"auto\")"},
  };
}

// [parameters.<name>]: the bounds and start of each bond parameter.
void add_parameters(std::vector<Field<C>>& f) {
  add_parameter<&C::sigma_n>(
      f, "parameters.sigma_n_MPa", kMPa, kSigmaN,
      {"lower bound of the bond tensile strength sigma_n^b", "upper bound, above lower",
       "naive start (start = \"initial\"; Table 1: 0.74), in [lower, upper]",
       "optimise log(sigma_n^b) (strengths span decades)",
       "fix sigma_n^b at value instead of fitting it", "value when fixed"});
  add_parameter<&C::alpha>(
      f, "parameters.alpha", io::kOne, kAlpha,
      {"lower bound of alpha = sigma_s^b / sigma_n^b", "upper bound, above lower",
       "naive start (Table 1: 0.5), in [lower, upper]", "optimise log(alpha)",
       "fix alpha at value (constraint.fix = \"alpha\" does this)", "value when fixed"});
  add_parameter<&C::mu_b>(
      f, "parameters.mu_b", io::kOne, kMuB,
      {"lower bound of the bond friction mu_b (Eq. 3)", "upper bound, above lower",
       "naive start (Table 1: 0), in [lower, upper]", "optimise log(mu_b); needs lower > 0",
       "fix mu_b at value (constraint.fix = \"mu_b\" does this)", "value when fixed"});
}

// [method]: the search.
std::vector<Field<C>> method_fields() {
  return {
      {"method", "name", io::choice<&C::method>(kMethodNames), io::kOne, io::kAny,
       "optimiser: \"scaling\" (root find on the scaling law, Eqs. 12-14), an NLopt method or a "
       "Ceres one "
       "(docs/calibration.md compares them)"},
      {"method", "start", io::choice<&C::start>(kStartNames), io::kOne, io::kAny,
       "start of the optimiser: \"scaling\" (start_evaluations iterations of the scaling method), "
       "\"paper\" (Eqs. "
       "12-14, no run) or \"initial\" ([parameters] initial)"},
      {"method", "start_evaluations", &C::start_evaluations, io::kOne, io::closed(1, 100),
       "forward points of the scaling start (start = \"scaling\", method other than scaling)"},
      {"method", "max_evaluations", &C::max_evaluations, io::kOne, io::closed(1, 10000),
       "budget of forward points (each a compression and a bending run), start included; the "
       "sensitivity adds up to 4 (2 where the scaling law gives the sigma_n^b column)"},
      {"method", "rel_tolerance", &C::rel_tolerance, io::kOne, io::open(0, 1),
       "converged when every relative error is below this (a perfect lattice scatters by 1-2 %)"},
      {"method", "fd_step", &C::fd_step, io::kOne, kUnitStep,
       "central-difference step in the unit box (sensitivity, ceres-lm); must straddle the DEM's "
       "jumps"},
      {"method", "secant_min_step", &C::secant_min_step, io::kOne, kUnitStep,
       "scaling method: shortest unit-box step whose secant is trusted as a slope"},
      {"method", "threads", &C::threads, io::kOne, io::closed(1, 64),
       "points run side by side in a difference stencil (each point runs its two tests on two "
       "threads)"},
      {"method", "seed", &C::seed, io::kOne, io::ge(0),
       "random seed of the stochastic global methods (crs2, isres, esch) and of multistart's Latin "
       "hypercube"},
      {"method", "initial_step", &C::initial_step, io::kOne, kUnitStep,
       "first step of the NLopt local methods, unit box"},
      {"method", "global_share", &C::global_share, io::kOne, io::open_closed(0, 1),
       "global methods: share of the budget before the BOBYQA polish (multistart: the population, "
       "run as one "
       "batch)"},
      {"method", "restarts", &C::restarts, io::kOne, io::closed(0, 100),
       "NLopt local methods: restarts from the best point after a natural stop"},
      {"method", "sensitivity", &C::sensitivity, io::kOne, io::kAny,
       "Jacobian, condition number and parameter sigma at the result, by central differences (2 "
       "points per free parameter; with sigma_n_MPa and one shape parameter free, the sigma_n^b "
       "column from the scaling law, docs/model.md 9)"},
      {"method", "sensitivity_stencil",
       io::choice<&C::sensitivity_stencil>(kSensitivityStencilNames), io::kOne, io::kAny,
       "\"auto\" = \"scaling_law\" where it applies (sigma_n_MPa and at most one of alpha, mu_b "
       "free, no sigma_confined target: the sigma_n^b column from the scaling law, 2 points "
       "fewer), else \"central\" (every column by central differences)"},
  };
}

// [validate], [posterior] and [fitted]: what is done with a fit.
std::vector<Field<C>> after_fit_fields() {
  return {
      {"validate", "dt_fractions", &C::dt_fractions, io::kOne, io::open_closed(0, 1),
       "forward validation: rerun the fit at these time-step fractions (a perfect lattice's "
       "scatter)"},
      {"validate", "speed_factors", &C::speed_factors, io::kOne, io::open_closed(0, 100),
       "forward validation: rerun with both loading speeds times these"},
      {"validate", "diameter_factors", &C::diameter_factors, io::kOne, io::closed(0.25, 4),
       "forward validation: rerun with both particle diameters times these (other particle sizes)"},
      {"validate", "seeds", &C::seeds, io::kOne, io::closed(0, 100),
       "forward validation: this many seeded runs with position jitter"},
      {"validate", "position_jitter", &C::position_jitter, io::kOne, io::open_closed(0, 0.1),
       "position jitter of the seeded runs, fraction of D"},
      {"posterior", "scatter_sigma_c", &C::posterior_scatter_c, io::kOne, io::closed(0, 10),
       "relative 1-sigma measurement scatter of the sigma_c target of one ice; 0 = "
       "targets.scatter"},
      {"posterior", "scatter_sigma_f", &C::posterior_scatter_f, io::kOne, io::closed(0, 10),
       "relative 1-sigma measurement scatter of the sigma_f target; 0 = targets.scatter"},
      {"posterior", "model_scatter", &C::posterior_model_scatter, io::kOne, io::closed(0, 10),
       "relative 1-sigma scatter of a forward strength at a point (packings), added in "
       "quadrature to what realizations measure"},
      {"posterior", "design_points", &C::posterior_design_points, io::kOne, io::closed(1, 1000),
       "first batch: a Latin hypercube around the point fit (at least the quadratic's terms + 2)"},
      {"posterior", "design_width", &C::posterior_design_width, io::kOne, io::open_closed(0, 1),
       "half-width of the first batch around the point fit, unit box"},
      {"posterior", "iterations", &C::posterior_iterations, io::kOne, io::closed(0, 100),
       "refinement batches at most (each drawn from the current posterior)"},
      {"posterior", "batch", &C::posterior_batch, io::kOne, io::closed(0, 1000),
       "forward points per refinement batch"},
      {"posterior", "predictive", &C::posterior_predictive, io::kOne, io::closed(0, 1000),
       "forward runs at posterior draws for the predictive check"},
      {"posterior", "samples", &C::posterior_samples, io::kOne, io::closed(100, 1000000),
       "importance samples on the surrogate"},
      {"fitted", "sigma_n_MPa", &C::fitted_sigma_n, kMPa, io::off_or(0, kSigmaN),
       "a fitted parameter set for icedem validate (calibrate writes it into its result); 0 = "
       "none"},
      {"fitted", "alpha", &C::fitted_alpha, io::kOne, io::off_or(0, kAlpha),
       "its alpha = sigma_s^b / sigma_n^b; 0 = none"},
      {"fitted", "mu_b", &C::fitted_mu_b, io::kOne, io::off_or(-1, kMuB), "its mu_b; -1 = none"},
      {"fitted", "sigma_c_sem_MPa", &C::fitted_sem_c, kMPa, kFitSem,
       "the standard error of the fit's own ensemble mean of sigma_c (calibrate writes it for "
       "realizations > 1); icedem validate adds it in quadrature to the fresh seeds' sem in the "
       "allowance; 0 = not known"},
      {"fitted", "sigma_f_sem_MPa", &C::fitted_sem_f, kMPa, kFitSem,
       "the same for sigma_f; 0 = not known"},
      {"fitted", "sigma_confined_sem_MPa", &C::fitted_sem_confined, kMPa, kFitSem,
       "the same for sigma_confined; 0 = not known"},
  };
}

std::vector<Field<C>> make_fields() {
  std::vector<Field<C>> f = problem_fields();
  add_parameters(f);
  for (auto part : {method_fields(), after_fit_fields()})
    f.insert(f.end(), part.begin(), part.end());
  return f;
}

std::vector<std::string> known_keys() {
  std::vector<std::string> k;
  for (const auto& f : calibration_fields()) k.push_back(io::dotted(f));
  return k;
}

std::vector<std::string> sections() {
  std::vector<std::string> s = {"parameters"};
  for (const auto& f : calibration_fields())
    if (std::find(s.begin(), s.end(), f.section) == s.end()) s.emplace_back(f.section);
  return s;
}

const ParamEntry& entry(const CalibrationConfig& c, Param q) {
  if (q == Param::SigmaN) return c.sigma_n;
  if (q == Param::Alpha) return c.alpha;
  return c.mu_b;
}

}  // namespace

std::span<const io::Field<CalibrationConfig>> calibration_fields() {
  static const std::vector<Field<C>> fields = make_fields();
  return fields;
}

Point CalibrationConfig::fitted_point() const {
  return {fitted_sigma_n, fitted_alpha * fitted_sigma_n, fitted_mu_b};
}

void CalibrationConfig::validate() const {
  const std::string& f = file.empty() ? std::string("calibration") : file;
  io::check_fields(calibration_fields(), *this, f);
  // Cross-field rules: the schema bounds each key alone.
  auto bad = [&](const std::string& key, const std::string& detail) {
    throw ConfigError(f, key, detail);
  };
  if (fix == Fix::Alpha && !(fix_value > 0))
    bad("constraint.value", "alpha = " + io::number_text(fix_value) + " must be > 0");
  for (const Param n : kFileParams) {
    const ParamEntry& p = entry(*this, n);
    const std::string s = "parameters." + to_string(n) + ".";
    const bool strict = n != Param::MuB;  // strengths and alpha are > 0, friction >= 0
    if (p.fixed) continue;
    if (strict && !(p.lower > 0)) bad(s + "lower", io::number_text(p.lower) + " must be > 0");
    if (!(p.upper > p.lower))
      bad(s + "upper", io::number_text(p.upper) + " must be > lower = " + io::number_text(p.lower));
    if (!(p.initial >= p.lower && p.initial <= p.upper))
      bad(s + "initial", io::number_text(p.initial) + " is outside [" + io::number_text(p.lower) +
                             ", " + io::number_text(p.upper) + "]");
    if (p.log && !(p.lower > 0))
      bad(s + "log", "log scale needs lower > 0 (lower = " + io::number_text(p.lower) + ")");
  }
}

CalibrationConfig parse_calibration(const toml::table& t, const std::string& file) {
  io::reject_unknown_keys(t, file, known_keys(), sections());
  // A section given as a value, e.g. targets = 2.5.
  for (const std::string& s : sections())
    if (const toml::node* n = io::find(t, "", s); n && !n->is_table())
      throw io::error_at(n, file, s, "expected a table [" + s + "], got " + io::toml_type_name(*n));
  CalibrationConfig c;
  c.file = file;
  io::read_fields(calibration_fields(), t, c, file);
  io::check_fields(calibration_fields(), c, file, &t);
  c.validate();
  return c;
}

CalibrationConfig load_calibration(const std::string& path) {
  return parse_calibration(io::read_toml_file(path), path);
}

std::string to_toml(const CalibrationConfig& c) {
  std::string out;
  std::vector<std::string_view> written;
  for (const auto& f : calibration_fields()) {
    if (std::find(written.begin(), written.end(), f.section) != written.end()) continue;
    written.push_back(f.section);
    out += (out.empty() ? "" : "\n") + std::string("[") + std::string(f.section) + "]\n";
    io::write_section(out, f.section, calibration_fields(), c);
  }
  return out;
}

std::string calibration_reference() {
  const CalibrationConfig defaults;
  std::string out;
  std::vector<std::string_view> written;
  for (const auto& f : calibration_fields()) {
    if (std::find(written.begin(), written.end(), f.section) != written.end()) continue;
    written.push_back(f.section);
    out += "\n### [" + std::string(f.section) + "]\n\n" + io::reference_header() +
           io::reference_rows(calibration_fields(), defaults, f.section);
  }
  return out;
}

std::vector<std::string> calibration_methods() {
  return {kMethodNames.begin(), kMethodNames.end()};
}

Targets make_targets(const CalibrationConfig& c) {
  Targets t;
  if (!c.dataset.empty()) {
    try {
      const datasets::TargetIce ice = datasets::load_target(c.dataset);
      t.sigma_c_MPa = ice.sigma_c_MPa;
      t.sigma_f_MPa = ice.sigma_f_MPa;
    } catch (const datasets::DatasetError& e) {
      throw ConfigError(c.file.empty() ? "calibration" : c.file, "targets.dataset", e.what());
    }
  }
  if (c.sigma_c_MPa > 0) t.sigma_c_MPa = c.sigma_c_MPa;
  if (c.sigma_f_MPa > 0) t.sigma_f_MPa = c.sigma_f_MPa;
  if (c.ratio > 0) t.ratio = c.ratio;
  if (c.sigma_confined_MPa > 0) t.sigma_confined_MPa = c.sigma_confined_MPa;
  t.w_c = c.weight_sigma_c;
  t.w_f = c.weight_sigma_f;
  t.w_ratio = c.weight_ratio;
  t.w_confined = c.weight_sigma_confined;
  return t;
}

void resolve_constraint(CalibrationConfig& c) {
  if (c.fix == Fix::Auto) resolve_constraint(c, make_forward(c));
}

void resolve_constraint(CalibrationConfig& c, const DemForward& forward) {
  if (c.fix != Fix::Auto) return;
  resolve_constraint(c, io::is_random_packing(forward.base_config(SceneKind::Compression)) ||
                            io::is_random_packing(forward.base_config(SceneKind::Bending)));
}

void resolve_method(CalibrationConfig& c) {
  if (c.method == Method::Scaling && c.sigma_confined_MPa > 0 && c.fix == Fix::None)
    c.method = *parse_method(method_defaults::kThreeTargetMethod);
}

void resolve_constraint(CalibrationConfig& c, bool random_packing) {
  if (c.fix != Fix::Auto) return;
  if (c.sigma_confined_MPa > 0) {  // the third test fixes the third unknown: nothing to assume
    c.fix = Fix::None;
    return;
  }
  c.fix = random_packing ? Fix::MuB : Fix::Alpha;
  c.fix_value = random_packing ? 0.0 : 1.0;
}

ParameterSpace make_space(const CalibrationConfig& c) {
  CalibrationConfig resolved = c;  // "auto" without scenes (a user's forward): the lattice's
  resolve_constraint(resolved, false);
  const std::optional<Param> fix = fixed_parameter(resolved.fix);
  const double fix_value = resolved.fix_value;
  std::vector<ParamSpec> specs;
  for (const Param n : kFileParams) {
    const ParamEntry& p = entry(c, n);
    ParamSpec s;
    s.param = n;
    s.lower = p.lower;
    s.upper = p.upper;
    s.initial = p.initial;
    s.log_scale = p.log;
    s.fixed = p.fixed;
    s.value = p.value;
    if (fix == n) s.fixed = true, s.value = fix_value;
    specs.push_back(s);
  }
  return ParameterSpace(specs);
}

namespace {
std::string resolve_scene_path(const CalibrationConfig& c, const std::string& p,
                               const std::string& fallback) {
  if (p.empty()) return fallback;
  const std::filesystem::path path(p);
  if (path.is_absolute() || c.file.empty()) return path.string();
  return (std::filesystem::path(c.file).parent_path() / path).lexically_normal().string();
}
}  // namespace

std::string compression_path(const CalibrationConfig& c) {
  return resolve_scene_path(c, c.compression, default_compression_path());
}
std::string bending_path(const CalibrationConfig& c) {
  return resolve_scene_path(c, c.bending, default_bending_path());
}
std::string confined_path(const CalibrationConfig& c) {
  return resolve_scene_path(c, c.confined, default_confined_path());
}

std::vector<std::string> scene_overrides(const CalibrationConfig& c) {
  std::vector<std::string> o = c.set;
  for (const std::string& s : io::section_overrides(c.section)) o.push_back(s);
  for (const std::string& s : io::resolution_overrides(c.spheres_across)) o.push_back(s);
  return o;
}

DemForward make_forward(const CalibrationConfig& c) {
  const std::vector<std::string> o = scene_overrides(c);
  DemForward f({compression_path(c), o}, {bending_path(c), o}, c.replica_dt_fractions,
               c.realizations);
  // The confined prism runs only for its target: a two-target forward is the two scenes alone.
  if (c.sigma_confined_MPa > 0) return f.with_confined({confined_path(c), o});
  return f;
}

std::string problem_text(const CalibrationConfig& c, const DemForward& forward) {
  const Targets t = make_targets(c);
  std::string s = "[targets]\n";
  auto opt = [](const std::optional<double>& v) {
    return v ? round_trip(*v) : std::string("none");
  };
  s += "sigma_c_MPa = " + opt(t.sigma_c_MPa) + "\nsigma_f_MPa = " + opt(t.sigma_f_MPa) +
       "\nratio = " + opt(t.ratio) + "\nweights = " + round_trip(t.w_c) + " " + round_trip(t.w_f) +
       " " + round_trip(t.w_ratio) + "\n";
  // Only a problem with the third target says so: a two-target fingerprint stays as it was.
  if (t.sigma_confined_MPa)
    s += "sigma_confined_MPa = " + round_trip(*t.sigma_confined_MPa) +
         "\nweight_sigma_confined = " + round_trip(t.w_confined) + "\n";
  s += "[space]\n";
  const ParameterSpace space = make_space(c);
  for (const ParamSpec& p : space.specs()) {
    s += to_string(p.param) +
         (p.fixed ? " fixed " + round_trip(p.value)
                  : " [" + round_trip(p.lower) + ", " + round_trip(p.upper) + "]" +
                        (p.log_scale ? " log" : "")) +
         "\n";
  }
  return s + forward.resolved_text();
}

}  // namespace cal
