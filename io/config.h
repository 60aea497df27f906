// Run configuration from TOML: one file per run (examples/compression.toml, bending.toml).
//
// The dem/ parameter structs own every default (member initialisers); this module owns only the
// mapping between TOML keys and struct fields. One descriptor table per struct (config.cpp, rows
// of io/schema.h) names each key, its member, its file unit, its allowed range (kDem: the range
// dem::range_of() holds for the member) and a one-line doc; reading, writing
// (to_toml), the list of known keys and the example files all come from it, so no key list is
// written twice. Units: the file carries MPa, GPa and mm (the unit is in the key name); the
// structs are SI. The conversion is a decimal shift done in one place, so "228.6" mm becomes
// exactly the double nearest to 0.2286 m (the default's literal), and a configuration read from
// a file round-trips through to_toml() exactly.
//
// Errors (ConfigError) name the file, the key, the value and the allowed range. Like pbrt, every
// key that is not consumed is an error (with the closest known key suggested), so a misspelt key
// fails loudly instead of silently taking a default. Checks, in order: unknown keys (all listed
// at once), then per key the type and the range in file units, then the dem validate()
// functions (cross-field rules such as span < length), their SI field names translated back to
// TOML keys. Both scene sections are checked when present; only the one named by `scene` is
// used, and an absent section or key takes the struct default.
#pragma once

#include <toml++/toml.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "dem/params.h"
#include "io/schema.h"

namespace io {

struct RunConfig {
  std::string scene_name = "compression";  // "compression" | "bending"; follows `scene`
  dem::Scene scene;                        // the active scene's geometry and loading
  dem::Material material;
  dem::RunOptions run;
};

// Field-by-field equality over every described field (exact for doubles).
bool operator==(const RunConfig& a, const RunConfig& b);

// The default configuration of a scene ("compression" | "bending"); throws std::invalid_argument
// for another name.
RunConfig default_config(const std::string& scene_name);

// Reads and parses a TOML file. A missing file or a syntax error (with line:column) is a
// ConfigError.
toml::table read_toml_file(const std::string& path);

// Applies "section.key=value" (or "scene=bending") to t. The value is parsed as a TOML value
// (0.5, true, "x", [1, 2]); a bare word that is not valid TOML (local) is taken as a string.
// An unknown key is a ConfigError naming `source` and the key, with close matches listed.
// Types and ranges are checked later, by parse_config.
void apply_override(toml::table& t, const std::string& assignment,
                    const std::string& source = "--set");

// Sets a known dotted key ("run.dt_fraction", "scene") to a copy of value, creating the section
// if needed; used by parameter sweeps. An unknown key is a ConfigError.
void set_value(toml::table& t, const std::string& dotted_key, const toml::node& value);

// Builds and validates a RunConfig; `file` names the input in error messages.
RunConfig parse_config(const toml::table& t, const std::string& file);

// Checks a configuration edited in code (a calibration point, a seed, a validation variant
// written into the parsed structs) as parse_config checks a file: every value in its key's range
// in the file's unit, then dem's validate(). A ConfigError names `source`, the key, the value and
// the allowed range, as parse_config names an override's source.
void check_config(const RunConfig& c, const std::string& source);

// read_toml_file + apply_override for each override (source "--set") + parse_config. An error in
// an overridden value names "--set" instead of the file.
RunConfig load_config(const std::string& path, const std::vector<std::string>& overrides = {});

// Every key of every section with its resolved value and a comment (meaning, unit, allowed
// range); the inactive scene's section is written with its defaults. Throws std::out_of_range
// for a value TOML cannot hold (seed above 2^63 - 1).
// Round trip: parse_config(to_toml(c)) == c exactly for every c that was read from TOML (and
// every default). A value set in code may have no exact double in the file's unit (a double
// in MPa cannot hold every double in Pa); it then reads back one or two ulps off.
std::string to_toml(const RunConfig& c);

// c as to_toml(c) reads back: c itself for a configuration read from TOML, else the nearest
// configuration that a file can hold. Simulate as_written(c) when a result file's resolved
// configuration must reproduce the run bit for bit. Validates like parse_config.
RunConfig as_written(const RunConfig& c);

// Every key as markdown tables, one per section (docs/reference.md).
std::string run_reference();

// All known dotted keys in file order, "scene" last: "material.E_GPa", ..., "scene".
std::vector<std::string> known_keys();
bool is_known_key(const std::string& dotted);
// Why a dotted key is not a run-configuration key: "unknown key (did you mean run.damping?)",
// the keys of its section, or the sections.
std::string unknown_key_detail(const std::string& dotted);

// The section rules of compression.section and bending.section, in enum order, and the two
// overrides ("compression.section=R", "bending.section=R") that put one rule in both scenes:
// what `--section R` and a calibration's scenes.section apply.
std::vector<std::string> section_rule_names();
std::vector<std::string> section_overrides(const std::string& rule);
// compression.spheres_across and bending.spheres_across = n (h / D of both tests); none for 0.
std::vector<std::string> resolution_overrides(double n);
// The scene's sample is a random packing (lattice = "random"), not HCP or FCC.
bool is_random_packing(const RunConfig& c);
// A scene whose seed draws another sample: a random packing, or a lattice with imperfections
// (what realizations need; a perfect lattice repeats itself exactly).
bool seed_varies_sample(const RunConfig& c);

namespace detail {
// Self-check of the descriptor tables against dem's validate(), for tests: every default inside
// its key range, every validate() error mapping back to its key, and no key range stricter than
// validate() (looser is fine: validate() runs after it). Empty when all is well.
std::vector<std::string> descriptor_problems();
}  // namespace detail

}  // namespace io
