// `icedem study resolution`: the tables of study::run_resolution (study/resolution.h) on stdout.
#include "apps/study_resolution.h"

#include <cstdio>
#include <fstream>

#include "apps/commands.h"
#include "io/config.h"

namespace app {

namespace {

void print_laws(const study::ResolutionReport& r) {
  std::printf(
      "\nSize laws p = p_inf (1 + k D/h) of each free parameter (D/h = 1 / spheres across; r2 and\n"
      "the largest relative residual give the fit quality; with 2 sizes every fit is exact):\n\n"
      "| parameter | p_inf | k | r2 | max resid |\n|---|---|---|---|---|\n");
  for (const study::ParameterLaw& l : r.laws)
    std::printf("| %s | %.4g | %.4g | %.4f | %.2f %% |\n", l.name.c_str(), l.p_inf, l.k, l.r2,
                100 * l.max_relative_residual);
}

void print_transfer(const study::ResolutionReport& r) {
  if (r.fits.size() < 2) return;
  const std::string first = io::number_text(r.fits.front().across);
  std::printf(
      "\nTransfer: the fit at h/D %s run at each size (gap = strength / target - 1; predicted: "
      "sigma_n^b(h/D %s) / sigma_n^b(size) - 1; source: a run of its own, or the size's "
      "calibration, which had run that point):\n\n"
      "| h/D | sigma_c (MPa) | gap | sigma_f (MPa) | gap | predicted gap | source |\n"
      "|---|---|---|---|---|---|---|\n",
      first.c_str(), first.c_str());
  for (const study::TransferRow& t : r.transfer)
    std::printf("| %s | %.4f | %+.2f %% | %.4f | %+.2f %% | %+.2f %% | %s |\n",
                io::number_text(t.across).c_str(), t.sigma_c_MPa, 100 * t.gap_c, t.sigma_f_MPa,
                100 * t.gap_f, 100 * t.predicted_gap, t.from_calibration ? "calibration" : "run");
}

void print_fits(const study::ResolutionReport& r) {
  std::printf(
      "Resolution: the same targets calibrated at each h / D (spheres across each test's shorter "
      "section side).\n\n"
      "| h/D | D compression (mm) | D bending (mm) | sigma_n^b (MPa) | alpha | mu_b | sigma_c "
      "(MPa) | sigma_f (MPa) | status | pairs | wall (s) | start |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const study::SizeFit& f : r.fits) {
    const cal::FitResult& x = f.outcome.fit;
    std::printf("| %s | %.3f | %.3f | %.4f | %.4f | %.4f | %.4f | %.4f | %s | %d | %.0f | %s |\n",
                io::number_text(f.across).c_str(), f.d_c_mm, f.d_b_mm, x.point.sigma_n_MPa,
                x.point.alpha(), x.point.mu_b, x.strengths.sigma_c_MPa, x.strengths.sigma_f_MPa,
                cal::to_string(f.outcome.status).c_str(), f.outcome.evaluations, f.outcome.wall_s,
                study::start_name(f).c_str());
  }
}

}  // namespace

void resolution_study(const ResolutionArgs& a) {
  study::ResolutionOptions o = a;
  o.on_size = [](const std::string& label) {
    std::fprintf(stderr, "study resolution: calibrating at %s\n", label.c_str());
  };
  if (!a.quiet) {
    o.log = [](const std::string& s) { std::fprintf(stderr, "  %s\n", s.c_str()); };
    o.packing = cal::scene_packing_lines(o.log);
  }
  const study::ResolutionReport r = study::run_resolution(o);
  if (!a.csv.empty()) {
    std::ofstream out(a.csv);
    out << study::resolution_csv(r);
    if (!out) throw Exit(kExitFailure, "study resolution: cannot write " + a.csv);
  }
  if (a.json) {
    std::printf("%s\n", study::resolution_json(r).str().c_str());
    return;
  }
  print_fits(r);
  print_laws(r);
  print_transfer(r);
  std::printf("\ncommand: icedem study resolution --spheres-across");
  for (size_t k = 0; k < a.spheres_across.size(); ++k)
    std::printf("%s%s", k ? "," : " ", io::number_text(a.spheres_across[k]).c_str());
  std::printf("\n");
}

}  // namespace app
