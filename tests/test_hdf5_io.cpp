// Result files: round trip through write_result_file and the readers, the XDMF index, readability
// by h5dump and h5py, and atomicity of a failed write.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "io/hdf5_file.h"
#include "io/result_file.h"
#include "io/xdmf.h"

namespace fs = std::filesystem;

namespace {

// A fresh directory per test, removed afterwards.
class ResultFile : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("icedem_h5_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }
  fs::path dir_;
};

dem::Snapshot snapshot(dem::Step step, double time, double shift) {
  dem::Snapshot s{step, time, {}, {}, {}};
  for (int i = 0; i < 4; ++i) {
    s.position.emplace_back(0.01 * i + shift, 0.02 * i, -0.03 * i);
    s.velocity.emplace_back(shift, -1.0 * i, 0.5);
    s.damage.push_back(0.25 * i);
  }
  return s;
}

dem::Result synthetic_result() {
  dem::Result r;
  r.status = dem::Status::Ok;
  r.scene = "compression";
  r.message = "";
  r.peak_force = 1.5e4;
  r.peak_stress = 2.1e6;
  r.strain_at_peak = 3.0e-3;
  r.deflection_at_peak = 2.4e-4;
  r.modulus = 1.2e9;
  r.particles = 4;
  r.bonds = 5;
  r.broken_shear_softened = 1;
  r.porosity = 0.37;
  r.coordination = 2.5;
  r.solid_fraction = 0.63;
  r.interior_solid_fraction = 0.645;
  r.packing_draw_fraction = 0.6305;
  r.packing_trials = 9;
  r.packing_fire_iterations = 12345;
  r.coordination_by_wall = {4.0, 5.5, 6.1};
  r.broken_tension = 2;
  r.broken_shear = 1;
  r.steps = 12000;
  r.failed_step = -1;
  r.dt = 1e-7;
  r.dt_critical = 3e-7;
  r.wall_s = 0.25;
  r.work_input = 1.0;
  r.kinetic_energy = 0.1;
  r.strain_energy = 0.7;
  r.curve.time = {0.0, 1e-4, 2e-4};
  r.curve.displacement = {0.0, 1e-5, 2e-5};
  r.curve.force = {0.0, 7e3, 1.5e4};
  r.curve.stress = {0.0, 1e6, 2.1e6};
  r.curve.strain = {0.0, 1.5e-3, 3e-3};
  r.breaks = {{100, 1e-5, dem::BreakMode::Tension, 3, {0.1, 0.2, 0.3}},
              {200, 2e-5, dem::BreakMode::Shear, 1, {0.4, 0.5, 0.6}},
              {300, 3e-5, dem::BreakMode::Tension, 4, {0.7, 0.8, 0.9}}};
  r.radius = {1e-3, 1.1e-3, 0.9e-3, 1.2e-3};
  r.snapshots = {snapshot(0, 0.0, 0.0), snapshot(6000, 6e-4, 1e-3)};
  return r;
}

const char* kConfig = "[scene]\nkind = \"compression\"\n# ice, 冰\n[material]\nyoung = 1.0e9\n";

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Enough of XML for a generated file: tags nest and close, attribute quotes pair up.
bool well_formed(const std::string& x) {
  std::vector<std::string> open;
  for (size_t i = x.find('<'); i != std::string::npos; i = x.find('<', i + 1)) {
    const size_t j = x.find('>', i);
    if (j == std::string::npos) return false;
    const std::string tag = x.substr(i + 1, j - i - 1);
    if (std::count(tag.begin(), tag.end(), '"') % 2) return false;
    if (tag.empty() || tag[0] == '?' || tag[0] == '!') continue;
    if (tag[0] == '/') {
      if (open.empty() || open.back() != tag.substr(1)) return false;
      open.pop_back();
    } else if (tag.back() != '/') {
      open.push_back(tag.substr(0, tag.find_first_of(" \t\n")));
    }
  }
  return open.empty();
}

bool on_path(const std::string& tool) {
  return std::system(("command -v " + tool + " >/dev/null 2>&1").c_str()) == 0;
}

// Runs a Python check script with the first interpreter that has h5py (Debian's python3-h5py,
// or one on PATH). Returns the exit status, or kNoH5py when no interpreter has it.
constexpr int kNoH5py = 77;
int run_h5py(const std::string& script, const std::string& args) {
  int rc = kNoH5py;
  for (std::string py : {"/usr/bin/python3", "python3"}) {
    rc = std::system((py + " " + script + " " + args + " 2>&1").c_str());
    rc = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    if (rc != kNoH5py && rc != 127) return rc;  // 127: no such interpreter
  }
  return kNoH5py;
}

}  // namespace

