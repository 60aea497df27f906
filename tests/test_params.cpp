// Parameter validation (dem/params.h): every bad value is rejected before a run starts, and the
// ParameterError names the field, carries the offending value and states the allowed range.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "dem/params.h"

namespace {

using dem::BendingScene;
using dem::CompressionScene;
using dem::Material;
using dem::ParameterError;
using dem::RunOptions;

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

// Runs validate() and returns the error; fails the test if nothing was thrown.
template <class T>
ParameterError expect_rejected(const T& config, const std::string& field, double value) {
  try {
    config.validate();
  } catch (const ParameterError& e) {
    EXPECT_EQ(e.field, field);
    if (std::isnan(value))
      EXPECT_TRUE(std::isnan(e.value)) << field;
    else
      EXPECT_EQ(e.value, value) << field;
    const std::string range = e.range.text();
    EXPECT_FALSE(range.empty()) << field;
    // The message a user sees names all three.
    const std::string what = e.what();
    EXPECT_NE(what.find(field), std::string::npos) << what;
    EXPECT_NE(what.find(range), std::string::npos) << what;
    return e;
  }
  ADD_FAILURE() << field << " = " << value << " was accepted";
  return ParameterError(field, value, dem::Range{});
}

TEST(Params, DefaultsAreValid) {
  EXPECT_NO_THROW(Material{}.validate());
  EXPECT_NO_THROW(CompressionScene{}.validate());
  EXPECT_NO_THROW(BendingScene{}.validate());
  EXPECT_NO_THROW(RunOptions{}.validate());
}

TEST(Params, DefaultsAreTable1) {
  const Material m;
  EXPECT_EQ(m.youngs_modulus, 1.0e9);
  EXPECT_EQ(m.density, 920.0);
  EXPECT_EQ(m.sigma_n, 0.74e6);
  EXPECT_EQ(m.sigma_s, 0.37e6);
  EXPECT_EQ(m.ks_over_kn, 0.5);
  EXPECT_EQ(m.kns_over_kn, 0.5);
  EXPECT_EQ(m.mu_b, 0.0);
  EXPECT_EQ(m.mu, 0.1);
  EXPECT_EQ(m.mu_wall, 0.1);
  EXPECT_EQ(CompressionScene{}.diameter, 0.020);
  EXPECT_EQ(BendingScene{}.diameter, 0.016);
  EXPECT_EQ(RunOptions{}.local_damping, 0.7);
}

TEST(Params, MaterialRejectsBadValues) {
  struct Case {
    const char* field;
    double Material::*member;
    double value;
  };
  const std::vector<Case> cases = {
      {"youngs_modulus", &Material::youngs_modulus, 0},
      {"youngs_modulus", &Material::youngs_modulus, -1e9},
      {"youngs_modulus", &Material::youngs_modulus, kInf},
      {"density", &Material::density, -920},
      {"density", &Material::density, 0},
      {"sigma_n", &Material::sigma_n, 0},
      {"sigma_n", &Material::sigma_n, -1},
      {"sigma_s", &Material::sigma_s, 0},
      {"sigma_s", &Material::sigma_s, -0.37e6},
      {"mu_b", &Material::mu_b, -0.1},
      {"mu", &Material::mu, -0.1},
      {"mu_wall", &Material::mu_wall, -0.01},
      {"ks_over_kn", &Material::ks_over_kn, 0},
      {"ks_over_kn", &Material::ks_over_kn, -0.5},
      {"kns_over_kn", &Material::kns_over_kn, 0},
      {"kns_over_kn", &Material::kns_over_kn, -0.5},
      {"wall_kn_factor", &Material::wall_kn_factor, 0},
      {"position_jitter", &Material::position_jitter, -0.01},
      {"weibull_modulus", &Material::weibull_modulus, -2},
  };
  for (const Case& c : cases) {
    Material m;
    m.*c.member = c.value;
    expect_rejected(m, c.field, c.value);
  }
}

// NaN compares false with everything: every real-valued field must still reject it.
TEST(Params, EveryRealFieldRejectsNaN) {
  const std::vector<std::pair<const char*, double Material::*>> material = {
      {"youngs_modulus", &Material::youngs_modulus},
      {"density", &Material::density},
      {"sigma_n", &Material::sigma_n},
      {"sigma_s", &Material::sigma_s},
      {"mu_b", &Material::mu_b},
      {"mu", &Material::mu},
      {"mu_wall", &Material::mu_wall},
      {"ks_over_kn", &Material::ks_over_kn},
      {"kns_over_kn", &Material::kns_over_kn},
      {"wall_kn_factor", &Material::wall_kn_factor},
      {"position_jitter", &Material::position_jitter},
      {"weibull_modulus", &Material::weibull_modulus},
  };
  for (const auto& [field, member] : material) {
    Material m;
    m.*member = kNaN;
    expect_rejected(m, field, kNaN);
  }
  const std::vector<std::pair<const char*, double CompressionScene::*>> compression = {
      {"diameter", &CompressionScene::diameter},
      {"a1", &CompressionScene::a1},
      {"a2", &CompressionScene::a2},
      {"height", &CompressionScene::height},
      {"loading_speed", &CompressionScene::loading_speed},
  };
  for (const auto& [field, member] : compression) {
    CompressionScene c;
    c.*member = kNaN;
    expect_rejected(c, field, kNaN);
  }
  const std::vector<std::pair<const char*, double BendingScene::*>> bending = {
      {"diameter", &BendingScene::diameter},
      {"width", &BendingScene::width},
      {"height", &BendingScene::height},
      {"length", &BendingScene::length},
      {"span", &BendingScene::span},
      {"support_radius", &BendingScene::support_radius},
      {"nose_radius", &BendingScene::nose_radius},
      {"loading_speed", &BendingScene::loading_speed},
  };
  for (const auto& [field, member] : bending) {
    BendingScene b;
    b.*member = kNaN;
    expect_rejected(b, field, kNaN);
  }
  const std::vector<std::pair<const char*, double RunOptions::*>> run = {
      {"dt_fraction", &RunOptions::dt_fraction},
      {"local_damping", &RunOptions::local_damping},
      {"viscous_damping", &RunOptions::viscous_damping},
      {"stop_fraction", &RunOptions::stop_fraction},
      {"stop_hold_periods", &RunOptions::stop_hold_periods},
      {"max_displacement", &RunOptions::max_displacement},
      {"runaway_speed_factor", &RunOptions::runaway_speed_factor},
  };
  for (const auto& [field, member] : run) {
    RunOptions o;
    o.*member = kNaN;
    expect_rejected(o, field, kNaN);
  }
}

TEST(Params, ScenesRejectNegativeSizes) {
  {
    CompressionScene c;
    c.diameter = -0.02;
    expect_rejected(c, "diameter", -0.02);
    c = {};
    c.diameter = 0;
    expect_rejected(c, "diameter", 0);
    c = {};
    c.height = -0.1;
    expect_rejected(c, "height", -0.1);
    c = {};
    c.a1 = -0.1;
    expect_rejected(c, "a1", -0.1);
    c = {};
    c.loading_speed = 0;
    expect_rejected(c, "loading_speed", 0);
  }
  {
    BendingScene b;
    b.diameter = -0.016;
    expect_rejected(b, "diameter", -0.016);
    b = {};
    b.support_radius = -0.01;
    expect_rejected(b, "support_radius", -0.01);
    b = {};
    b.nose_radius = 0;
    expect_rejected(b, "nose_radius", 0);
    b = {};
    b.span = b.length;  // the supports must lie under the beam
    expect_rejected(b, "span", b.length);
    b = {};
    b.width = -0.05;
    expect_rejected(b, "width", -0.05);
  }
}

TEST(Params, ScenesRejectAbsurdParticleCounts) {
  CompressionScene c;
  c.diameter = 1e-4;  // ~ 2e9 spheres in the default box
  expect_rejected(c, "diameter", 1e-4);
}

TEST(Params, RunOptionsRejectBadValues) {
  RunOptions o;
  o.dt_fraction = 0;
  expect_rejected(o, "dt_fraction", 0);
  o = {};
  o.dt_fraction = 1.5;  // above the critical step only when forced
  const ParameterError e = expect_rejected(o, "dt_fraction", 1.5);
  EXPECT_NE(std::string(e.what()).find("allow_overcritical"), std::string::npos) << e.what();
  o.allow_overcritical = true;
  EXPECT_NO_THROW(o.validate());
  o = {};
  o.local_damping = 1.0;
  expect_rejected(o, "local_damping", 1.0);
  o = {};
  o.local_damping = -0.1;
  expect_rejected(o, "local_damping", -0.1);
  o = {};
  o.stop_fraction = 0;
  expect_rejected(o, "stop_fraction", 0);
  o = {};
  o.max_steps = 0;
  expect_rejected(o, "max_steps", 0);
  o = {};
  o.curve_every = 0;
  expect_rejected(o, "curve_every", 0);
  o = {};
  o.check_every = 0;
  expect_rejected(o, "check_every", 0);
}

TEST(Params, ErrorCarriesFieldValueRange) {
  const ParameterError e("sigma_n", -3.5, dem::gt(0).in("Pa"));
  EXPECT_EQ(e.field, "sigma_n");
  EXPECT_EQ(e.value, -3.5);
  EXPECT_EQ(e.range.lo, 0);
  EXPECT_FALSE(e.range.lo_closed);
  EXPECT_EQ(e.range.unit, "Pa");
  EXPECT_EQ(e.range.text(), "> 0 Pa");
  const std::string what = e.what();
  EXPECT_NE(what.find("sigma_n"), std::string::npos);
  EXPECT_NE(what.find("-3.5"), std::string::npos);
  EXPECT_NE(what.find("> 0 Pa"), std::string::npos);
  // A ParameterError is an invalid_argument, so generic handlers catch it.
  EXPECT_THROW(throw e, std::invalid_argument);
}

}  // namespace
