#include "calibrate/dem/run_edit.h"

#include <algorithm>
#include <charconv>
#include <variant>

namespace cal {

const char* scene_name(SceneKind s) {
  constexpr const char* kNames[] = {"compression", "bending", "confined"};  // SceneKind order
  return kNames[static_cast<int>(s)];
}

const char* scene_section(SceneKind s) {
  return s == SceneKind::Bending ? "bending" : "compression";
}

std::string round_trip(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  // A whole number needs ".0" to stay a TOML float (mu_b = 0 reads either way, but be plain).
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

void set_point(dem::Material& m, const Point& p) {
  m.sigma_n = io::to_si(p.sigma_n_MPa, io::kMPa);
  m.sigma_s = io::to_si(p.sigma_s_MPa, io::kMPa);
  m.mu_b = p.mu_b;
}

std::vector<std::string> point_set_strings(const Point& p) {
  return {"material.sigma_n_MPa=" + round_trip(p.sigma_n_MPa),
          "material.sigma_s_MPa=" + round_trip(p.sigma_s_MPa),
          "material.mu_b=" + round_trip(p.mu_b)};
}

void apply(const SceneEdit& e, io::RunConfig& c) {
  if (e.dt_fraction) c.run.dt_fraction = *e.dt_fraction;
  if (e.E_GPa) c.material.youngs_modulus = io::to_si(*e.E_GPa, io::kGPa);
  if (e.position_jitter) c.material.position_jitter = *e.position_jitter;
  if (e.seed) c.material.seed = *e.seed;
  std::visit(
      [&](auto& s) {
        if (e.loading_speed) s.loading_speed = *e.loading_speed;
        if (e.approach_speed) s.approach_speed = *e.approach_speed;
        if (e.diameter_mm) s.diameter = io::to_si(*e.diameter_mm, io::kMm);
        s.resolve_diameter();  // spheres_across > 0 replaces the diameter, as in a file
      },
      c.scene);
}

std::vector<std::string> set_strings(const SceneEdit& e, SceneKind scene) {
  std::vector<std::string> o;
  const std::string s = scene_section(scene);
  if (e.dt_fraction) o.push_back("run.dt_fraction=" + round_trip(*e.dt_fraction));
  if (e.E_GPa) o.push_back("material.E_GPa=" + round_trip(*e.E_GPa));
  if (e.position_jitter)
    o.push_back("imperfections.position_jitter=" + round_trip(*e.position_jitter));
  if (e.seed) o.push_back("imperfections.seed=" + std::to_string(*e.seed));
  if (e.loading_speed) o.push_back(s + ".loading_speed_m_s=" + round_trip(*e.loading_speed));
  if (e.approach_speed) o.push_back(s + ".approach_speed_m_s=" + round_trip(*e.approach_speed));
  if (e.diameter_mm) o.push_back(s + ".diameter_mm=" + round_trip(*e.diameter_mm));
  return o;
}

std::vector<std::string> merged(std::vector<std::string> a, const std::vector<std::string>& b) {
  for (const std::string& x : b)
    if (std::find(a.begin(), a.end(), x) == a.end()) a.push_back(x);
  return a;
}

}  // namespace cal
