#include "study/resolution.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>

#include "calibrate/workflow/journal.h"
#include "io/config.h"
#include "io/errors.h"
#include "study/analysis.h"

namespace study {

namespace {

// A size's fit has a point to start from (not one whose every run failed).
bool has_point(const SizeFit& f) {
  const cal::Point& p = f.outcome.fit.point;
  return std::isfinite(p.sigma_n_MPa) && std::isfinite(p.sigma_s_MPa) && std::isfinite(p.mu_b);
}

double scene_diameter_mm(const cal::DemForward& f, cal::SceneKind scene, const cal::Point& p) {
  return 1e3 * std::visit([](const auto& s) { return s.diameter; }, f.config(scene, p).scene);
}

cal::CalibrationConfig base_config(const ResolutionOptions& a) {
  cal::CalibrationConfig c;
  if (!a.calibration.empty()) c = cal::load_calibration(a.calibration);
  if (!a.target.empty()) {
    c.dataset = a.target;
    c.sigma_c_MPa = c.sigma_f_MPa = c.ratio = 0;
  }
  if (a.sigma_c > 0) c.sigma_c_MPa = a.sigma_c;
  if (a.sigma_f > 0) c.sigma_f_MPa = a.sigma_f;
  if (!a.compression.empty()) c.compression = std::filesystem::absolute(a.compression).string();
  if (!a.bending.empty()) c.bending = std::filesystem::absolute(a.bending).string();
  c.set.insert(c.set.end(), a.set.begin(), a.set.end());
  if (a.max_evaluations > 0) c.max_evaluations = a.max_evaluations;
  if (a.realizations > 0) c.realizations = a.realizations;
  c.sensitivity = false;  // the study compares fits; a Jacobian per size would double its cost
  cal::resolve_constraint(c);
  return c;
}

// The journal of one size's calibration (with journals): the same file layout as `icedem
// calibrate --out`, so that a killed study resumes each size where it stopped, and a finished
// size runs nothing again.
std::unique_ptr<cal::JournalFile> open_size_journal(const ResolutionOptions& a,
                                                    const cal::CalibrationConfig& c,
                                                    const cal::DemForward& forward, double n) {
  if (a.journals.empty()) return nullptr;
  const std::string path = a.journals + "_hD" + io::number_text(n) + ".h5";
  const std::string problem = cal::problem_text(c, forward);
  return io::opened_output("study resolution: --journals", [&] {
    return std::make_unique<cal::JournalFile>(
        path, cal::make_space(c), cal::make_targets(c), cal::fingerprint_of(problem),
        std::map<std::string, std::string>{{"problem", problem},
                                           {"calibration_toml", cal::to_toml(c)}},
        /*restart=*/false);
  });
}

// The slopes of log(sigma_c / sigma_n^b) and log(sigma_f / sigma_n^b) in the free shape
// parameter t at a size's fit: the secant to the evaluation nearest in t that is at least
// secant_min_step of the unit box away (the scaling method's own rule). None when t is not
// free or no such evaluation ran.
std::optional<std::array<double, 2>> fit_log_slopes(const cal::CalibrationConfig& c,
                                                    const SizeFit& f) {
  const cal::ParameterSpace space = cal::make_space(c);
  int i = space.free_index(cal::Param::Alpha);
  if (i < 0) i = space.free_index(cal::Param::MuB);
  if (i < 0) return std::nullopt;
  const cal::Param q = space.free_spec(i).param;
  const cal::FitResult& b = f.outcome.fit;
  const double t0 = cal::value_of(b.point, q), u0 = space.to_unit(i, t0);
  // log(sigma / sigma_n^b) of both tests; not finite when a test did not run.
  const auto per_sn = [](const cal::Point& p, const cal::Strengths& s) {
    return std::array<double, 2>{std::log(s.sigma_c_MPa / p.sigma_n_MPa),
                                 std::log(s.sigma_f_MPa / p.sigma_n_MPa)};
  };
  const auto finite = [](const std::array<double, 2>& g) {
    return std::isfinite(g[0]) && std::isfinite(g[1]);
  };
  const std::array<double, 2> g0 = per_sn(b.point, b.strengths);
  if (!finite(g0)) return std::nullopt;
  std::optional<std::array<double, 2>> slopes;
  double nearest = INFINITY;
  for (const cal::Evaluation& e : f.outcome.history) {
    const double t = cal::value_of(e.point, q), du = std::abs(space.to_unit(i, t) - u0);
    const std::array<double, 2> g = per_sn(e.point, e.strengths);
    if (!e.ok || !finite(g) || du < c.secant_min_step || du >= nearest) continue;
    slopes = {(g0[0] - g[0]) / (t0 - t), (g0[1] - g[1]) / (t0 - t)};
    nearest = du;
  }
  return slopes;
}

// The calibration of a size starts where the previous size's fit landed: its free parameters
// become the [parameters] initial values, with start = "initial", and the scaling method's
// first step takes that fit's slopes in the shape parameter. Between neighbouring sizes the fit
// moves by a few per cent, while the paper's Eqs. 12-14 start random packings about 86 % off
// (docs/validation.md 16.4), so a cold start spends its first evaluations getting back; and
// without a slope the first step in alpha is a blind probe.
void start_at_fit(cal::CalibrationConfig& c, const SizeFit& previous) {
  const cal::Point& fit = previous.outcome.fit.point;
  const auto start = [](cal::ParamEntry& e, double v) {
    if (!e.fixed) e.initial = std::clamp(v, e.lower, e.upper);
  };
  start(c.sigma_n, fit.sigma_n_MPa);
  start(c.alpha, fit.alpha());
  start(c.mu_b, fit.mu_b);
  c.start = cal::StartRule::Initial;
  c.start_log_slopes = fit_log_slopes(c, previous);
}

// One calibration per size, in the order given (the first is the transfer check's source).
std::vector<SizeFit> calibrate_sizes(const ResolutionOptions& a,
                                     const cal::CalibrationConfig& base) {
  std::vector<SizeFit> fits;
  for (double n : a.spheres_across) {
    cal::CalibrationConfig c = base;
    c.spheres_across = n;
    const bool warm = !a.cold_starts && !fits.empty() && has_point(fits.back());
    if (warm) start_at_fit(c, fits.back());
    c.validate();
    cal::DemForward forward = cal::make_forward(c);
    forward.set_packing_progress(a.packing);
    if (a.on_size) {
      std::string label = "h/D " + io::number_text(n);
      if (warm) label += ", starting at the h/D " + io::number_text(fits.back().across) + " fit";
      if (c.start_log_slopes) label += " and its slopes";
      a.on_size(label);
    }
    const std::unique_ptr<cal::JournalFile> journal = open_size_journal(a, c, forward, n);
    SizeFit f{n, 0, 0, warm, cal::run_calibration(c, forward, journal.get(), a.log)};
    // The diameters do not depend on the bonds: any valid point resolves them.
    const cal::Point& at = has_point(f) ? f.outcome.fit.point : f.outcome.first_guess;
    f.d_c_mm = scene_diameter_mm(forward, cal::SceneKind::Compression, at);
    f.d_b_mm = scene_diameter_mm(forward, cal::SceneKind::Bending, at);
    fits.push_back(std::move(f));
  }
  return fits;
}

// p = p_inf (1 + k D / h), least squares in p: p_inf and k per free parameter (a fixed one
// has no law: it is the constraint's value at every size).
std::vector<ParameterLaw> parameter_laws(const std::vector<SizeFit>& fits) {
  std::vector<ParameterLaw> laws;
  for (const std::string& name : fits.front().outcome.fit.free_names) {
    std::vector<double> x, y;
    for (const SizeFit& f : fits)
      if (has_point(f) && f.outcome.fit.parameters.count(name)) {
        x.push_back(1 / f.across);
        y.push_back(f.outcome.fit.parameters.at(name));
      }
    const LinearFit line = fit_line(x, y);
    double resid = 0;
    for (size_t i = 0; i < x.size(); ++i)
      resid = std::max(resid, std::abs(y[i] - line.intercept - line.slope * x[i]) / y[i]);
    laws.push_back({name, line.intercept, line.slope / line.intercept, line.r2, resid});
  }
  return laws;
}

// The strengths a size's calibration already measured at p (within the unit box's round trip,
// 1e-12 in each parameter), with every one the transfer check needs; none if it did not.
std::optional<cal::Strengths> measured_at(const SizeFit& f, const cal::Point& p, bool c, bool b) {
  const auto same = [](double x, double y) {
    return x == y || std::abs(x - y) <= 1e-12 * std::max(std::abs(x), std::abs(y));
  };
  for (const cal::Evaluation& e : f.outcome.history)
    if (e.ok && same(e.point.sigma_n_MPa, p.sigma_n_MPa) &&
        same(e.point.sigma_s_MPa, p.sigma_s_MPa) && same(e.point.mu_b, p.mu_b) &&
        (!c || std::isfinite(e.strengths.sigma_c_MPa)) &&
        (!b || std::isfinite(e.strengths.sigma_f_MPa)))
      return e.strengths;
  return std::nullopt;
}

// The first size's fit run at every other size (the strengths scale with sigma_n^b at fixed
// alpha and mu_b, docs/model.md 5.7, so the gap is the sigma_n^b ratio where they agree). A
// size whose calibration started at that fit (the second, with warm starts) has run it: its
// first evaluation is the transfer, not run again.
std::vector<TransferRow> transfer(const std::vector<SizeFit>& fits,
                                  const cal::CalibrationConfig& base,
                                  const cal::DemForward::PackingProgress& packing) {
  std::vector<TransferRow> rows;
  if (fits.size() < 2 || !has_point(fits.front())) return rows;
  const cal::Targets t = cal::make_targets(base);
  const cal::Point p0 = fits.front().outcome.fit.point;
  const auto gap = [](double v, const std::optional<double>& target) {
    return target ? v / *target - 1 : NAN;
  };
  for (size_t k = 1; k < fits.size(); ++k) {
    std::optional<cal::Strengths> s = measured_at(fits[k], p0, t.need_c(), t.need_f());
    const bool reused = s.has_value();
    if (!s) {
      cal::CalibrationConfig c = base;
      c.spheres_across = fits[k].across;
      cal::DemForward forward = cal::make_forward(c);
      forward.set_packing_progress(packing);
      s = forward(p0, t.need_c(), t.need_f());
    }
    rows.push_back({fits[k].across, s->sigma_c_MPa, gap(s->sigma_c_MPa, t.sigma_c_MPa),
                    s->sigma_f_MPa, gap(s->sigma_f_MPa, t.sigma_f_MPa),
                    p0.sigma_n_MPa / fits[k].outcome.fit.point.sigma_n_MPa - 1, reused});
  }
  return rows;
}

// f() with an io::ConfigError's message begun by "study resolution: ".
template <class F>
auto named(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const io::ConfigError& e) {
    throw io::ConfigError("", "", std::string("study resolution: ") + e.what());
  }
}

}  // namespace

