// The summary `icedem run` prints (io/result_text.h), written from the output schema: every field
// whose row names a summary line shows as "label value unit" when it has a value, and only then;
// the lines are the ones a user reads, in their order. The expected lines are written here from
// the members, not from the table, so a wrong label, unit factor or line fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <string>

#include "io/result_fields.h"
#include "io/result_text.h"

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A run with every summary field its own value.
dem::Result distinct_run(const std::string& scene) {
  dem::Result r;
  r.scene = scene;
  r.status = dem::Status::Ok;
  r.peak_stress = 2.5e6, r.peak_force = 1.25e4, r.strain_at_peak = 0.003125;
  r.deflection_at_peak = 4.5e-4, r.modulus = 1.5e9, r.sample_modulus = 1.75e9;
  r.particles = 375, r.bonds = 1722;
  r.broken_tension = 114, r.broken_shear = 969;
  r.steps = 6401, r.dt = 4e-6, r.dt_critical = 5e-6, r.wall_s = 0.75;
  r.span = 0.4, r.span_requested = 0.41;
  r.max_horizontal_reaction_fraction = 0.0125, r.max_transverse_reaction_fraction = 0.0025;
  r.breaks_before_peak = 672, r.tension_zone_break_fraction = 0.875;
  r.breaks_near_platens = 81, r.breaks_near_platens_before_peak = 74;
  r.confining_stress_at_peak = 2.5e6, r.confining_target_at_peak = 2.75e6, r.servo_error = 0.002;
  r.message = "a note", r.warning = "a warning";
  return r;
}

TEST(ResultText, CompressionIsTheLinesAUserReads) {
  const std::string want =
      "compression: ok\n"
      "  sigma_c          2.5 MPa, P_max 1.25e+04 N\n"
      "  strain at peak   0.003125\n"
      "  modulus          1.5 GPa, inside the sample 1.75 GPa\n"
      "  particles        375, bonds 1722\n"
      "  broken tension   114, shear 969\n"
      "  steps            6401, dt 4e-06 s, critical 5e-06 s, dt / critical 0.80, wall 0.75 s\n"
      "  breaks to peak   672, in the tension zone 0.88 of them, near a platen 81, of those to "
      "peak 74\n"
      "  reaction across  0.0125 of P_max, across 0.0025 of P_max\n"
      "  confinement      2.5 MPa, target 2.75 MPa, servo error 0.002\n"
      "  note             a note\n"
      "  WARNING          a warning\n";
  EXPECT_EQ(io::result_text(distinct_run("compression")), want);
}

TEST(ResultText, BendingHasItsOwnWordsAndFields) {
  dem::Result r = distinct_run("bending");
  r.confining_stress_at_peak = r.confining_target_at_peak = r.servo_error = kNaN;
  r.message.clear(), r.warning.clear();
  const std::string want =
      "bending: ok\n"
      "  sigma_f          2.5 MPa, P_max 1.25e+04 N\n"
      "  peak deflection  0.45 mm\n"
      "  E_flex           1.5 GPa\n"
      "  particles        375, bonds 1722\n"
      "  broken tension   114, shear 969\n"
      "  steps            6401, dt 4e-06 s, critical 5e-06 s, dt / critical 0.80, wall 0.75 s\n"
      "  span             400 mm, asked 410 mm\n"
      "  breaks to peak   672, in the tension zone 0.88 of them\n"
      "  reaction along   0.0125 of P_max, across 0.0025 of P_max\n";
  EXPECT_EQ(io::result_text(r), want);
}

// "label value" heading a line, or ", label value" after another.
bool shows(const std::string& text, std::string_view label, const std::string& value) {
  std::string head = "  " + std::string(label);
  head.resize(std::max<std::size_t>(head.size() + 2, 19), ' ');
  return text.find("\n" + head + value) != std::string::npos ||
         text.find(", " + std::string(label) + " " + value) != std::string::npos;
}

// The table drives the text: each field a row puts in the summary is there with its value, in
// both scenes, and none without one.
TEST(ResultText, EverySummaryFieldWithAValueIsThere) {
  for (const char* scene : {"compression", "bending"}) {
    const dem::Result r = distinct_run(scene);
    const std::string text = io::result_text(r);
    int shown = 0;
    for (const io::ResultField& f : io::result_fields()) {
      const std::string v = io::summary_value(f, r);
      if (!f.text.in_summary()) {
        EXPECT_EQ(v, "") << f.key;
        continue;
      }
      // distinct_run gives every field a value: only another scene's are without one.
      const auto other = [&](io::FieldScene fs) {
        return fs != io::FieldScene::Any &&
               (fs == io::FieldScene::Compression) != (r.scene == "compression");
      };
      EXPECT_EQ(v.empty(), other(f.scene) || other(f.text.scene)) << f.key << " in " << scene;
      if (v.empty()) continue;
      ++shown;
      if (f.text.line == io::SummaryLine::Title)
        EXPECT_NE(text.find(v), std::string::npos) << f.key;
      else
        EXPECT_TRUE(shows(text, io::summary_label(f, r), v)) << f.key << " in\n" << text;
    }
    EXPECT_GE(shown, 25) << scene;
    // Short: one line per summary line at most.
    EXPECT_LE(std::count(text.begin(), text.end(), '\n'),
              static_cast<long>(io::SummaryLine::Warning));
  }
}

TEST(ResultText, AFieldWithoutAValueIsLeftOut) {
  dem::Result r = distinct_run("compression");
  r.confining_stress_at_peak = r.confining_target_at_peak = r.servo_error = kNaN;
  r.dt_critical = 0;  // no critical step: no ratio either
  r.message.clear();
  const std::string text = io::result_text(r);
  for (const char* absent : {"confinement", "target", "servo error", "note", "dt / critical"})
    EXPECT_EQ(text.find(absent), std::string::npos) << absent << " in\n" << text;
  EXPECT_NE(text.find("critical 0 s"), std::string::npos) << text;  // a value, if a poor one
  EXPECT_EQ(text.find("span"), std::string::npos) << text;          // a bending field
}

}  // namespace
