#include "io/result_file.h"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "io/hdf5_file.h"
#include "io/result_fields.h"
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

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
// Clang before 17 deduces no aggregate's template arguments without a guide (the fuzz build).
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

// The table's fields (io/result_fields.h) that the file keeps in `group`, SI: attributes, and an
// array as a dataset.
void write_fields(hid_t loc, FileGroup group, const dem::Result& r) {
  for (const ResultField& f : result_fields()) {
    if (f.group != group || !f.carried_by(kResultFile)) continue;
    const std::string name(f.file_name);
    std::visit(Overloaded{[&](double x) { h5::write_attr_f64(loc, name, x); },
                          [&](std::int64_t x) { h5::write_attr_i64(loc, name, x); },
                          [&](const std::string& x) { h5::write_attr_str(loc, name, x); },
                          [&](const std::vector<double>& x) { h5::write(loc, name, x); }},
               f.access.get(r));
  }
}

// write_fields read back into r; every field must be there (a derived one is not read).
void read_fields(hid_t loc, FileGroup group, dem::Result& r) {
  for (const ResultField& f : result_fields()) {
    if (f.group != group || !f.carried_by(kResultFile) || !f.access.set) continue;
    const std::string name(f.file_name);
    switch (f.access.type) {
      case FieldType::Float:
        f.access.set(r, h5::read_attr_f64(loc, name));
        break;
      case FieldType::Int:
        f.access.set(r, h5::read_attr_i64(loc, name));
        break;
      case FieldType::Text:
        f.access.set(r, h5::read_attr_str(loc, name));
        break;
      case FieldType::FloatArray:
        f.access.set(r, h5::read_f64(loc, name));
        break;
    }
  }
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
    // /summary holds the measurement, /packing the bonded sample (fill, connectivity, fabric,
    // a random packing's wall layers and bisection).
    for (FileGroup g : {FileGroup::Summary, FileGroup::Packing})
      write_fields(h5::create_group(file, g == FileGroup::Summary ? "summary" : "packing"), g, r);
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
    read_fields(g, FileGroup::Summary, s.result);
    read_fields(h5::open_group(file, "packing"), FileGroup::Packing, s.result);
    s.modulus_unit = h5::read_attr_str(g, "modulus_unit");
    h5::Handle snaps = h5::open_group(file, "snapshots");
    s.snapshots = static_cast<std::int64_t>(h5::members(snaps).size());
    return s;
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot read result file " + path + ": " + e.what());
  }
}

}  // namespace io
