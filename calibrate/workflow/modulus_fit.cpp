#include "calibrate/workflow/modulus_fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "dem/simulate.h"

namespace cal {

namespace {

constexpr std::string_view kKey = "material.E_GPa";

// "material.E_GPa=3", "material.E_GPa = 3": the key of an override, blanks trimmed.
bool sets_particle_modulus(const std::string& override_text) {
  std::string key = override_text.substr(0, override_text.find('='));
  const auto first = key.find_first_not_of(" \t");
  if (first == std::string::npos) return false;
  key = key.substr(first, key.find_last_not_of(" \t") - first + 1);
  return key == kKey;
}

// The next particle E. Proportional at first; then the secant of log(modulus) against log(E)
// through the last two runs, its exponent kept in [0.5, 2]: a random packing's modulus grows
// faster than E where seating decides it (docs/calibration.md section 3).
double next_modulus(const std::vector<ModulusRun>& runs, double target) {
  const ModulusRun& last = runs.back();
  double exponent = 1;
  if (runs.size() >= 2) {
    const ModulusRun& before = runs[runs.size() - 2];
    const double de = std::log(last.particle_E_GPa / before.particle_E_GPa);
    if (std::abs(de) > 1e-9)
      exponent =
          std::clamp(std::log(last.sample_modulus_GPa / before.sample_modulus_GPa) / de, 0.5, 2.0);
  }
  return last.particle_E_GPa * std::pow(target / last.sample_modulus_GPa, 1 / exponent);
}

}  // namespace

std::string modulus_override(double particle_E_GPa) {
  return std::string(kKey) + "=" + round_trip(particle_E_GPa);
}

ModulusFit fit_particle_modulus(CalibrationConfig& c, const CalibrationLog& log, int max_runs) {
  return fit_particle_modulus(c, make_forward(c), log, max_runs);
}

ModulusFit fit_particle_modulus(CalibrationConfig& c, const DemForward& forward,
                                const CalibrationLog& log, int max_runs) {
  const auto start = std::chrono::steady_clock::now();
  ModulusFit fit;
  fit.target_GPa = c.modulus_GPa;
  const std::string file = c.file.empty() ? "calibration" : c.file;
  // The base's own bond strengths: the first run is `icedem run` of the base as written (the
  // elastic modulus does not depend on them).
  const dem::Material& base = forward.base_config(SceneKind::Compression).material;
  const Point p{base.sigma_n / 1e6, base.sigma_s / 1e6, base.mu_b};
  double e = base.youngs_modulus / 1e9;
  for (int k = 0; k < max_runs && !fit.converged; ++k) {
    if (k > 0) e = next_modulus(fit.runs, fit.target_GPa);
    SceneEdit edit;
    edit.E_GPa = e;
    const io::RunConfig rc = forward.config(SceneKind::Compression, p, edit);
    const dem::Result r =
        dem::simulate(rc.scene, rc.material, rc.run, forward.run_hooks(SceneKind::Compression, rc));
    if (r.status != dem::Status::Ok || !(r.sample_modulus > 0))
      throw io::ConfigError(file, "targets.modulus_GPa",
                            "the compression run at material.E_GPa = " + round_trip(e) +
                                " measured no modulus (" + dem::to_string(r.status) +
                                (r.message.empty() ? "" : ": " + r.message) + ")");
    fit.particle_E_GPa = e;
    fit.sample_modulus_GPa = r.sample_modulus / 1e9;
    fit.runs.push_back({e, fit.sample_modulus_GPa});
    fit.converged = std::abs(fit.sample_modulus_GPa / fit.target_GPa - 1) <= c.rel_tolerance;
    if (log) {
      char line[200];
      std::snprintf(line, sizeof line,
                    "[modulus] particle E %.6g GPa: sample modulus %.5g GPa (%+.2f %% of the "
                    "target %.5g GPa), sigma_c %.4g MPa",
                    e, fit.sample_modulus_GPa, 100 * (fit.sample_modulus_GPa / fit.target_GPa - 1),
                    fit.target_GPa, r.peak_stress / 1e6);
      log(line);
    }
  }
  std::erase_if(c.set, sets_particle_modulus);
  c.set.push_back(modulus_override(fit.particle_E_GPa));
  fit.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return fit;
}

void add_modulus_verdict(const ModulusFit& fit, CalibrationOutcome& outcome) {
  char line[240];
  std::snprintf(line, sizeof line,
                " The compression modulus is %.4g GPa (%+.2f %% of the target %.4g GPa) at the "
                "particle E %.5g GPa, %s after %d compression runs.",
                fit.sample_modulus_GPa, 100 * (fit.sample_modulus_GPa / fit.target_GPa - 1),
                fit.target_GPa, fit.particle_E_GPa, fit.converged ? "fitted" : "NOT fitted",
                static_cast<int>(fit.runs.size()));
  if (!outcome.reason.empty() && outcome.reason.back() != '.') outcome.reason += ".";
  outcome.reason += line;
  if (!fit.converged) outcome.feasible = false;
}

io::Json modulus_json(const ModulusFit& fit) {
  std::string runs = "[";
  for (const ModulusRun& r : fit.runs)
    runs += (runs.size() > 1 ? ", " : "") + io::Json()
                                                .add("particle_E_GPa", r.particle_E_GPa)
                                                .add("sample_modulus_GPa", r.sample_modulus_GPa)
                                                .str();
  io::Json j;
  j.add("target_GPa", fit.target_GPa)
      .add("particle_E_GPa", fit.particle_E_GPa)
      .add("sample_modulus_GPa", fit.sample_modulus_GPa)
      .add("relative_error", fit.sample_modulus_GPa / fit.target_GPa - 1)
      .add("converged", fit.converged)
      .raw("runs", runs + "]")
      .add("wall_s", fit.wall_s);
  return j;
}

}  // namespace cal