TEST_F(ResultFile, RoundTrip) {
  const dem::Result r = synthetic_result();
  const std::string path = file("result.h5");
  io::write_result_file(path, r, kConfig);

  const io::ResultFileSummary file = io::read_result_summary(path);
  const dem::Result& s = file.result;
  EXPECT_EQ(s.scene, "compression");
  EXPECT_EQ(s.status, dem::Status::Ok);
  EXPECT_EQ(s.message, "");
  EXPECT_DOUBLE_EQ(s.peak_stress, r.peak_stress);
  EXPECT_DOUBLE_EQ(s.peak_force, r.peak_force);
  EXPECT_DOUBLE_EQ(s.strain_at_peak, r.strain_at_peak);
  EXPECT_DOUBLE_EQ(s.deflection_at_peak, r.deflection_at_peak);
  EXPECT_DOUBLE_EQ(s.modulus, r.modulus);
  EXPECT_EQ(file.modulus_unit, "Pa");
  EXPECT_EQ(s.particles, 4);
  EXPECT_EQ(s.bonds, 5);
  EXPECT_EQ(s.broken_tension, 2);
  EXPECT_EQ(s.broken_shear, 1);
  EXPECT_EQ(s.steps, 12000);
  EXPECT_EQ(s.failed_step, -1);
  EXPECT_DOUBLE_EQ(s.dt, r.dt);
  EXPECT_DOUBLE_EQ(s.dt_critical, r.dt_critical);
  EXPECT_DOUBLE_EQ(s.wall_s, r.wall_s);
  EXPECT_DOUBLE_EQ(s.strain_energy, r.strain_energy);
  EXPECT_EQ(file.snapshots, 2);

  EXPECT_EQ(io::read_string(path, "/config_toml"), kConfig);
  EXPECT_EQ(io::read_doubles(path, "/curve/time_s"), r.curve.time);
  EXPECT_EQ(io::read_doubles(path, "/curve/displacement_m"), r.curve.displacement);
  EXPECT_EQ(io::read_doubles(path, "/curve/force_N"), r.curve.force);
  EXPECT_EQ(io::read_doubles(path, "/curve/stress_Pa"), r.curve.stress);
  EXPECT_EQ(io::read_doubles(path, "/curve/strain"), r.curve.strain);

  EXPECT_EQ(io::read_int64s(path, "/breaks/step"), (std::vector<std::int64_t>{100, 200, 300}));
  EXPECT_EQ(io::read_int64s(path, "/breaks/mode"), (std::vector<std::int64_t>{0, 1, 0}));
  EXPECT_EQ(io::read_int64s(path, "/breaks/bond"), (std::vector<std::int64_t>{3, 1, 4}));
  EXPECT_EQ(io::read_doubles(path, "/breaks/time_s"), (std::vector<double>{1e-5, 2e-5, 3e-5}));
  EXPECT_FALSE(io::read_attribute_string(path, "/breaks/mode", "legend").empty());
  std::vector<hsize_t> dims;
  const std::vector<double> where = io::read_doubles(path, "/breaks/position_m", &dims);
  EXPECT_EQ(dims, (std::vector<hsize_t>{3, 3}));
  EXPECT_DOUBLE_EQ(where[3 * 1 + 2], 0.6);

  // The packing group: fill, bonds per sphere, wall layers and the packing bisection.
  EXPECT_EQ(io::read_attribute_int(path, "/summary", "broken_shear_softened"), 1);
  EXPECT_DOUBLE_EQ(io::read_attribute_double(path, "/packing", "porosity"), 0.37);
  EXPECT_DOUBLE_EQ(io::read_attribute_double(path, "/packing", "coordination"), 2.5);
  EXPECT_DOUBLE_EQ(io::read_attribute_double(path, "/packing", "solid_fraction"), 0.63);
  EXPECT_DOUBLE_EQ(io::read_attribute_double(path, "/packing", "interior_solid_fraction"), 0.645);
  EXPECT_DOUBLE_EQ(io::read_attribute_double(path, "/packing", "draw_fraction"), 0.6305);
  EXPECT_EQ(io::read_attribute_int(path, "/packing", "trials"), 9);
  EXPECT_EQ(io::read_attribute_int(path, "/packing", "fire_iterations"), 12345);
  EXPECT_EQ(io::read_doubles(path, "/packing/coordination_by_wall_distance"),
            r.coordination_by_wall);

  EXPECT_EQ(io::read_doubles(path, "/particles/radius_m"), r.radius);
  for (int i = 0; i < 2; ++i) {
    const std::string g = "/snapshots/" + io::snapshot_name(i);
    const dem::Snapshot& snap = r.snapshots[i];
    EXPECT_EQ(io::read_attribute_int(path, g, "step"), snap.step);
    EXPECT_DOUBLE_EQ(io::read_attribute_double(path, g, "time_s"), snap.time);
    const std::vector<double> x = io::read_doubles(path, g + "/position_m", &dims);
    ASSERT_EQ(dims, (std::vector<hsize_t>{4, 3}));
    const std::vector<double> v = io::read_doubles(path, g + "/velocity_m_s", &dims);
    ASSERT_EQ(dims, (std::vector<hsize_t>{4, 3}));
    for (int p = 0; p < 4; ++p)
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(x[3 * p + k], snap.position[p][k]);
        EXPECT_EQ(v[3 * p + k], snap.velocity[p][k]);
      }
    EXPECT_EQ(io::read_doubles(path, g + "/damage"), snap.damage);
  }
  EXPECT_EQ(io::snapshot_name(1), "000001");
}

