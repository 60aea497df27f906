#include "io/result_file.h"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "io/hdf5_file.h"
#include "io/xdmf.h"

namespace io {
namespace {

void require_length(std::size_t n, std::size_t expected, const std::string& what) {
  if (n != expected)
    throw std::runtime_error(what + " has " + std::to_string(n) + " values, expected " +
                             std::to_string(expected));
}

std::vector<double> flatten(const std::vector<dem::Vec3>& v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (const dem::Vec3& x : v) out.insert(out.end(), {x.x(), x.y(), x.z()});
  return out;
}

void write_vec3s(hid_t loc, const std::string& name, const std::vector<dem::Vec3>& v) {
  h5::write(loc, name, flatten(v), {v.size(), 3});
}

std::string modulus_unit(const std::string& scene) {
  if (scene == "compression") return "Pa";
  if (scene == "bending") return "N/m";
  return "";
}

void write_summary(hid_t file, const dem::Result& r) {
  h5::Handle g = h5::create_group(file, "summary");
  const char* status = dem::to_string(r.status);
  h5::write_attr_str(g, "scene", r.scene);
  h5::write_attr_str(g, "status", status ? status : "unknown");
  h5::write_attr_str(g, "message", r.message);
  h5::write_attr_f64(g, "peak_stress_Pa", r.peak_stress);
  h5::write_attr_f64(g, "peak_force_N", r.peak_force);
  h5::write_attr_f64(g, "strain_at_peak", r.strain_at_peak);
  h5::write_attr_f64(g, "deflection_at_peak_m", r.deflection_at_peak);
  h5::write_attr_f64(g, "modulus", r.modulus);
  h5::write_attr_str(g, "modulus_unit", modulus_unit(r.scene));
  h5::write_attr_f64(g, "sample_modulus_Pa", r.sample_modulus);
  h5::write_attr_str(g, "section", r.section);
  h5::write_attr_f64(g, "section_width_m", r.section_width);
  h5::write_attr_f64(g, "section_height_m", r.section_height);
  h5::write_attr_f64(g, "loading_speed_m_s", r.loading_speed);
  h5::write_attr_f64(g, "approach_speed_m_s", r.approach_speed);
  // Confined compression (docs/model.md 5.8); NaN without confinement.
  h5::write_attr_f64(g, "confining_stress_at_peak_Pa", r.confining_stress_at_peak);
  h5::write_attr_f64(g, "confining_target_at_peak_Pa", r.confining_target_at_peak);
  h5::write_attr_f64(g, "servo_error", r.servo_error);
  h5::write_attr_i64(g, "particles", r.particles);
  h5::write_attr_i64(g, "bonds", r.bonds);
  h5::write_attr_i64(g, "broken_tension", r.broken_tension);
  h5::write_attr_i64(g, "broken_shear", r.broken_shear);
  h5::write_attr_i64(g, "broken_shear_softened", r.broken_shear_softened);
  h5::write_attr_i64(g, "steps", r.steps);
  h5::write_attr_i64(g, "failed_step", r.failed_step);
  h5::write_attr_i64(g, "contact_lost_step", r.contact_lost_step);
  h5::write_attr_str(g, "warning", r.warning);
  h5::write_attr_f64(g, "dt_s", r.dt);
  h5::write_attr_f64(g, "dt_critical_s", r.dt_critical);
  h5::write_attr_f64(g, "wall_s", r.wall_s);
  h5::write_attr_f64(g, "work_input_J", r.work_input);
  h5::write_attr_f64(g, "kinetic_energy_J", r.kinetic_energy);
  h5::write_attr_f64(g, "strain_energy_J", r.strain_energy);
}

// The bonded sample (dem/result.h): fill, connectivity, fabric and, for a random packing, its wall
// layers and bisection (NaN and 0 for a lattice).
void write_packing(hid_t file, const dem::Result& r) {
  h5::Handle g = h5::create_group(file, "packing");
  h5::write_attr_f64(g, "porosity", r.porosity);
  h5::write_attr_f64(g, "coordination", r.coordination);
  h5::write_attr_f64(g, "fabric_anisotropy", r.fabric_anisotropy);
  h5::write_attr_f64(g, "solid_fraction", r.solid_fraction);
  h5::write_attr_f64(g, "interior_solid_fraction", r.interior_solid_fraction);
  h5::write_attr_f64(g, "draw_fraction", r.packing_draw_fraction);
  h5::write_attr_i64(g, "trials", r.packing_trials);
  h5::write_attr_i64(g, "fire_iterations", r.packing_fire_iterations);
  h5::write(g, "coordination_by_wall_distance", r.coordination_by_wall);
}

void write_curve(hid_t file, const dem::Curve& c) {
  const std::size_t n = c.time.size();
  require_length(c.displacement.size(), n, "curve.displacement");
  require_length(c.force.size(), n, "curve.force");
  require_length(c.stress.size(), n, "curve.stress");
  require_length(c.strain.size(), n, "curve.strain");
  h5::Handle g = h5::create_group(file, "curve");
  h5::write(g, "time_s", c.time);
  h5::write(g, "displacement_m", c.displacement);
  h5::write(g, "force_N", c.force);
  h5::write(g, "stress_Pa", c.stress);
  h5::write(g, "strain", c.strain);
  if (!c.sample_strain.empty()) {
    require_length(c.sample_strain.size(), n, "curve.sample_strain");
    h5::write(g, "sample_strain", c.sample_strain);
  }
}

void write_breaks(hid_t file, const std::vector<dem::BreakEvent>& breaks) {
  std::vector<std::int64_t> step;
  std::vector<double> time;
  std::vector<std::int8_t> mode;
  std::vector<std::int32_t> bond;
  std::vector<dem::Vec3> position;
  for (const dem::BreakEvent& b : breaks) {
    step.push_back(b.step);
    time.push_back(b.time);
    mode.push_back(static_cast<std::int8_t>(b.mode));
    bond.push_back(b.bond);
    position.push_back(b.position);
  }
  h5::Handle g = h5::create_group(file, "breaks");
  h5::write(g, "step", step);
  h5::write(g, "time_s", time);
  h5::write(g, "mode", mode);
  h5::Handle m = h5::open_dataset(g, "mode");
  h5::write_attr_str(m, "legend", "0 = tension, 1 = shear");
  h5::write(g, "bond", bond);
  write_vec3s(g, "position_m", position);
}

void write_snapshots(hid_t file, const dem::Result& r) {
  h5::Handle g = h5::create_group(file, "snapshots");
  for (std::size_t i = 0; i < r.snapshots.size(); ++i) {
    const dem::Snapshot& s = r.snapshots[i];
    const std::string name = "snapshot " + std::to_string(i);
    require_length(s.position.size(), r.radius.size(), name + " position (vs radius)");
    require_length(s.velocity.size(), r.radius.size(), name + " velocity");
    require_length(s.damage.size(), r.radius.size(), name + " damage");
    h5::Handle sg = h5::create_group(g, snapshot_name(i));
    h5::write_attr_i64(sg, "step", s.step);
    h5::write_attr_f64(sg, "time_s", s.time);
    write_vec3s(sg, "position_m", s.position);
    write_vec3s(sg, "velocity_m_s", s.velocity);
    h5::write(sg, "damage", s.damage);
  }
}

}  // namespace

std::string snapshot_name(std::size_t i) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%06zu", i);
  return buf;
}

