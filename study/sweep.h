// Parameter sweeps: the sweep file (TOML) and its expansion into run points.
//
// A sweep names the scenes to run, a base configuration per scene (a run file, an inline table,
// or both) and axes over any run-configuration keys; the product of the axes is run once per
// scene. Everything is checked before any run starts: unknown keys (in the sweep file and on the
// axes), empty axes, malformed ranges, repeated values, and every expanded point through
// io::parse_config (types, ranges, cross-field rules), so a bad value fails here with the file,
// the key and the line instead of an hour into a study. Errors are io::ConfigError.
//
// File layout (examples/paper_study.toml has every option):
//   [sweep]  name = "..."  scenes = ["compression", "bending"]  realizations = 1
//   [base]   compression = "compression.toml"          # a run file, relative to the sweep file
//   [base.bending]                                     # or a table: an optional `file` plus
//   file = "bending.toml"                              # run-file sections that override it
//   bending = { diameter_mm = 30.0 }
//   [set]    "run.dt_fraction" = 0.8                   # overrides for every scene
//   [axes]   "material.sigma_n_MPa" = [0.1, 0.5, 1.0]  # a list
//            "material.mu_b" = { from = 0.0, to = 0.3, steps = 4 }                 # linear
//            "run.dt_fraction" = { from = 0.2, to = 0.8, steps = 3, scale = "log" }  # log
// A key is written dotted in quotes or nested (`[axes.material] mu_b = [...]`). Axes keep their
// file order: the first varies slowest. Run k is point k / n_scenes of scene k % n_scenes, so the
// two tests of one parameter set sit side by side and their costs interleave (a fair ETA).
//
// The fingerprint hashes the expanded runs (every resolved key of every run, comments and
// layout ignored): editing a comment keeps it, changing a value, an axis or a base file does not.
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "io/config.h"

namespace study {

// One value on an axis, as the sweep file wrote it (an integer stays an integer).
using AxisValue = std::variant<std::int64_t, double, bool, std::string>;
std::string to_text(const AxisValue& v);  // 0.25, 3, true, "hcp"

struct Axis {
  std::string key;  // dotted run-configuration key, e.g. "material.mu_b"
  std::vector<AxisValue> values;
};

struct RunPoint {
  std::size_t index = 0;            // stable run index: point * scenes + scene
  std::size_t point = 0;            // parameter set, shared by the scenes
  std::size_t scene = 0;            // index into Sweep::scenes
  std::vector<std::size_t> choice;  // value index on each axis
  io::RunConfig config;             // resolved and validated
};

struct Sweep {
  std::string file;  // the sweep file, for messages
  std::string text;  // its text, stored in the output table
  std::string name;
  std::vector<std::string> scenes;  // "compression" | "bending", in file order
  int realizations = 1;             // sweep.realizations: the last axis is then the seed
  std::vector<io::RunConfig> base;  // per scene: the base configuration before the axes
  std::vector<Axis> axes;           // in file order, the first varying slowest
  std::vector<RunPoint> runs;       // the product, by index
  std::string fingerprint;          // "sweep1-<16 hex>-<runs>"

  std::size_t points() const { return scenes.empty() ? 0 : runs.size() / scenes.size(); }
};

// Reads, expands and validates a sweep file; throws io::ConfigError (a dem::ParameterError as
// one naming the file). A non-empty section rule
// is added to [set] for both scenes (compression.section and bending.section), replacing the
// file's own.
Sweep load_sweep(const std::string& path, const std::string& section = "");
// The same from a parsed table; `file` names it in messages and anchors relative base paths.
Sweep parse_sweep(const toml::table& t, const std::string& file, const std::string& text = "");

// The values of one axis entry (a list or a range table); `key` names it in messages.
std::vector<AxisValue> expand_axis(const toml::node& n, const std::string& file,
                                   const std::string& key);

// The sweep file's own keys as markdown tables (docs/reference.md); [set] and [axes] take run
// configuration keys.
std::string sweep_reference();

// The unit of a configuration key, from its suffix ("sigma_n_MPa" -> "MPa"); "" if none.
std::string key_unit(const std::string& dotted_key);

}  // namespace study
