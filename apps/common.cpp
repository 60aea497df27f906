#include "apps/common.h"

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

}  // namespace app
