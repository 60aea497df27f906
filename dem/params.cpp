#include "dem/params.h"

#include <algorithm>
#include <cstdio>
#include <span>

namespace dem {

namespace {

// One bounded field: its member name, its value as a double, its allowed range (SI).
template <class S>
struct Rule {
  std::string_view field;
  double (*get)(const S&);
  Range range;
};
#define ICEDEM_FIELD(S, m) #m, [](const S& s) { return static_cast<double>(s.m); }

// Physical ranges a few decades around ice: beyond them the critical step or the stresses
// overflow (E = 1e299 Pa gives an infinite frequency), and no ice model lives there.
constexpr Rule<Material> kMaterialRules[] = {
    {ICEDEM_FIELD(Material, youngs_modulus), closed(1e6, 1e12).in("Pa")},
    {ICEDEM_FIELD(Material, density), closed(1, 1e5).in("kg/m^3")},
    {ICEDEM_FIELD(Material, sigma_n), open_closed(0, 1e10).in("Pa")},
    {ICEDEM_FIELD(Material, sigma_s), open_closed(0, 1e10).in("Pa")},
    {ICEDEM_FIELD(Material, mu_b), closed(0, 10)},
    {ICEDEM_FIELD(Material, mu), closed(0, 10)},
    {ICEDEM_FIELD(Material, mu_wall), closed(0, 10)},
    {ICEDEM_FIELD(Material, ks_over_kn), open_closed(0, 10)},
    {ICEDEM_FIELD(Material, kns_over_kn), open_closed(0, 1000)},
    {ICEDEM_FIELD(Material, wall_kn_factor), open_closed(0, 100)},
    {ICEDEM_FIELD(Material, position_jitter), closed(0, 0.1)},
    {ICEDEM_FIELD(Material, weibull_modulus), off_or(0, closed(1, 1000))},
};

constexpr Range kSpeed = open_closed(0, 100).in("m/s");
constexpr Range kApproach = [] {
  Range r = closed(0, 100).in("m/s");
  r.lo_field = "loading_speed";
  return r;
}();
// Above 1 the out-of-balance forces may exceed the load itself: nothing is quasi-static there.
constexpr Range kUnbalanced = open_closed(0, 1);
constexpr Range kRatePerPeriod = open_closed(0, 10);
// Bond utilizations: 1 is the first softening, where the approach ends anyway.
constexpr Range kTaperTo = open_closed(0, 1);
constexpr Range kTaperFrom = [] {
  Range r = open_closed(0, 0);
  r.hi_field = "taper_to_utilization";
  return r;
}();
constexpr Range kDiameter = closed_open(1e-4, 1).in("m");

constexpr Rule<CompressionScene> kCompressionRules[] = {
    {ICEDEM_FIELD(CompressionScene, diameter), kDiameter},
    {ICEDEM_FIELD(CompressionScene, a1), closed_open(0, 10).in("m")},
    {ICEDEM_FIELD(CompressionScene, a2), closed_open(0, 10).in("m")},
    {ICEDEM_FIELD(CompressionScene, height), open(0, 10).in("m")},
    {ICEDEM_FIELD(CompressionScene, loading_speed), kSpeed},
    {ICEDEM_FIELD(CompressionScene, approach_speed), kApproach},
    {ICEDEM_FIELD(CompressionScene, unbalanced_ratio), kUnbalanced},
    {ICEDEM_FIELD(CompressionScene, rate_per_period), kRatePerPeriod},
    // taper_to first: taper_from is bounded by it, so a bad taper_to is named as itself.
    {ICEDEM_FIELD(CompressionScene, taper_to_utilization), kTaperTo},
    {ICEDEM_FIELD(CompressionScene, taper_from_utilization), kTaperFrom},
    {ICEDEM_FIELD(CompressionScene, size_ratio), closed(1, 10)},
    {ICEDEM_FIELD(CompressionScene, spheres_across), off_or(0, closed(2, 200))},
    {ICEDEM_FIELD(CompressionScene, platen_tilt_deg), closed(0, 5)},
    {ICEDEM_FIELD(CompressionScene, confining_pressure), closed(0, 1e9).in("Pa")},
    {ICEDEM_FIELD(CompressionScene, confinement_ratio), closed_open(0, 1)},
    {ICEDEM_FIELD(CompressionScene, servo_relaxation), open_closed(0, 0.9)},
};

constexpr Range kSpan = [] {
  Range r = open(0, 0).in("m");
  r.hi_field = "length";
  return r;
}();
constexpr Rule<BendingScene> kBendingRules[] = {
    {ICEDEM_FIELD(BendingScene, diameter), kDiameter},
    {ICEDEM_FIELD(BendingScene, width), closed_open(0, 10).in("m")},
    {ICEDEM_FIELD(BendingScene, height), open(0, 10).in("m")},
    {ICEDEM_FIELD(BendingScene, length), open(0, 100).in("m")},
    {ICEDEM_FIELD(BendingScene, span), kSpan},
    {ICEDEM_FIELD(BendingScene, support_radius), open(0, 1).in("m")},
    {ICEDEM_FIELD(BendingScene, nose_radius), open(0, 1).in("m")},
    {ICEDEM_FIELD(BendingScene, loading_speed), kSpeed},
    {ICEDEM_FIELD(BendingScene, approach_speed), kApproach},
    {ICEDEM_FIELD(BendingScene, unbalanced_ratio), kUnbalanced},
    {ICEDEM_FIELD(BendingScene, rate_per_period), kRatePerPeriod},
    // taper_to first: taper_from is bounded by it, so a bad taper_to is named as itself.
    {ICEDEM_FIELD(BendingScene, taper_to_utilization), kTaperTo},
    {ICEDEM_FIELD(BendingScene, taper_from_utilization), kTaperFrom},
    {ICEDEM_FIELD(BendingScene, size_ratio), closed(1, 10)},
    {ICEDEM_FIELD(BendingScene, spheres_across), off_or(0, closed(2, 200))},
};

constexpr Rule<RunOptions> kRunRules[] = {
    // Below 1e-3 of the critical step a run takes millions of steps to go nowhere.
    {ICEDEM_FIELD(RunOptions, dt_fraction),
     closed(1e-3, 10)},  // above 1 only with allow_overcritical
    {ICEDEM_FIELD(RunOptions, local_damping), closed_open(0, 1)},
    {ICEDEM_FIELD(RunOptions, viscous_damping), closed(0, 1)},
    {ICEDEM_FIELD(RunOptions, stop_fraction), open(0, 1)},
    {ICEDEM_FIELD(RunOptions, stop_hold_periods), closed(0, 10)},
    {ICEDEM_FIELD(RunOptions, max_displacement), closed_open(0, 10).in("m")},
    {ICEDEM_FIELD(RunOptions, max_steps), ge(1)},
    {ICEDEM_FIELD(RunOptions, curve_every), ge(1)},
    {ICEDEM_FIELD(RunOptions, snapshot_every), ge(0)},
    {ICEDEM_FIELD(RunOptions, check_every), closed(1, 100000)},
    {ICEDEM_FIELD(RunOptions, runaway_speed_factor), gt(0)},
    {ICEDEM_FIELD(RunOptions, threads), closed(0, 256)},
};
#undef ICEDEM_FIELD

std::span<const Rule<Material>> rules(const Material*) {
  return kMaterialRules;
}
std::span<const Rule<CompressionScene>> rules(const CompressionScene*) {
  return kCompressionRules;
}
std::span<const Rule<BendingScene>> rules(const BendingScene*) {
  return kBendingRules;
}
std::span<const Rule<RunOptions>> rules(const RunOptions*) {
  return kRunRules;
}

// Every rule of s, a field bound taken from the named field's value.
template <class S>
void check_rules(const S& s) {
  const auto value_of = [&](std::string_view field) {
    for (const auto& r : rules(&s))
      if (r.field == field) return r.get(s);
    return Range::kInf;
  };
  for (const auto& r : rules(&s)) {
    const double v = r.get(s);
    const Range bounds = r.range.resolved(value_of(r.range.lo_field), value_of(r.range.hi_field));
    if (!bounds.contains(v)) throw ParameterError(std::string(r.field), v, r.range);
  }
}

// At most about a million particles: beyond that a run is not what this tool is for.
void check_count(double n, double diameter) {
  if (!(n <= 1e6))
    throw ParameterError("diameter", diameter,
                         rule("a particle count below 1e6 for the given box"));
}

std::string value_text(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

ParameterError::ParameterError(std::string f, double v, Range r)
    : std::invalid_argument(f + " = " + value_text(v) + " is out of range (allowed: " + r.text() +
                            ")"),
      field(std::move(f)),
      value(v),
      range(r) {}

template <class S>
const Range* range_of(std::string_view field) {
  for (const auto& r : rules(static_cast<const S*>(nullptr)))
    if (r.field == field) return &r.range;
  return nullptr;
}
template const Range* range_of<Material>(std::string_view);
template const Range* range_of<CompressionScene>(std::string_view);
template const Range* range_of<BendingScene>(std::string_view);
template const Range* range_of<RunOptions>(std::string_view);

void Material::validate() const {
  check_rules(*this);
}

namespace {
// The shorter positive side of a section over n (a zero side is a one-row sample).
Real across(Real a, Real b, Real n, Real fallback) {
  const Real side = a > 0 && b > 0 ? std::min(a, b) : std::max(a, b);
  return n > 0 && side > 0 ? side / n : fallback;
}
}  // namespace

void CompressionScene::resolve_diameter() {
  diameter = across(a1, a2, spheres_across, diameter);
}
void BendingScene::resolve_diameter() {
  diameter = across(width, height, spheres_across, diameter);
}

void CompressionScene::validate() const {
  check_rules(*this);
  check_count(
      (a1 / diameter + 1) * (a2 / (0.866 * diameter) + 1) * (height / (0.816 * diameter) + 1),
      diameter);
}

void BendingScene::validate() const {
  check_rules(*this);
  check_count((length / diameter + 1) * (width / (0.816 * diameter) + 1) *
                  (height / (0.866 * diameter) + 1),
              diameter);
}

void RunOptions::validate() const {
  check_rules(*this);
  if (!allow_overcritical && dt_fraction > 1)
    throw ParameterError(
        "dt_fraction", dt_fraction,
        open_closed(0, 1).because(
            "a step above the critical one diverges; set allow_overcritical to force it"));
}

}  // namespace dem
