// Typed edits of a parsed run configuration: a calibration point's bond parameters and the
// fields a forward task or a validation variant changes after it (time-step fraction, seed,
// jitter, loading speeds, particle diameter, particle modulus). The scene files are parsed once
// (calibrate/dem/dem_forward.h); every run after that is such an edit of the parsed structs.
//
// Each value is written the way its `--set` key converts (io::to_si of the file value), and
// set_strings() prints the same edit as those keys with the shortest decimals that read back
// exactly, so `icedem run <base> --set ...` runs the same bits as the calibration's own run.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "calibrate/problem/parameters.h"
#include "io/config.h"

namespace cal {

// The tests of a calibration: the two every calibration runs, and the confined compression prism
// (a compression scene with servo side walls, docs/model.md 5.8) of a sigma_confined target.
enum class SceneKind { Compression, Bending, Confined };
inline constexpr SceneKind kSceneKinds[] = {SceneKind::Compression, SceneKind::Bending};
// "compression" | "bending" | "confined": the scene's name in messages.
const char* scene_name(SceneKind s);
// The scene key and table of the scene's run file: "compression" for the confined prism.
const char* scene_section(SceneKind s);

// The shortest decimal that reads back as exactly v ("0.74", "0.22734510928347001").
std::string round_trip(double v);

// The point's bond parameters in m, converted as material.sigma_n_MPa, material.sigma_s_MPa and
// material.mu_b convert.
void set_point(dem::Material& m, const Point& p);
// "material.sigma_n_MPa=...", "material.sigma_s_MPa=...", "material.mu_b=..." for p.
std::vector<std::string> point_set_strings(const Point& p);

// What a run changes after the point; an absent field keeps the base's value. The scene
// fields (speeds, diameter) are the scene's the edit is applied to.
struct SceneEdit {
  std::optional<double> dt_fraction;      // run.dt_fraction [-]
  std::optional<double> E_GPa;            // material.E_GPa [GPa]
  std::optional<double> position_jitter;  // imperfections.position_jitter [fraction of D]
  std::optional<std::uint64_t> seed;      // imperfections.seed
  std::optional<double> loading_speed;    // <scene>.loading_speed_m_s [m/s]
  std::optional<double> approach_speed;   // <scene>.approach_speed_m_s [m/s]
  std::optional<double> diameter_mm;      // <scene>.diameter_mm [mm]
};

// e written into c (then the scene's diameter resolved as the reader resolves it). Unchecked:
// io::check_config judges the result.
void apply(const SceneEdit& e, io::RunConfig& c);

// The `--set` strings of e for a run of `scene`, in the order above.
std::vector<std::string> set_strings(const SceneEdit& e, SceneKind scene);

// a, then the strings of b that a lacks: one list for both scenes' runs (a section a scene does
// not use is read and ignored by `icedem run`).
std::vector<std::string> merged(std::vector<std::string> a, const std::vector<std::string>& b);

}  // namespace cal
