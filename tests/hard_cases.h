// The hard-case harness shared by tests/test_hard_cases.cpp (the fast subset, default suite) and
// tests/test_hard_cases_slow.cpp (the full suite, ctest label "slow").
//
// A case is an example file plus `--set` overrides, exactly what `icedem run` takes, so every row
// of docs/stability.md is reproduced by the command the test prints:
//   icedem run examples/<scene>.toml --set k=v ... --json
// Every case must bound itself (run.max_steps, and the displacement limit of the scene or
// run.max_displacement_mm): a hang is a failure. Each case either converges to a physically
// sensible result (finite numbers, peak > 0, energy bounded by the work input, no particle faster
// than the tool by orders of magnitude) or stops with a named error: a refused input (a
// ParameterError or ConfigError naming the key) or Status::Diverged with a message naming the
// step. The expected outcome is pinned per case, so a change of behaviour shows.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include "dem/simulate.h"
#include "io/config.h"

namespace hard {

using dem::Index;
using dem::Real;

enum class Expect {
  Peak,       // status ok: the load peaked and fell below the stop fraction
  NoPeak,     // status no_peak: the displacement or step limit came first
  Converged,  // ok or no_peak (which of the two is not the point of the case)
  Diverged,   // Status::Diverged, message naming the step
  // At a stability edge: converges sensibly or stops as Diverged naming the step (the issue's
  // own acceptance rule, for cases whose side of the edge a kernel change may move).
  ConvergedOrDiverged,
  Refused,  // ParameterError / ConfigError naming `refused_key`
};

struct Case {
  std::string name;              // test name and table row
  std::string scene;             // examples/<scene>.toml
  std::vector<std::string> set;  // --set overrides
  Expect expect = Expect::Converged;
  std::string refused_key;       // Expect::Refused: the key (TOML) the error names
  Index snapshot_every = 10;     // velocity sampling for the speed check (not in the command)
  Real speed_ratio_limit = 1e3;  // particles may not outrun the tool by more than this
};

// gtest prints a failing parameter with this instead of its bytes.
inline void PrintTo(const Case& c, std::ostream* os) {
  *os << c.name;
}

// What a case produced, for the checks and the table.
struct Outcome {
  bool refused = false;
  std::string error;  // refusal text
  dem::Result r;
  Real max_speed = 0;   // fastest particle over the snapshots [m/s]
  Real tool_speed = 0;  // fastest tool speed of the scene (approach speed) [m/s]
  double wall_s = 0;
};

// base with the overrides in extra; an override of a key already in base replaces it.
inline std::vector<std::string> with(std::vector<std::string> base,
                                     const std::vector<std::string>& extra) {
  for (const std::string& o : extra) {
    const std::string key = o.substr(0, o.find('='));
    auto same = std::find_if(base.begin(), base.end(),
                             [&](const std::string& b) { return b.substr(0, b.find('=')) == key; });
    if (same != base.end())
      *same = o;
    else
      base.push_back(o);
  }
  return base;
}

inline std::string command(const Case& c) {
  std::string s = "icedem run examples/" + c.scene + ".toml";
  for (const std::string& o : c.set) s += " --set " + o;
  return s + " --json";
}

inline io::RunConfig config_of(const Case& c) {
  return io::load_config(std::string(ICEDEM_SOURCE_DIR) + "/examples/" + c.scene + ".toml", c.set);
}

inline Outcome run_case(const Case& c) {
  Outcome o;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    io::RunConfig cfg = config_of(c);
    cfg.run.snapshot_every = c.snapshot_every;
    o.tool_speed = std::visit(
        [](const auto& s) { return std::max(s.loading_speed, s.approach_speed); }, cfg.scene);
    o.r = dem::simulate(cfg.scene, cfg.material, cfg.run);
  } catch (const io::ConfigError& e) {
    o.refused = true;
    o.error = e.what();
  } catch (const dem::ParameterError& e) {
    o.refused = true;
    o.error = e.what();
  }
  o.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const dem::Snapshot& s : o.r.snapshots)
    for (const dem::Vec3& v : s.velocity) o.max_speed = std::max(o.max_speed, v.norm());
  return o;
}

inline std::string outcome_text(const Outcome& o) {
  if (o.refused) return "refused: " + o.error;
  std::string s = dem::to_string(o.r.status);
  if (o.r.status == dem::Status::Diverged || o.r.status == dem::Status::NoPeak)
    s += ": " + o.r.message;
  return s;
}

inline bool all_finite(const std::vector<Real>& v) {
  return std::all_of(v.begin(), v.end(), [](Real x) { return std::isfinite(x); });
}

