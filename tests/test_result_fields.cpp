// The output schema of a forward run (io/result_fields.h) against dem::Result itself: the JSON of
// `icedem run --json` carries every JSON field, in the contract's order, with the member's value in
// its key's unit; the result file keeps every file field under its SI name and reads it back bit
// for bit; the sweep table's result columns are the ones its files were written with. The expected
// values are written here from the members, not from the table, so a wrong getter, unit factor,
// name or order fails.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <limits>

#include "dem/simulate.h"
#include "io/config.h"
#include "io/hdf5_file.h"
#include "io/result_fields.h"
#include "io/result_file.h"

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The contract of `icedem run --json`, from the members: keys, order, units, null in the scene a
// key does not belong to.
io::Json expected_json(const dem::Result& r) {
  const bool comp = r.scene == "compression", bend = r.scene == "bending";
  io::Json j;
  j.add("scene", r.scene)
      .add("status", dem::to_string(r.status))
      .add("peak_stress_MPa", r.peak_stress / 1e6)
      .add("peak_force_N", r.peak_force)
      .add("strain_at_peak", r.strain_at_peak)
      .add("deflection_at_peak_mm", r.deflection_at_peak * 1e3)
      .add("modulus_GPa", r.modulus / 1e9)
      .add("sample_modulus_GPa", comp ? r.sample_modulus / 1e9 : kNaN)
      .add("section", r.section)
      .add("section_width_mm", r.section_width * 1e3)
      .add("section_height_mm", r.section_height * 1e3)
      .add("loading_speed_m_s", r.loading_speed)
      .add("approach_speed_m_s", r.approach_speed)
      .add("particles", r.particles)
      .add("bonds", r.bonds)
      .add("porosity", r.porosity)
      .add("coordination", r.coordination)
      .add("fabric_anisotropy", r.fabric_anisotropy)
      .add("coordination_by_wall_distance", r.coordination_by_wall)
      .add("solid_fraction", r.solid_fraction)
      .add("interior_solid_fraction", r.interior_solid_fraction)
      .add("packing_draw_fraction", r.packing_draw_fraction)
      .add("packing_trials", r.packing_trials)
      .add("packing_fire_iterations", r.packing_fire_iterations)
      .add("broken_tension", r.broken_tension)
      .add("broken_shear", r.broken_shear)
      .add("broken_shear_softened", r.broken_shear_softened)
      .add("steps", static_cast<long long>(r.steps))
      .add("dt_s", r.dt)
      .add("dt_critical_s", r.dt_critical)
      .add("wall_s", r.wall_s)
      .add("failed_step", static_cast<long long>(r.failed_step))
      .add("message", r.message)
      .add("contact_lost_step", static_cast<long long>(r.contact_lost_step))
      .add("warning", r.warning)
      .add("softening_step", static_cast<long long>(r.softening_step))
      .add("softening_speed_m_s", r.softening_speed)
      .add("span_mm", bend ? r.span * 1e3 : kNaN)
      .add("span_requested_mm", bend ? r.span_requested * 1e3 : kNaN)
      .add("max_horizontal_reaction_fraction", r.max_horizontal_reaction_fraction)
      .add("max_transverse_reaction_fraction", r.max_transverse_reaction_fraction)
      .add("breaks_before_peak", r.breaks_before_peak)
      .add("tension_zone_break_fraction", r.tension_zone_break_fraction);
  if (comp)
    j.add("breaks_near_platens", r.breaks_near_platens)
        .add("breaks_near_platens_before_peak", r.breaks_near_platens_before_peak);
  else
    j.raw("breaks_near_platens", "null").raw("breaks_near_platens_before_peak", "null");
  j.add("confining_stress_at_peak_MPa", r.confining_stress_at_peak / 1e6)
      .add("confining_target_at_peak_MPa", r.confining_target_at_peak / 1e6)
      .add("servo_error", r.servo_error);
  return j;
}