TEST_F(ResultFile, EmptyResultGivesZeroLengthDatasets) {
  const std::string path = file("empty.h5");
  io::write_result_file(path, dem::Result{}, "");
  EXPECT_EQ(io::read_result_summary(path).result.status, dem::Status::Refused);
  EXPECT_EQ(io::read_string(path, "/config_toml"), "");
  for (const char* d :
       {"/curve/time_s", "/curve/displacement_m", "/curve/force_N", "/curve/stress_Pa",
        "/curve/strain", "/breaks/time_s", "/particles/radius_m"})
    EXPECT_TRUE(io::read_doubles(path, d).empty()) << d;
  for (const char* d : {"/breaks/step", "/breaks/mode", "/breaks/bond"})
    EXPECT_TRUE(io::read_int64s(path, d).empty()) << d;
  std::vector<hsize_t> dims;
  io::read_doubles(path, "/breaks/position_m", &dims);
  EXPECT_EQ(dims, (std::vector<hsize_t>{0, 3}));
  EXPECT_TRUE(io::has_object(path, "/snapshots"));
  EXPECT_EQ(io::read_result_summary(path).snapshots, 0);
  // No snapshots: no XDMF index.
  EXPECT_EQ(listing(), std::vector<std::string>{"empty.h5"});
}

TEST_F(ResultFile, XdmfIndexesTheSnapshots) {
  const std::string path = file("run.h5");
  io::write_result_file(path, synthetic_result(), kConfig);
  const std::string xmf = file("run.xmf");
  ASSERT_TRUE(fs::exists(xmf));
  EXPECT_EQ(listing(), (std::vector<std::string>{"run.h5", "run.xmf"}));
  const std::string x = slurp(xmf);
  EXPECT_TRUE(well_formed(x)) << x;
  EXPECT_NE(x.find("CollectionType=\"Temporal\""), std::string::npos);
  EXPECT_NE(x.find("TopologyType=\"Polyvertex\""), std::string::npos);
  EXPECT_NE(x.find("<Time Value=\"0.00059999999999999995\"/>"), std::string::npos) << x;

  // Every heavy-data reference names the .h5 by its bare file name and an existing dataset of
  // the declared shape.
  const std::regex item(
      "<DataItem Dimensions=\"([0-9 ]+)\"[^>]*Format=\"HDF\">([^:<]+):([^<]+)</DataItem>");
  int items = 0;
  for (std::sregex_iterator m(x.begin(), x.end(), item), end; m != end; ++m, ++items) {
    EXPECT_EQ((*m)[2], "run.h5");
    const std::string dataset = (*m)[3];
    ASSERT_TRUE(io::has_object(path, dataset)) << dataset;
    std::vector<hsize_t> dims;
    io::read_doubles(path, dataset, &dims);
    std::string shape;
    for (hsize_t d : dims) {
      if (!shape.empty()) shape += ' ';
      shape += std::to_string(d);
    }
    EXPECT_EQ((*m)[1], shape) << dataset;
  }
  EXPECT_EQ(items, 2 * 4);  // position, velocity, damage, radius per frame
  for (const char* name : {"velocity", "damage", "radius"})
    EXPECT_NE(x.find("Attribute Name=\"" + std::string(name) + "\""), std::string::npos);

  if (on_path("xmllint")) {
    EXPECT_EQ(std::system(("xmllint --noout " + xmf + " 2>/dev/null").c_str()), 0);
  }

  // A later run at the same path without snapshots must not leave a stale index.
  io::write_result_file(path, dem::Result{}, "");
  EXPECT_FALSE(fs::exists(xmf));
}