// The physical-sense checks of a converged run (docs/stability.md, section 1).
inline void expect_sensible(const Case& c, const Outcome& o) {
  const dem::Result& r = o.r;
  for (const auto* v :
       {&r.curve.time, &r.curve.displacement, &r.curve.force, &r.curve.stress, &r.curve.strain})
    EXPECT_TRUE(all_finite(*v)) << c.name << ": non-finite curve";
  for (Real x : {r.peak_force, r.peak_stress, r.strain_at_peak, r.deflection_at_peak, r.modulus,
                 r.work_input, r.kinetic_energy, r.strain_energy, r.dt, r.dt_critical})
    EXPECT_TRUE(std::isfinite(x)) << c.name << ": non-finite result field " << x;
  EXPECT_GT(r.peak_force, 0) << c.name << ": no load on the tool";
  EXPECT_GT(r.steps, 0) << c.name;
  // Energy bounded by the work input: what the tools put in is stored, moving or dissipated.
  EXPECT_GE(r.work_input, 0) << c.name;
  EXPECT_LE(r.kinetic_energy + r.strain_energy, 1.05 * r.work_input + 1e-9)
      << c.name << ": kinetic " << r.kinetic_energy << " J + strain " << r.strain_energy
      << " J > work " << r.work_input << " J";
  // No particle faster than the tool by orders of magnitude.
  EXPECT_LE(o.max_speed, c.speed_ratio_limit * o.tool_speed + 1e-9)
      << c.name << ": a particle at " << o.max_speed << " m/s, the tool at " << o.tool_speed
      << " m/s";
  for (const dem::BreakEvent& b : r.breaks)
    EXPECT_TRUE(std::isfinite(b.position.squaredNorm()) && std::isfinite(b.time)) << c.name;
  EXPECT_EQ(static_cast<size_t>(r.broken_tension + r.broken_shear), r.breaks.size()) << c.name;
}

// One markdown row for docs/stability.md.
inline void print_row(const Case& c, const Outcome& o) {
  const dem::Result& r = o.r;
  std::string out = o.refused ? "refused" : dem::to_string(r.status);
  char nums[256];
  if (o.refused)
    std::snprintf(nums, sizeof nums, "| - | - | %.3f |", o.wall_s);
  else
    std::snprintf(nums, sizeof nums, "| %.4g | %lld | %.3f | %d/%d | %.3g |", r.peak_stress / 1e6,
                  static_cast<long long>(r.steps), r.wall_s, r.broken_tension + r.broken_shear,
                  r.bonds, o.tool_speed > 0 ? o.max_speed / o.tool_speed : 0.0);
  std::string why = o.refused ? o.error : r.message;
  std::replace(why.begin(), why.end(), '|', '/');
  std::printf("[hard] | %s | `%s` | %s %s %s |\n", c.name.c_str(), command(c).c_str(), out.c_str(),
              nums, why.c_str());
}

// Runs a case and checks its pinned outcome.
inline Outcome check_case(const Case& c) {
  bool bounded = false;
  for (const std::string& s : c.set) bounded = bounded || s.rfind("run.max_steps=", 0) == 0;
  EXPECT_TRUE(bounded || c.expect == Expect::Refused)
      << c.name << ": every case must set run.max_steps";
  const Outcome o = run_case(c);
  print_row(c, o);
  const dem::Result& r = o.r;
  switch (c.expect) {
    case Expect::Refused:
      EXPECT_TRUE(o.refused) << c.name << ": expected a refusal naming " << c.refused_key
                             << ", got " << outcome_text(o);
      EXPECT_NE(o.error.find(c.refused_key), std::string::npos) << c.name << ": " << o.error;
      return o;
    case Expect::ConvergedOrDiverged:
      if (r.status != dem::Status::Diverged) break;
      [[fallthrough]];
    case Expect::Diverged:
      EXPECT_FALSE(o.refused) << c.name << ": " << o.error;
      EXPECT_EQ(r.status, dem::Status::Diverged) << c.name << ": " << outcome_text(o);
      EXPECT_GT(r.failed_step, 0) << c.name;
      EXPECT_NE(r.message.find("step " + std::to_string(r.failed_step)), std::string::npos)
          << r.message;
      return o;
    default:
      break;
  }
  EXPECT_FALSE(o.refused) << c.name << ": " << o.error;
  if (o.refused) return o;
  if (c.expect == Expect::Peak)
    EXPECT_EQ(r.status, dem::Status::Ok) << c.name << ": " << outcome_text(o);
  else if (c.expect == Expect::NoPeak)
    EXPECT_EQ(r.status, dem::Status::NoPeak) << c.name << ": " << outcome_text(o);
  else
    EXPECT_TRUE(r.status == dem::Status::Ok || r.status == dem::Status::NoPeak)
        << c.name << ": " << outcome_text(o);
  if (r.status == dem::Status::Ok || r.status == dem::Status::NoPeak) expect_sensible(c, o);
  return o;
}

// gtest parameter names: letters, digits and underscores only.
inline std::string param_name(const testing::TestParamInfo<Case>& info) {
  std::string s = info.param.name;
  for (char& ch : s)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return s;
}

}  // namespace hard