// A result whose every reported member holds a value of its own, so that two swapped getters
// cannot agree.
dem::Result distinct_result(const std::string& scene) {
  double x = 0;
  const auto next = [&x] { return x += 1.0 / 3.0 + 0.017; };
  int n = 0;
  const auto count = [&n] { return n += 7; };
  dem::Result r;
  r.scene = scene;
  r.status = dem::Status::NoPeak;
  r.message = "no peak by the step limit";
  r.warning = "suspect";
  r.section = "envelope";
  r.failed_step = count(), r.contact_lost_step = count(), r.softening_step = count();
  for (double* v : {&r.peak_force,
                    &r.peak_stress,
                    &r.strain_at_peak,
                    &r.deflection_at_peak,
                    &r.modulus,
                    &r.sample_modulus,
                    &r.span,
                    &r.span_requested,
                    &r.max_horizontal_reaction_fraction,
                    &r.max_transverse_reaction_fraction,
                    &r.tension_zone_break_fraction,
                    &r.section_width,
                    &r.section_height,
                    &r.loading_speed,
                    &r.approach_speed,
                    &r.softening_speed,
                    &r.confining_stress_at_peak,
                    &r.confining_target_at_peak,
                    &r.servo_error,
                    &r.porosity,
                    &r.coordination,
                    &r.fabric_anisotropy,
                    &r.solid_fraction,
                    &r.interior_solid_fraction,
                    &r.packing_draw_fraction,
                    &r.dt,
                    &r.dt_critical,
                    &r.wall_s,
                    &r.work_input,
                    &r.kinetic_energy,
                    &r.strain_energy})
    *v = next();
  for (int* v : {&r.breaks_before_peak, &r.breaks_near_platens_before_peak, &r.breaks_near_platens,
                 &r.particles, &r.bonds, &r.packing_trials, &r.broken_tension, &r.broken_shear,
                 &r.broken_shear_softened})
    *v = count();
  r.packing_fire_iterations = 1234567890123LL;
  r.steps = 9876543210LL;
  r.coordination_by_wall = {next(), next(), next()};
  return r;
}

dem::Result run_example(const std::string& name) {
  const io::RunConfig c =
      io::load_config(std::string(ICEDEM_SOURCE_DIR) + "/examples/" + name + ".toml", {});
  return dem::simulate(c.scene, c.material, c.run);
}

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

TEST(ResultFields, JsonCarriesEveryJsonFieldWithTheMembersValue) {
  for (const std::string scene : {"compression", "bending"}) {
    const dem::Result r = distinct_result(scene);
    EXPECT_EQ(io::result_fields_json(r).str(), expected_json(r).str()) << scene;
  }
}

TEST(ResultFields, JsonOfSmallRunsIsTheContract) {
  for (const std::string name : {"compression", "bending"}) {
    const dem::Result r = run_example(name);
    ASSERT_EQ(r.scene, name);
    EXPECT_EQ(io::result_fields_json(r).str(), expected_json(r).str()) << name;
  }
}

// Every JSON field of the table is a key of the JSON, and nothing else is.
TEST(ResultFields, EveryJsonFieldIsAKey) {
  const std::string j = io::result_fields_json(distinct_result("bending")).str();
  std::size_t keys = 0;
  for (const io::ResultField& f : io::result_fields()) {
    if (!f.carried_by(io::kJson)) continue;
    ++keys;
    EXPECT_NE(j.find("\"" + std::string(f.key) + "\": "), std::string::npos) << f.key;
  }
  EXPECT_EQ(std::count(j.begin(), j.end(), ':'), static_cast<std::ptrdiff_t>(keys));
}

class ResultFieldsFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("icedem_result_fields_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// The result file's attributes under the names its readers know, SI, from the members.
TEST_F(ResultFieldsFile, KeepsEveryFileFieldUnderItsName) {
  const dem::Result r = distinct_result("bending");
  const std::string path = file("names.h5");
  io::write_result_file(path, r, "");
  const auto f64 = [&](const char* group, const char* name, double want) {
    EXPECT_TRUE(same_bits(io::read_attribute_double(path, group, name), want)) << name;
  };
  const auto i64 = [&](const char* group, const char* name, std::int64_t want) {
    EXPECT_EQ(io::read_attribute_int(path, group, name), want) << name;
  };
  const auto str = [&](const char* name, const std::string& want) {
    EXPECT_EQ(io::read_attribute_string(path, "/summary", name), want) << name;
  };
  str("scene", "bending"), str("status", "no_peak"), str("message", r.message);
  str("warning", r.warning), str("section", "envelope"), str("modulus_unit", "N/m");
  f64("/summary", "peak_stress_Pa", r.peak_stress), f64("/summary", "peak_force_N", r.peak_force);
  f64("/summary", "strain_at_peak", r.strain_at_peak);
  f64("/summary", "deflection_at_peak_m", r.deflection_at_peak);
  f64("/summary", "modulus", r.modulus), f64("/summary", "sample_modulus_Pa", r.sample_modulus);
  f64("/summary", "section_width_m", r.section_width);
  f64("/summary", "section_height_m", r.section_height);
  f64("/summary", "loading_speed_m_s", r.loading_speed);
  f64("/summary", "approach_speed_m_s", r.approach_speed);
  f64("/summary", "confining_stress_at_peak_Pa", r.confining_stress_at_peak);
  f64("/summary", "confining_target_at_peak_Pa", r.confining_target_at_peak);
  f64("/summary", "servo_error", r.servo_error), f64("/summary", "dt_s", r.dt);
  f64("/summary", "dt_critical_s", r.dt_critical), f64("/summary", "wall_s", r.wall_s);
  f64("/summary", "work_input_J", r.work_input);
  f64("/summary", "kinetic_energy_J", r.kinetic_energy);
  f64("/summary", "strain_energy_J", r.strain_energy);
  i64("/summary", "particles", r.particles), i64("/summary", "bonds", r.bonds);
  i64("/summary", "broken_tension", r.broken_tension);
  i64("/summary", "broken_shear", r.broken_shear);
  i64("/summary", "broken_shear_softened", r.broken_shear_softened);
  i64("/summary", "steps", r.steps), i64("/summary", "failed_step", r.failed_step);
  i64("/summary", "contact_lost_step", r.contact_lost_step);
  f64("/packing", "porosity", r.porosity), f64("/packing", "coordination", r.coordination);
  f64("/packing", "fabric_anisotropy", r.fabric_anisotropy);
  f64("/packing", "solid_fraction", r.solid_fraction);
  f64("/packing", "interior_solid_fraction", r.interior_solid_fraction);
  f64("/packing", "draw_fraction", r.packing_draw_fraction);
  i64("/packing", "trials", r.packing_trials);
  i64("/packing", "fire_iterations", r.packing_fire_iterations);
  EXPECT_EQ(io::read_doubles(path, "/packing/coordination_by_wall_distance"),
            r.coordination_by_wall);
  // 33 attributes of /summary and 8 of /packing: none more than the names above.
  EXPECT_EQ(io::h5::attribute_names(io::h5::open_group(io::h5::open_file(path), "summary")).size(),
            33u);
  EXPECT_EQ(io::h5::attribute_names(io::h5::open_group(io::h5::open_file(path), "packing")).size(),
            8u);
}

// How many file fields of `read` hold the bits of `written` (NaN included); all of them fail
// the test otherwise.
std::size_t compare_file_fields(const dem::Result& written, const dem::Result& read) {
  std::size_t compared = 0;
  for (const io::ResultField& f : io::result_fields()) {
    if (!f.carried_by(io::kResultFile) || !f.access.set) continue;
    ++compared;
    const io::FieldValue want = f.access.get(written), got = f.access.get(read);
    if (const auto* w = std::get_if<double>(&want))
      EXPECT_TRUE(same_bits(*w, std::get<double>(got))) << f.key;
    else
      EXPECT_EQ(want, got) << f.key;
  }
  return compared;
}

// Written and read back, every file field with a reader holds the same bits (NaN included).
TEST_F(ResultFieldsFile, RoundTripsEveryFieldBitForBit) {
  dem::Result r = distinct_result("compression");
  r.solid_fraction = kNaN;  // a lattice's
  const std::string path = file("round_trip.h5");
  io::write_result_file(path, r, "");
  const io::ResultFileSummary s = io::read_result_summary(path);
  EXPECT_EQ(s.modulus_unit, "Pa");
  EXPECT_EQ(compare_file_fields(r, s.result), 41u);
  // The members themselves, not only through the getters.
  EXPECT_EQ(s.result.status, dem::Status::NoPeak);
  EXPECT_TRUE(same_bits(s.result.peak_stress, r.peak_stress));
  EXPECT_TRUE(std::isnan(s.result.solid_fraction));
  EXPECT_EQ(s.result.packing_fire_iterations, r.packing_fire_iterations);
  EXPECT_EQ(s.result.coordination_by_wall, r.coordination_by_wall);
  // Not in the file: left at their defaults.
  EXPECT_EQ(s.result.span, 0);
  EXPECT_EQ(s.result.breaks_near_platens, 0);
}

// The same for a small run of each scene, as `icedem run --out` writes it.
TEST_F(ResultFieldsFile, RoundTripsASmallRunBitForBit) {
  for (const std::string name : {"compression", "bending"}) {
    const dem::Result r = run_example(name);
    const std::string path = file(name + ".h5");
    io::write_result_file(path, r, "");
    const io::ResultFileSummary s = io::read_result_summary(path);
    EXPECT_EQ(compare_file_fields(r, s.result), 41u) << name;
    EXPECT_EQ(s.modulus_unit, name == "compression" ? "Pa" : "N/m");
  }
}

TEST_F(ResultFieldsFile, ABadStatusIsAnErrorNamingTheFile) {
  const std::string path = file("bad_status.h5");
  io::write_result_file(path, distinct_result("compression"), "");
  {
    io::h5::Handle f = io::h5::open_file(path, true);
    io::h5::Handle g = io::h5::open_group(f, "summary");
    H5Adelete(g, "status");
    io::h5::write_attr_str(g, "status", "fine");
  }
  try {
    io::read_result_summary(path);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("\"fine\""), std::string::npos) << e.what();
  }
}