TEST_F(ResultFile, H5dumpReadsIt) {
  if (!on_path("h5dump")) GTEST_SKIP() << "h5dump not on PATH";
  const std::string path = file("dump.h5");
  io::write_result_file(path, synthetic_result(), kConfig);
  EXPECT_EQ(std::system(("h5dump -H " + path + " >/dev/null 2>&1").c_str()), 0);
}

TEST_F(ResultFile, H5pyReadsIt) {
  const std::string path = file("py.h5");
  io::write_result_file(path, synthetic_result(), kConfig);
  const std::string script = file("check.py");
  std::ofstream(script) << R"(import sys
try:
    import h5py
except ImportError:
    sys.exit(77)
f = h5py.File(sys.argv[1], "r")
assert f["curve/force_N"].shape == (3,)
assert f["breaks/position_m"].shape == (3, 3)
assert f["breaks/mode"].dtype == "int8"
assert f["snapshots/000001/position_m"].shape == (4, 3)
assert f["snapshots/000001"].attrs["step"] == 6000
s = f["summary"].attrs
assert s["status"] == sys.argv[2], s["status"]
assert abs(s["peak_stress_Pa"] - 2.1e6) < 1e-6
cfg = f["config_toml"][()]
cfg = cfg.decode() if isinstance(cfg, bytes) else cfg
assert "young = 1.0e9" in cfg and "\u51b0" in cfg
)";
  const int rc = run_h5py(script, path + " " + dem::to_string(dem::Status::Ok));
  if (rc == kNoH5py) GTEST_SKIP() << "no python3 with h5py";
  EXPECT_EQ(rc, 0);
}

TEST_F(ResultFile, FailedWriteLeavesNothingBehind) {
  // Into a missing directory.
  const std::string missing = file("no/such/dir/result.h5");
  try {
    io::write_result_file(missing, synthetic_result(), kConfig);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }

  // Midway: the summary is written before the curve's lengths are found to disagree.
  const std::string path = file("result.h5");
  dem::Result bad = synthetic_result();
  bad.curve.force.pop_back();
  try {
    io::write_result_file(path, bad, kConfig);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("curve.force"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(listing().empty());

  // A failed rewrite keeps the previous complete file (and its index) intact.
  io::write_result_file(path, synthetic_result(), kConfig);
  bad = synthetic_result();
  bad.peak_stress = 9.9e9;
  bad.snapshots[1].damage.pop_back();
  EXPECT_THROW(io::write_result_file(path, bad, kConfig), std::runtime_error);
  EXPECT_EQ(listing(), (std::vector<std::string>{"result.h5", "result.xmf"}));
  EXPECT_DOUBLE_EQ(io::read_result_summary(path).result.peak_stress, 2.1e6);
}

TEST_F(ResultFile, ReadersNameThePath) {
  const std::string path = file("absent.h5");
  try {
    io::read_result_summary(path);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  io::write_result_file(path, dem::Result{}, "");
  EXPECT_THROW(io::read_doubles(path, "/curve/nothing"), std::runtime_error);
  EXPECT_THROW(io::read_doubles(path, "/config_toml"), std::runtime_error);  // text, not numbers
}

// Forward runs go side by side, and so do their result files.
TEST_F(ResultFile, ConcurrentWritersToDistinctFiles) {
  auto name = [](int w, int k) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "w%d_%d.h5", w, k);
    return std::string(buf);
  };
  std::vector<std::thread> writers;
  for (int w = 0; w < 4; ++w)
    writers.emplace_back([this, w, name] {
      dem::Result r = synthetic_result();
      for (int k = 0; k < 3; ++k) {
        r.peak_stress = 1e6 * (10 * w + k);
        io::write_result_file(file(name(w, k)), r, kConfig);
      }
    });
  for (std::thread& t : writers) t.join();
  for (int w = 0; w < 4; ++w)
    for (int k = 0; k < 3; ++k) {
      const std::string path = file(name(w, k));
      EXPECT_DOUBLE_EQ(io::read_result_summary(path).result.peak_stress, 1e6 * (10 * w + k));
      EXPECT_EQ(io::read_doubles(path, "/particles/radius_m").size(), 4u);
    }
  EXPECT_EQ(listing().size(), 4u * 3u * 2u);  // .h5 and .xmf each, no temporaries
}