void write_result_file(const std::string& path, const dem::Result& r,
                       const std::string& resolved_config_toml) {
  const std::string xmf = xdmf_path_for(path);
  if (xmf == path) throw std::runtime_error("result file " + path + " must not end in .xmf");
  h5::Quiet quiet;
  write_atomically(path, [&](const std::string& tmp) {
    h5::Handle file = h5::create_file(tmp);
    h5::write_attr_str(file, "kind", "icedem result");
    h5::write_attr_i64(file, "format_version", 1);
    h5::write_string(file, "config_toml", resolved_config_toml);
    write_summary(file, r);
    write_packing(file, r);
    write_curve(file, r.curve);
    write_breaks(file, r.breaks);
    h5::Handle particles = h5::create_group(file, "particles");
    h5::write(particles, "radius_m", r.radius);
    particles.close();
    write_snapshots(file, r);
    file.close();
  });

  // An index left by an earlier run at this path would point at snapshots that are gone.
  if (r.snapshots.empty()) {
    std::error_code ec;
    std::filesystem::remove(xmf, ec);
    return;
  }
  std::vector<XdmfFrame> frames;
  for (std::size_t i = 0; i < r.snapshots.size(); ++i)
    frames.push_back({"/snapshots/" + snapshot_name(i), r.snapshots[i].time, r.radius.size()});
  write_xdmf(xmf, std::filesystem::path(path).filename().string(), frames, "/particles/radius_m");
}

ResultFileSummary read_result_summary(const std::string& path) {
  h5::Quiet quiet;
  try {
    h5::Handle file = h5::open_file(path);
    h5::Handle g = h5::open_group(file, "summary");
    ResultFileSummary s;
    s.scene = h5::read_attr_str(g, "scene");
    s.status = h5::read_attr_str(g, "status");
    s.message = h5::read_attr_str(g, "message");
    s.peak_stress_Pa = h5::read_attr_f64(g, "peak_stress_Pa");
    s.peak_force_N = h5::read_attr_f64(g, "peak_force_N");
    s.strain_at_peak = h5::read_attr_f64(g, "strain_at_peak");
    s.deflection_at_peak_m = h5::read_attr_f64(g, "deflection_at_peak_m");
    s.modulus = h5::read_attr_f64(g, "modulus");
    s.modulus_unit = h5::read_attr_str(g, "modulus_unit");
    s.particles = h5::read_attr_i64(g, "particles");
    s.bonds = h5::read_attr_i64(g, "bonds");
    s.broken_tension = h5::read_attr_i64(g, "broken_tension");
    s.broken_shear = h5::read_attr_i64(g, "broken_shear");
    s.steps = h5::read_attr_i64(g, "steps");
    s.failed_step = h5::read_attr_i64(g, "failed_step");
    s.dt_s = h5::read_attr_f64(g, "dt_s");
    s.dt_critical_s = h5::read_attr_f64(g, "dt_critical_s");
    s.wall_s = h5::read_attr_f64(g, "wall_s");
    s.work_input_J = h5::read_attr_f64(g, "work_input_J");
    s.kinetic_energy_J = h5::read_attr_f64(g, "kinetic_energy_J");
    s.strain_energy_J = h5::read_attr_f64(g, "strain_energy_J");
    h5::Handle snaps = h5::open_group(file, "snapshots");
    s.snapshots = static_cast<std::int64_t>(h5::members(snaps).size());
    return s;
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot read result file " + path + ": " + e.what());
  }
}

}  // namespace io
