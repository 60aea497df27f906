#include "dem/params.h"

#include <cmath>
#include <cstdio>

namespace dem {

namespace {
std::string describe(const std::string& field, double value, const std::string& range) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", value);
  return field + " = " + buf + " is out of range (allowed: " + range + ")";
}

// Rejects NaN as well: every comparison with NaN is false.
void require(bool ok, const char* field, double value, const char* range) {
  if (!ok || std::isnan(value)) throw ParameterError(field, value, range);
}
}  // namespace

ParameterError::ParameterError(std::string f, double v, std::string r)
    : std::invalid_argument(describe(f, v, r)), field(std::move(f)), value(v), range(std::move(r)) {}

void Material::validate() const {
  // Physical ranges a few decades around ice: beyond them the critical step or the stresses
  // overflow (E = 1e299 Pa gives an infinite frequency), and no ice model lives there.
  require(youngs_modulus >= 1e6 && youngs_modulus <= 1e12, "youngs_modulus", youngs_modulus, "[1e6, 1e12] Pa");
  require(density >= 1 && density <= 1e5, "density", density, "[1, 1e5] kg/m^3");
  require(sigma_n > 0 && sigma_n <= 1e10, "sigma_n", sigma_n, "(0, 1e10] Pa");
  require(sigma_s > 0 && sigma_s <= 1e10, "sigma_s", sigma_s, "(0, 1e10] Pa");
  require(mu_b >= 0 && mu_b <= 10, "mu_b", mu_b, "[0, 10]");
  require(mu >= 0 && mu <= 10, "mu", mu, "[0, 10]");
  require(mu_wall >= 0 && mu_wall <= 10, "mu_wall", mu_wall, "[0, 10]");
  require(ks_over_kn > 0 && ks_over_kn <= 10, "ks_over_kn", ks_over_kn, "(0, 10]");
  require(kns_over_kn > 0 && kns_over_kn <= 1000, "kns_over_kn", kns_over_kn, "(0, 1000]");
  require(wall_kn_factor > 0 && wall_kn_factor <= 100, "wall_kn_factor", wall_kn_factor, "(0, 100]");
  require(position_jitter >= 0 && position_jitter <= 0.1, "position_jitter", position_jitter, "[0, 0.1] of D");
  require(weibull_modulus == 0 || (weibull_modulus >= 1 && weibull_modulus <= 1000), "weibull_modulus",
          weibull_modulus, "0 (off) or [1, 1000]");
}

void CompressionScene::validate() const {
  require(diameter >= 1e-4 && diameter < 1, "diameter", diameter, "[1e-4, 1) m");
  require(a1 >= 0 && a1 < 10, "a1", a1, "[0, 10) m");
  require(a2 >= 0 && a2 < 10, "a2", a2, "[0, 10) m");
  require(height > 0 && height < 10, "height", height, "(0, 10) m");
  require(loading_speed > 0 && loading_speed <= 100, "loading_speed", loading_speed, "(0, 100] m/s");
  require(approach_speed >= loading_speed && approach_speed <= 100, "approach_speed", approach_speed,
          "[loading_speed, 100] m/s");
  require(size_ratio >= 1 && size_ratio <= 10, "size_ratio", size_ratio, "[1, 10]");
  // At most about a million particles: beyond that a run is not what this tool is for.
  const double n = (a1 / diameter + 1) * (a2 / (0.866 * diameter) + 1) * (height / (0.816 * diameter) + 1);
  require(n <= 1e6, "diameter", diameter, "a particle count below 1e6 for the given box");
}

void BendingScene::validate() const {
  require(diameter >= 1e-4 && diameter < 1, "diameter", diameter, "[1e-4, 1) m");
  require(width >= 0 && width < 10, "width", width, "[0, 10) m");
  require(height > 0 && height < 10, "height", height, "(0, 10) m");
  require(length > 0 && length < 100, "length", length, "(0, 100) m");
  require(span > 0 && span < length, "span", span, "(0, length) m");
  require(support_radius > 0 && support_radius < 1, "support_radius", support_radius, "(0, 1) m");
  require(nose_radius > 0 && nose_radius < 1, "nose_radius", nose_radius, "(0, 1) m");
  require(loading_speed > 0 && loading_speed <= 100, "loading_speed", loading_speed, "(0, 100] m/s");
  require(approach_speed >= loading_speed && approach_speed <= 100, "approach_speed", approach_speed,
          "[loading_speed, 100] m/s");
  const double n = (length / diameter + 1) * (width / (0.816 * diameter) + 1) * (height / (0.866 * diameter) + 1);
  require(n <= 1e6, "diameter", diameter, "a particle count below 1e6 for the given box");
}

void RunOptions::validate() const {
  // Below 1e-3 of the critical step a run takes millions of steps to go nowhere.
  require(dt_fraction >= 1e-3 && dt_fraction <= 10, "dt_fraction", dt_fraction,
          "[0.001, 10] (above 1 only with allow_overcritical)");
  if (!allow_overcritical)
    require(dt_fraction <= 1, "dt_fraction", dt_fraction,
            "(0, 1]: a step above the critical one diverges; set allow_overcritical to force it");
  require(local_damping >= 0 && local_damping < 1, "local_damping", local_damping, "[0, 1)");
  require(viscous_damping >= 0 && viscous_damping <= 1, "viscous_damping", viscous_damping, "[0, 1]");
  require(stop_fraction > 0 && stop_fraction < 1, "stop_fraction", stop_fraction, "(0, 1)");
  require(stop_hold_periods >= 0 && stop_hold_periods <= 10, "stop_hold_periods", stop_hold_periods, "[0, 10]");
  require(max_displacement >= 0 && max_displacement < 10, "max_displacement", max_displacement, "[0, 10) m");
  require(max_steps > 0, "max_steps", static_cast<double>(max_steps), "> 0");
  require(curve_every >= 1, "curve_every", curve_every, ">= 1");
  require(snapshot_every >= 0, "snapshot_every", snapshot_every, ">= 0");
  require(check_every >= 1 && check_every <= 100000, "check_every", check_every, "[1, 100000]");
  require(runaway_speed_factor > 0, "runaway_speed_factor", runaway_speed_factor, "> 0");
}

}  // namespace dem
