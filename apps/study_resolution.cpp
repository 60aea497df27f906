// `icedem study resolution`: the same targets calibrated at several resolutions h / D (spheres
// across each test's shorter section side, [scenes] spheres_across), so that a user can read
// off the micro-parameters for the particle size their own model uses (docs/calibration.md
// section 9). Per size: the fit, what it reached and its cost; then a size law of each
// free parameter in D / h, and the transfer check: the first size's fit run at every other size.
#include "apps/study_resolution.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "apps/commands.h"
#include "apps/exit_codes.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/journal.h"
#include "io/config.h"
#include "io/output_lock.h"
#include "study/analysis.h"

namespace app {

namespace {

struct SizeFit {
  double across = 0;              // h / D
  double d_c_mm = 0, d_b_mm = 0;  // the diameters it gives the two tests [mm]
  cal::CalibrationOutcome outcome;
};

double scene_diameter_mm(const cal::DemForward& f, cal::SceneKind scene, const cal::Point& p) {
  return 1e3 * std::visit([](const auto& s) { return s.diameter; }, f.config(scene, p).scene);
}

cal::CalibrationConfig base_config(const ResolutionArgs& a) {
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

// The journal of one size's calibration (with --journals): the same file layout as `icedem
// calibrate --out`, so that a killed study resumes each size where it stopped, and a finished
// size runs nothing again.
std::unique_ptr<cal::JournalFile> open_size_journal(const ResolutionArgs& a,
                                                    const cal::CalibrationConfig& c,
                                                    const cal::DemForward& forward, double n) {
  if (a.journals.empty()) return nullptr;
  const std::string path = a.journals + "_hD" + io::number_text(n) + ".h5";
  const std::string problem = cal::problem_text(c, forward);
  return opened_output("study resolution: --journals", [&] {
    return std::make_unique<cal::JournalFile>(
        path, cal::make_space(c), cal::make_targets(c), cal::fingerprint_of(problem),
        std::map<std::string, std::string>{{"problem", problem},
                                           {"calibration_toml", cal::to_toml(c)}},
        /*restart=*/false);
  });
}

// One calibration per size, in the order given (the first is the transfer check's source).
std::vector<SizeFit> calibrate_sizes(const ResolutionArgs& a, const cal::CalibrationConfig& base) {
  std::vector<SizeFit> fits;
  for (double n : a.spheres_across) {
    cal::CalibrationConfig c = base;
    c.spheres_across = n;
    c.validate();
    const cal::DemForward forward = cal::make_forward(c);
    const std::string label = "h/D " + io::number_text(n);
    std::fprintf(stderr, "study resolution: calibrating at %s\n", label.c_str());
    cal::CalibrationLog log;
    if (!a.quiet) log = [&](const std::string& s) { std::fprintf(stderr, "  %s\n", s.c_str()); };
    const std::unique_ptr<cal::JournalFile> journal = open_size_journal(a, c, forward, n);
    SizeFit f{n, 0, 0, cal::run_calibration(c, forward, journal.get(), log)};
    f.d_c_mm = scene_diameter_mm(forward, cal::SceneKind::Compression, f.outcome.fit.point);
    f.d_b_mm = scene_diameter_mm(forward, cal::SceneKind::Bending, f.outcome.fit.point);
    fits.push_back(std::move(f));
  }
  return fits;
}

// p = p_inf (1 + k D / h), least squares in p: p_inf and k per free parameter (a fixed one
// has no law: it is the constraint's value at every size).
void print_laws(const std::vector<SizeFit>& fits) {
  std::printf(
      "\nSize laws p = p_inf (1 + k D/h) of each free parameter (D/h = 1 / spheres across; r2 and\n"
      "the largest relative residual give the fit quality; with 2 sizes every fit is exact):\n\n"
      "| parameter | p_inf | k | r2 | max resid |\n|---|---|---|---|---|\n");
  for (const std::string& name : fits.front().outcome.fit.free_names) {
    std::vector<double> x, y;
    for (const SizeFit& f : fits)
      if (f.outcome.fit.parameters.count(name)) {
        x.push_back(1 / f.across);
        y.push_back(f.outcome.fit.parameters.at(name));
      }
    const study::LinearFit line = study::fit_line(x, y);
    double resid = 0;
    for (size_t i = 0; i < x.size(); ++i)
      resid = std::max(resid, std::abs(y[i] - line.intercept - line.slope * x[i]) / y[i]);
    std::printf("| %s | %.4g | %.4g | %.4f | %.2f %% |\n", name.c_str(), line.intercept,
                line.slope / line.intercept, line.r2, 100 * resid);
  }
}

// The first size's fit run at every other size, against the targets and against what the
// sigma_n^b ratio predicts (the strengths scale with sigma_n^b at fixed alpha and mu_b,
// docs/model.md 5.7, so the gap is sigma_n^b(first) / sigma_n^b(size) - 1 where they agree).
void print_transfer(const std::vector<SizeFit>& fits, const cal::CalibrationConfig& base) {
  if (fits.size() < 2) return;
  const cal::Targets t = cal::make_targets(base);
  const cal::Point p0 = fits.front().outcome.fit.point;
  std::printf(
      "\nTransfer: the fit at h/D %s run at each size (gap = strength / target - 1; predicted: "
      "sigma_n^b(h/D %s) / sigma_n^b(size) - 1):\n\n"
      "| h/D | sigma_c (MPa) | gap | sigma_f (MPa) | gap | predicted gap |\n"
      "|---|---|---|---|---|---|\n",
      io::number_text(fits.front().across).c_str(), io::number_text(fits.front().across).c_str());
  for (size_t k = 1; k < fits.size(); ++k) {
    cal::CalibrationConfig c = base;
    c.spheres_across = fits[k].across;
    const cal::Strengths s = cal::make_forward(c)(p0, t.sigma_c_MPa.has_value() || t.ratio,
                                                  t.sigma_f_MPa.has_value() || t.ratio);
    const auto gap = [](double v, const std::optional<double>& target) {
      return target ? 100 * (v / *target - 1) : NAN;
    };
    std::printf("| %s | %.4f | %+.2f %% | %.4f | %+.2f %% | %+.2f %% |\n",
                io::number_text(fits[k].across).c_str(), s.sigma_c_MPa,
                gap(s.sigma_c_MPa, t.sigma_c_MPa), s.sigma_f_MPa, gap(s.sigma_f_MPa, t.sigma_f_MPa),
                100 * (p0.sigma_n_MPa / fits[k].outcome.fit.point.sigma_n_MPa - 1));
  }
}

void print_fits(const ResolutionArgs& a, const std::vector<SizeFit>& fits) {
  std::printf(
      "Resolution: the same targets calibrated at each h / D (spheres across each test's shorter "
      "section side).\n\n"
      "| h/D | D compression (mm) | D bending (mm) | sigma_n^b (MPa) | alpha | mu_b | sigma_c "
      "(MPa) | sigma_f (MPa) | status | pairs | wall (s) |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::ostringstream csv;
  csv << "spheres_across,d_compression_mm,d_bending_mm,sigma_n_MPa,alpha,mu_b,sigma_c_MPa,"
         "sigma_f_MPa,status,evaluations,wall_s\n";
  for (const SizeFit& f : fits) {
    const cal::FitResult& r = f.outcome.fit;
    std::printf("| %s | %.3f | %.3f | %.4f | %.4f | %.4f | %.4f | %.4f | %s | %d | %.0f |\n",
                io::number_text(f.across).c_str(), f.d_c_mm, f.d_b_mm, r.point.sigma_n_MPa,
                r.point.alpha(), r.point.mu_b, r.strengths.sigma_c_MPa, r.strengths.sigma_f_MPa,
                cal::to_string(f.outcome.status).c_str(), f.outcome.evaluations, f.outcome.wall_s);
    csv << f.across << "," << f.d_c_mm << "," << f.d_b_mm << "," << r.point.sigma_n_MPa << ","
        << r.point.alpha() << "," << r.point.mu_b << "," << r.strengths.sigma_c_MPa << ","
        << r.strengths.sigma_f_MPa << "," << cal::to_string(f.outcome.status) << ","
        << f.outcome.evaluations << "," << f.outcome.wall_s << "\n";
  }
  if (!a.csv.empty()) {
    std::ofstream out(a.csv);
    out << csv.str();
    if (!out) throw Exit(kExitFailure, "study resolution: cannot write " + a.csv);
  }
}

}  // namespace

void resolution_study(const ResolutionArgs& a) {
  if (a.spheres_across.empty()) throw Exit(kExitBadInput, "study resolution: no --spheres-across");
  cal::CalibrationConfig base;
  std::vector<SizeFit> fits;
  try {
    base = base_config(a);
    base.validate();
    const cal::Targets t = cal::make_targets(base);
    if (!t.sigma_c_MPa && !t.sigma_f_MPa)
      throw Exit(kExitBadInput,
                 "study resolution: no targets: give --target, --sigma-c / --sigma-f or a "
                 "--calibration file with [targets]");
    fits = calibrate_sizes(a, base);
  } catch (const io::ConfigError& e) {
    throw Exit(kExitBadInput, std::string("study resolution: ") + e.what());
  }
  print_fits(a, fits);
  print_laws(fits);
  print_transfer(fits, base);
  std::printf("\ncommand: icedem study resolution --spheres-across");
  for (size_t k = 0; k < a.spheres_across.size(); ++k)
    std::printf("%s%s", k ? "," : " ", io::number_text(a.spheres_across[k]).c_str());
  std::printf("\n");
}

}  // namespace app
