#include "apps/common.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "apps/commands.h"

namespace app {

io::RunConfig load_run_config(const std::string& path, const std::vector<std::string>& overrides) {
  try {
    return io::load_config(path, overrides);
  } catch (const io::ConfigError& e) {
    throw Exit(kExitBadInput, e.what());
  } catch (const dem::ParameterError& e) {
    throw Exit(kExitBadInput, path + ": " + e.what());
  }
}

CLI::Option* add_section_option(CLI::App* cmd, std::string& rule) {
  return cmd
      ->add_option(
          "--section", rule,
          "Section rule of both tests: nominal, envelope or tributary (sets compression.section "
          "and bending.section)")
      ->check(CLI::IsMember(io::section_rule_names()));
}

dem::Result run_forward(const io::RunConfig& c, const dem::Hooks& hooks) {
  try {
    return dem::simulate(c.scene, c.material, c.run, hooks);
  } catch (const dem::ParameterError& e) {
    throw Exit(kExitBadInput, e.what());
  }
}

dem::Hooks stderr_progress(const std::string& label) {
  dem::Hooks h;
  h.progress_interval_s = 1.0;
  h.progress = [label](const dem::Progress& p) {
    std::fprintf(stderr,
                 "%s: step %lld  t %.4g s  displacement %.4g mm  stress %.4g MPa  peak %.4g MPa  "
                 "broken %d\n",
                 label.c_str(), static_cast<long long>(p.step), p.time, p.displacement * 1e3,
                 p.stress / 1e6, p.peak_stress / 1e6, p.broken);
  };
  return h;
}

io::Json result_json(const dem::Result& r) {
  io::Json j;
  j.add("scene", r.scene)
      .add("status", dem::to_string(r.status))
      .add("peak_stress_MPa", r.peak_stress / 1e6)
      .add("peak_force_N", r.peak_force)
      .add("strain_at_peak", r.strain_at_peak)
      .add("deflection_at_peak_mm", r.deflection_at_peak * 1e3)
      // Compression: Young's modulus from the initial slope; bending: flexural modulus.
      .add("modulus_GPa", r.modulus / 1e9)
      // Compression: the same from the strain gauged inside the sample (no tool springs).
      .add("sample_modulus_GPa", r.scene == "compression"
                                     ? r.sample_modulus / 1e9
                                     : std::numeric_limits<double>::quiet_NaN())
      // The section Eq. 10 or 11 divides by (compression: the loaded face's two sides).
      .add("section", r.section)
      .add("section_width_mm", r.section_width * 1e3)
      .add("section_height_mm", r.section_height * 1e3)
      // The tool speeds used, after the loading-rate scaling and the approach cap.
      .add("loading_speed_m_s", r.loading_speed)
      .add("approach_speed_m_s", r.approach_speed)
      .add("particles", r.particles)
      .add("bonds", r.bonds)
      .add("porosity", r.porosity)
      .add("coordination", r.coordination)
      .add("fabric_anisotropy", r.fabric_anisotropy)
      // Random packings: bonds per sphere at 0-0.5 D, 0.5-1 D, ... from the nearest wall.
      .add("coordination_by_wall_distance",
           std::vector<double>(r.coordination_by_wall.begin(), r.coordination_by_wall.end()))
      // Random packings: solid fraction in the box and beyond 2 D from every wall; the packing
      // bisection's draw fraction, quenches and FIRE iterations (null / 0 for a lattice).
      .add("solid_fraction", r.solid_fraction)
      .add("interior_solid_fraction", r.interior_solid_fraction)
      .add("packing_draw_fraction", r.packing_draw_fraction)
      .add("packing_trials", r.packing_trials)
      .add("packing_fire_iterations", r.packing_fire_iterations)
      .add("broken_tension", r.broken_tension)
      .add("broken_shear", r.broken_shear)
      // Of broken_shear: bonds softened in tension and stretched before the shear criterion.
      .add("broken_shear_softened", r.broken_shear_softened)
      .add("steps", static_cast<long long>(r.steps))
      .add("dt_s", r.dt)
      .add("dt_critical_s", r.dt_critical)
      .add("wall_s", r.wall_s)
      .add("failed_step", static_cast<long long>(r.failed_step))
      .add("message", r.message)
      .add("contact_lost_step", static_cast<long long>(r.contact_lost_step))
      .add("warning", r.warning);
  // Geometry actually used and where the sample failed (dem/result.h); null where the key
  // does not apply to the scene.
  const bool bending = r.scene == "bending";
  const double na = std::numeric_limits<double>::quiet_NaN();
  j.add("span_mm", bending ? r.span * 1e3 : na)
      .add("span_requested_mm", bending ? r.span_requested * 1e3 : na)
      .add("max_horizontal_reaction_fraction", r.max_horizontal_reaction_fraction)
      .add("max_transverse_reaction_fraction", r.max_transverse_reaction_fraction)
      .add("breaks_before_peak", static_cast<long long>(r.breaks_before_peak))
      .add("tension_zone_break_fraction", r.tension_zone_break_fraction)
      .add("breaks_near_platens", bending ? na : static_cast<double>(r.breaks_near_platens))
      .add("breaks_near_platens_before_peak",
           bending ? na : static_cast<double>(r.breaks_near_platens_before_peak))
      // Confined compression (docs/model.md 5.8), null without confinement: the side plates' mean
      // stress and its target at the peak, and the servo's largest error up to it over the target.
      .add("confining_stress_at_peak_MPa", r.confining_stress_at_peak / 1e6)
      .add("confining_target_at_peak_MPa", r.confining_target_at_peak / 1e6)
      .add("servo_error", r.servo_error);
  return j;
}

std::string result_summary(const dem::Result& r) {
  char buf[1024];
  const bool comp = r.scene == "compression";
  std::string gauged;
  if (comp) {
    std::snprintf(buf, sizeof buf, " from the platen travel, %.4g GPa inside the sample",
                  r.sample_modulus / 1e9);
    gauged = buf;
  }
  std::snprintf(buf, sizeof buf,
                "%s: %s\n"
                "  %s          %.4g MPa (P_max %.4g N)\n"
                "  %s %.4g%s\n"
                "  %s         %.4g GPa%s\n"
                "  particles       %d, bonds %d\n"
                "  broken bonds    %d tension, %d shear\n"
                "  steps           %lld at dt %.4g s (%.2f of critical %.4g s), wall %.2f s\n",
                r.scene.c_str(), dem::to_string(r.status), comp ? "sigma_c" : "sigma_f",
                r.peak_stress / 1e6, r.peak_force, comp ? "strain at peak " : "deflection peak",
                comp ? r.strain_at_peak : r.deflection_at_peak * 1e3, comp ? "" : " mm",
                comp ? "modulus" : "E_flex ", r.modulus / 1e9, gauged.c_str(), r.particles, r.bonds,
                r.broken_tension, r.broken_shear, static_cast<long long>(r.steps), r.dt,
                r.dt_critical > 0 ? r.dt / r.dt_critical : 0, r.dt_critical, r.wall_s);
  std::string s = buf;
  if (comp)
    std::snprintf(buf, sizeof buf,
                  "  breaks          %d up to the peak, %d near a platen (%d in all)\n",
                  r.breaks_before_peak, r.breaks_near_platens_before_peak, r.breaks_near_platens);
  else
    std::snprintf(buf, sizeof buf,
                  "  span            %.4g mm (asked %.4g mm)\n"
                  "  breaks          %d up to the peak, %.0f %% of them in the tension zone\n",
                  r.span * 1e3, r.span_requested * 1e3, r.breaks_before_peak,
                  r.breaks_before_peak > 0 ? 100 * r.tension_zone_break_fraction : 0.0);
  s += buf;
  if (comp)
    std::snprintf(buf, sizeof buf,
                  "  tool reaction   across the load at most %.3g of P_max up to the peak\n",
                  r.max_horizontal_reaction_fraction);
  else
    std::snprintf(
        buf, sizeof buf,
        "  tool reaction   along the beam at most %.3g of P_max up to the peak (across %.3g)\n",
        r.max_horizontal_reaction_fraction, r.max_transverse_reaction_fraction);
  s += buf;
  if (comp && std::isfinite(r.confining_stress_at_peak)) {
    std::snprintf(buf, sizeof buf,
                  "  confinement     %.4g MPa at the peak (target %.4g MPa, servo error %.3g)\n",
                  r.confining_stress_at_peak / 1e6, r.confining_target_at_peak / 1e6,
                  r.servo_error);
    s += buf;
  }
  if (!r.message.empty()) s += "  note            " + r.message + "\n";
  if (!r.warning.empty()) s += "  WARNING         " + r.warning + "\n";
  return s;
}

}  // namespace app
