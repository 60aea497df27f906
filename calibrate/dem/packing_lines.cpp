#include "calibrate/dem/packing_lines.h"

#include <chrono>
#include <cstdio>
#include <memory>

namespace cal {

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

}  // namespace

std::string packing_line(const std::string& label, const dem::PackingTrial& t) {
  char head[128];
  std::snprintf(head, sizeof head, ": packing trial %d: draw %.4f, ", t.trial, t.draw_fraction);
  const std::string its = grouped(t.fire_iterations) + " FIRE iterations";
  std::string line = label + head;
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

dem::PackingHook rate_limited(dem::PackingHook sink, double interval_s) {
  if (!sink) return {};
  using Clock = std::chrono::steady_clock;
  struct Passed {
    Clock::time_point last = Clock::now();
    bool any = false;
  };
  auto passed = std::make_shared<Passed>();
  return [sink = std::move(sink), interval_s, passed](const dem::PackingTrial& t) {
    const auto now = Clock::now();
    const bool due = std::chrono::duration<double>(now - passed->last).count() >= interval_s;
    const bool ended = t.state != dem::TrialState::Quenching;
    if (!(due || (ended && (t.last || !passed->any || t.trial_s >= interval_s)))) return;
    sink(t);
    passed->last = now;
    passed->any = true;
  };
}

dem::PackingHook packing_lines(const std::string& label, LineSink say, double interval_s) {
  if (!say) return {};
  return rate_limited(
      [label, say = std::move(say)](const dem::PackingTrial& t) { say(packing_line(label, t)); },
      interval_s);
}

}  // namespace cal
