#include "apps/common.h"

#include <chrono>
#include <cstdio>
#include <limits>
#include <memory>

#include "apps/commands.h"
#include "io/result_fields.h"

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

namespace {

// 1386 as "1,386".
std::string grouped(long long n) {
  std::string digits = std::to_string(n < 0 ? -n : n), out;
  for (size_t k = 0; k < digits.size(); ++k) {
    if (k > 0 && (digits.size() - k) % 3 == 0) out += ',';
    out += digits[k];
  }
  return n < 0 ? "-" + out : out;
}

std::string packing_line(const std::string& label, const dem::PackingTrial& t) {
  char head[128];
  std::snprintf(head, sizeof head, "%s: packing trial %d: draw %.4f, ", label.c_str(), t.trial,
                t.draw_fraction);
  const std::string its = grouped(t.fire_iterations) + " FIRE iterations";
  std::string line = head;
  switch (t.state) {
    case dem::TrialState::Quenching:
      line += "quenching, " + its + " so far";
      break;
    case dem::TrialState::Relaxed:
      line += "relaxed in " + its;
      break;
    case dem::TrialState::Jammed:
      line += "jammed after " + its;
      break;
  }
  if (t.last && t.state != dem::TrialState::Quenching) {
    char tail[64];
    std::snprintf(tail, sizeof tail, "; packed at draw %.4f", t.densest_relaxed);
    line += tail;
  }
  return line;
}

}  // namespace

dem::PackingHook stderr_packing_progress(const std::string& label, double interval_s) {
  using Clock = std::chrono::steady_clock;
  struct Lines {
    Clock::time_point last = Clock::now();
    bool any = false;
  };
  auto lines = std::make_shared<Lines>();
  return [label, interval_s, lines](const dem::PackingTrial& t) {
    const auto now = Clock::now();
    const bool due = std::chrono::duration<double>(now - lines->last).count() >= interval_s;
    const bool ended = t.state != dem::TrialState::Quenching;
    if (!(due || (ended && (t.last || !lines->any || t.trial_s >= interval_s)))) return;
    std::fprintf(stderr, "%s\n", packing_line(label, t).c_str());
    lines->last = now;
    lines->any = true;
  };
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
