#include "apps/table_options.h"

#include <filesystem>

#include "apps/commands.h"
#include "apps/common.h"
#include "calibrate/workflow/calibration_config.h"

namespace app {

void add_table_options(CLI::App* cmd, TableArgs& a) {
  cmd->add_option(
      "--calibration", a.calibration,
      "Calibration file for scenes, overrides, constraint and bounds (examples/calibrate.toml)");
  cmd->add_option("--constraint", a.constraint,
                  "alpha=VALUE (tabulate mu_b) or mu_b=VALUE (tabulate alpha); default: alpha=1 on "
                  "lattices, mu_b=0 on random packings");
  cmd->add_option("--range", a.range, "Range of the tabulated parameter, LOWER,UPPER")
      ->delimiter(',');
  cmd->add_option(
         "--reference-sigma-n", a.reference_sigma_n,
         "sigma_n^b of the table [MPa] (default: invert, from the pairs; table, the calibration's "
         "initial sigma_n)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--compression", a.compression, "Base compression run file");
  cmd->add_option("--bending", a.bending, "Base bending run file");
  cmd->add_option("--set", a.set,
                  "Override a key of both run files: section.key=value (repeatable)");
  add_section_option(cmd, a.section);
  cmd->add_option("--realizations", a.realizations,
                  "Each forward pair the mean over N samples, seeds seed, seed + 1, ... (random "
                  "packings or imperfections)")
      ->check(CLI::Range(1, 1000));
}

namespace {

// The calibration with the flags on top, the constraint from --constraint.
void apply_flags(const TableArgs& a, const std::string& command, const TableRules& rules,
                 cal::CalibrationConfig& c) {
  if (!a.calibration.empty()) c = cal::load_calibration(a.calibration);
  if (c.sigma_confined_MPa > 0)
    throw Exit(kExitBadInput, command + ": " + a.calibration +
                                  ": targets.sigma_confined_MPa: " + rules.confined_target);
  if (!a.compression.empty()) c.compression = std::filesystem::absolute(a.compression).string();
  if (!a.bending.empty()) c.bending = std::filesystem::absolute(a.bending).string();
  c.set.insert(c.set.end(), a.set.begin(), a.set.end());
  if (!a.section.empty()) c.section = a.section;
  if (a.realizations > 0) c.realizations = a.realizations;
  if (a.constraint.empty()) return;
  const auto eq = a.constraint.find('=');
  const std::string name = a.constraint.substr(0, eq);
  if (name != "alpha" && name != "mu_b")
    throw Exit(kExitBadInput,
               command + ": --constraint " + a.constraint + ": expected alpha=VALUE or mu_b=VALUE");
  c.fix = *cal::parse_fix(name);
  c.fix_value = eq == std::string::npos ? (name == "alpha" ? 1.0 : 0.0)
                                        : std::stod(a.constraint.substr(eq + 1));
}

}  // namespace

void load_table_setup(const TableArgs& a, const std::string& command, const TableRules& rules,
                      TableSetup& s) {
  cal::CalibrationConfig& c = s.c;
  const auto make = [&] { return rules.make ? rules.make(c) : cal::make_forward(c); };
  try {
    apply_flags(a, command, rules, c);
    // The scene files are parsed once: here when "auto" needs their packings, else below.
    if (c.fix == cal::Fix::Auto) {
      s.forward.emplace(make());
      cal::resolve_constraint(c, *s.forward);
    }
    if (c.fix == cal::Fix::None && !rules.free_allowed)
      throw Exit(kExitBadInput,
                 command +
                     ": a pair (sigma_c, sigma_f) fixes two unknowns: give --constraint "
                     "alpha=V or mu_b=V" +
                     rules.free_hint);
    if (!s.forward) s.forward.emplace(make());
  } catch (const io::ConfigError& e) {
    throw Exit(kExitBadInput, command + ": " + e.what());
  } catch (const std::invalid_argument&) {
    throw Exit(kExitBadInput,
               command + ": --constraint " + a.constraint + ": the value is not a number");
  }
  // The tabulated parameter is the one the constraint leaves free.
  cal::TableGrid& g = s.grid;
  g.shape = c.fix == cal::Fix::Alpha ? cal::Param::MuB : cal::Param::Alpha;
  g.fixed_value = c.fix_value;
  const cal::ParamEntry& range = g.shape == cal::Param::MuB ? c.mu_b : c.alpha;
  g.lower = range.lower;
  g.upper = range.upper;
  if (!a.range.empty()) {
    if (a.range.size() != 2)
      throw Exit(kExitBadInput, command + ": --range takes two numbers, LOWER,UPPER");
    g.lower = a.range[0], g.upper = a.range[1];
  }
  g.points = a.points;
  try {
    g.validate();
  } catch (const std::invalid_argument& e) {
    throw Exit(kExitBadInput, command + ": " + std::string(e.what()));
  }
}

}  // namespace app
