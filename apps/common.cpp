#include "apps/common.h"

#include <cmath>
#include <cstdio>

#include "apps/commands.h"
#include "calibrate/dem/packing_lines.h"
#include "io/result_fields.h"
#include "parallel/launcher.h"

namespace app {

io::RunConfig load_run_config(const std::string& path, const std::vector<std::string>& overrides) {
  try {
    return io::load_config(path, overrides);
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

dem::PackingHook stderr_packing_progress(const std::string& label, double interval_s) {
  return cal::packing_lines(
      label, [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); },
      interval_s);
}

cal::DemForward::PackingProgress stderr_scene_packing(const std::string& command, bool quiet) {
  if (quiet) return {};
  const int rank = parallel::launched_rank();
  const std::string prefix = command + (rank > 0 ? ": rank " + std::to_string(rank) : "") + ": ";
  return cal::scene_packing_lines([prefix](const std::string& line) {
    std::fprintf(stderr, "%s%s\n", prefix.c_str(), line.c_str());
  });
}

dem::Hooks stderr_progress(const std::string& label) {
  dem::Hooks h;
  h.packing = stderr_packing_progress(label);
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
  return io::result_fields_json(r);
}

std::string result_summary(const dem::Result& r) {
  // The units of the JSON keys, converted where they are (io/result_fields.h).
  const auto mpa = [](double v) { return io::to_key_unit(io::KeyUnit::MPa, v); };
  const auto gpa = [](double v) { return io::to_key_unit(io::KeyUnit::GPa, v); };
  const auto mm = [](double v) { return io::to_key_unit(io::KeyUnit::Millimetre, v); };
  char buf[1024];
  const bool comp = r.scene == "compression";
  std::string gauged;
  if (comp) {
    std::snprintf(buf, sizeof buf, " from the platen travel, %.4g GPa inside the sample",
                  gpa(r.sample_modulus));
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
                mpa(r.peak_stress), r.peak_force, comp ? "strain at peak " : "deflection peak",
                comp ? r.strain_at_peak : mm(r.deflection_at_peak), comp ? "" : " mm",
                comp ? "modulus" : "E_flex ", gpa(r.modulus), gauged.c_str(), r.particles, r.bonds,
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
                  mm(r.span), mm(r.span_requested), r.breaks_before_peak,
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
                  mpa(r.confining_stress_at_peak), mpa(r.confining_target_at_peak), r.servo_error);
    s += buf;
  }
  if (!r.message.empty()) s += "  note            " + r.message + "\n";
  if (!r.warning.empty()) s += "  WARNING         " + r.warning + "\n";
  return s;
}

}  // namespace app