std::string start_name(const SizeFit& f) {
  return f.from_previous_fit ? "previous_fit" : cal::to_string(f.outcome.start);
}

ResolutionReport run_resolution(const ResolutionOptions& o) {
  if (o.spheres_across.empty())
    throw io::ConfigError("", "", "study resolution: no --spheres-across");
  const cal::CalibrationConfig base = named([&] {
    cal::CalibrationConfig c = base_config(o);
    c.validate();
    return c;
  });
  const cal::Targets t = named([&] { return cal::make_targets(base); });
  if (!t.sigma_c_MPa && !t.sigma_f_MPa)
    throw io::ConfigError("", "",
                          "study resolution: no targets: give --target, --sigma-c / --sigma-f or "
                          "a --calibration file with [targets]");
  ResolutionReport r;
  r.spheres_across = o.spheres_across;
  r.fits = named([&] { return calibrate_sizes(o, base); });
  r.laws = parameter_laws(r.fits);
  r.transfer = transfer(r.fits, base, o.packing);
  return r;
}

io::Json resolution_json(const ResolutionReport& r) {
  std::vector<io::Json> fits, laws, transfer;
  for (const SizeFit& f : r.fits) {
    const cal::FitResult& x = f.outcome.fit;
    io::Json j;
    j.add("spheres_across", f.across)
        .add("d_compression_mm", f.d_c_mm)
        .add("d_bending_mm", f.d_b_mm)
        .add("sigma_n_MPa", x.point.sigma_n_MPa)
        .add("alpha", x.point.alpha())
        .add("mu_b", x.point.mu_b)
        .add("sigma_c_MPa", x.strengths.sigma_c_MPa)
        .add("sigma_f_MPa", x.strengths.sigma_f_MPa)
        .add("status", cal::to_string(f.outcome.status))
        .add("evaluations", f.outcome.evaluations)
        .add("wall_s", f.outcome.wall_s)
        .add("start", start_name(f));
    fits.push_back(j);
  }
  for (const ParameterLaw& l : r.laws) {
    io::Json j;
    j.add("parameter", l.name)
        .add("p_inf", l.p_inf)
        .add("k", l.k)
        .add("r2", l.r2)
        .add("max_relative_residual", l.max_relative_residual);
    laws.push_back(j);
  }
  for (const TransferRow& t : r.transfer) {
    io::Json j;
    j.add("spheres_across", t.across)
        .add("sigma_c_MPa", t.sigma_c_MPa)
        .add("gap_c", t.gap_c)
        .add("sigma_f_MPa", t.sigma_f_MPa)
        .add("gap_f", t.gap_f)
        .add("predicted_gap", t.predicted_gap)
        .add("from_calibration", t.from_calibration);
    transfer.push_back(j);
  }
  io::Json j;
  j.add("study", "resolution")
      .add("spheres_across", r.spheres_across)
      .add("fits", fits)
      .add("laws", laws)
      .add("transfer", transfer);
  return j;
}

std::string resolution_csv(const ResolutionReport& r) {
  std::ostringstream csv;
  csv << "spheres_across,d_compression_mm,d_bending_mm,sigma_n_MPa,alpha,mu_b,sigma_c_MPa,"
         "sigma_f_MPa,status,evaluations,wall_s,start\n";
  for (const SizeFit& f : r.fits) {
    const cal::FitResult& x = f.outcome.fit;
    csv << f.across << "," << f.d_c_mm << "," << f.d_b_mm << "," << x.point.sigma_n_MPa << ","
        << x.point.alpha() << "," << x.point.mu_b << "," << x.strengths.sigma_c_MPa << ","
        << x.strengths.sigma_f_MPa << "," << cal::to_string(f.outcome.status) << ","
        << f.outcome.evaluations << "," << f.outcome.wall_s << "," << start_name(f) << "\n";
  }
  return csv.str();
}

}  // namespace study