// The sweep table's result columns, as its files have them (resuming compares the columns).
TEST(ResultFields, SweepColumnsAreTheTablesFileFormat) {
  const std::vector<std::string> names = {
      "status",        "message",     "sigma_MPa",      "peak_force_N", "strain_at_peak",
      "deflection_mm", "modulus_GPa", "broken_tension", "broken_shear", "particles",
      "bonds",         "steps",       "dt_s",           "failed_step",  "contact_lost_step",
      "wall_s"};
  const std::vector<std::string> units = {"", "", "MPa", "N", "",  "mm", "GPa", "",
                                          "", "", "",    "",  "s", "",   "",    "s"};
  const auto cols = io::sweep_result_columns();
  ASSERT_EQ(cols.size(), names.size());
  for (std::size_t i = 0; i < cols.size(); ++i) {
    EXPECT_EQ(cols[i].name, names[i]);
    EXPECT_EQ(io::unit_name(cols[i].field->unit), units[i]) << names[i];
    // A sweep cell is never null.
    EXPECT_EQ(cols[i].field->scene, io::FieldScene::Any) << names[i];
  }
  // Its value is the field's in the key's unit: sigma_MPa is the peak stress in MPa.
  const dem::Result r = distinct_result("bending");
  EXPECT_EQ(std::get<double>(*io::key_value(*cols[2].field, r)), r.peak_stress / 1e6);
  EXPECT_EQ(std::get<double>(*io::key_value(*cols[5].field, r)), r.deflection_at_peak * 1e3);
}

}  // namespace
