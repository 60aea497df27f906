// `icedem calibrate [FILE.toml] [--target bohai-mean|bohai-max] [--sigma-c MPa] [--sigma-f MPa]
// [--ratio R] [--sigma-confined MPa [--confined FILE]] [--ice ...] [--constraint
// alpha=1|mu_b=V|none] [--method M] [--json] [--validate]
// [--posterior] [--out FILE.h5]`: bond parameters that reproduce target strengths, their
// sensitivity and uncertainty (with --posterior their posterior,
// calibrate/workflow/calibration_posterior.h), the journal and result in HDF5 (by default a file
// named after the targets, cal::default_result_stem()), and (with --validate) forward-validated
// errors. The work is calibrate/ (cal::calibrate, calibrate/workflow/calibration_result.h); this
// file maps options and prints. Under mpirun the forward runs go to the ranks (apps/over_ranks.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>

#include "apps/commands.h"
#include "apps/common.h"
#include "apps/exit_codes.h"
#include "apps/over_ranks.h"
#include "calibrate/problem/report_text.h"
#include "calibrate/workflow/calibration_problem.h"
#include "calibrate/workflow/response_table_file.h"
#include "datasets/errors.h"
#include "datasets/ice_targets.h"
#include "io/json.h"
#include "io/output_lock.h"
#include "io/table_file.h"
#include "parallel/launcher.h"

namespace app {

namespace {

// The calibration ran but did not reach its targets (unreachable or out of budget); the JSON
// says why. Distinct from bad input (2) and divergence (3).
constexpr int kExitNotReached = 4;

struct CalibrateArgs {
  std::string file;
  std::string section;
  std::string target;
  double sigma_c = 0, sigma_f = 0, ratio = 0;
  double sigma_confined = 0;  // --sigma-confined
  double modulus = 0;         // --modulus-GPa
  bool ice = false;
  double temperature = -5, salinity = 4, strain_rate = 1e-3;
  std::string ice_type = "granular";
  std::string constraint;
  std::string method, start;
  int max_evaluations = 0;
  double tolerance = 0, scatter = 0;
  int threads = 0;
  std::string compression, bending, confined;
  std::vector<std::string> set;
  std::vector<double> replicas;
  double spheres_across = -1;  // -1: the file's
  int realizations = 0;        // 0: the file's
  std::string out;             // unless out_option was given: named by default_result_stem()
  CLI::Option* out_option = nullptr;
  bool restart = false;
  bool validate = false;
  bool posterior = false;
  bool no_sensitivity = false;
  bool json = false;
  bool quiet = false;
  bool print_config = false;
  std::string table;  // --table: start at this response table's answer
  RankOptions ranks;  // under mpirun
};

// "a (default), b, c": the choices with the default marked, for the help.
std::string names_with_default(const std::vector<std::string>& names, const std::string& def) {
  std::string out;
  for (const std::string& n : names)
    out += (out.empty() ? "" : ", ") + n + (n == def ? " (default)" : "");
  return out;
}

// --method: the schema's method.name. Another name fails as in a file: after the keys the schema
// checks before method.name, with the schema's message.
cal::Method method_flag(const std::string& name, const cal::CalibrationConfig& c) {
  if (const auto m = cal::parse_method(name)) return *m;
  const auto fields = cal::calibration_fields();
  const auto at = std::find_if(fields.begin(), fields.end(), [](const auto& f) {
    return f.section == "method" && f.key == "name";
  });
  io::check_fields(fields.first(static_cast<std::size_t>(at - fields.begin())), c, c.file);
  throw io::ConfigError(c.file, "method.name",
                        "method.name = " + io::toml_quote(name) +
                            " is not allowed (allowed: " + io::names_text(cal::kMethodNames) + ")");
}

void apply_constraint(cal::CalibrationConfig& c, const std::string& text) {
  if (text.empty()) return;
  const auto eq = text.find('=');
  const std::string name = text.substr(0, eq);
  if (name != "alpha" && name != "mu_b" && name != "none")
    throw Exit(kExitBadInput, "calibrate: --constraint " + text +
                                  ": expected alpha=VALUE, mu_b=VALUE or none (e.g. alpha=1)");
  c.fix = *cal::parse_fix(name);
  if (c.fix == cal::Fix::None) return;
  if (eq == std::string::npos) {
    c.fix_value = c.fix == cal::Fix::Alpha ? 1.0 : 0.0;
    return;
  }
  try {
    size_t used = 0;
    c.fix_value = std::stod(text.substr(eq + 1), &used);
    if (used != text.size() - eq - 1) throw std::invalid_argument("trailing text");
  } catch (const std::exception&) {
    throw Exit(kExitBadInput, "calibrate: --constraint " + text + ": the value is not a number");
  }
}

cal::CalibrationConfig resolve_config(const CalibrateArgs& a) {
  cal::CalibrationConfig c;
  if (!a.file.empty()) c = cal::load_calibration(a.file);
  // Command-line targets replace the file's: a dataset name resets explicit values.
  if (!a.target.empty()) {
    c.dataset = a.target;
    c.sigma_c_MPa = c.sigma_f_MPa = c.ratio = c.sigma_confined_MPa = 0;
  }
  if (a.ice) {
    datasets::IceDescription d;
    d.temperature_C = a.temperature;
    d.salinity_ppt = a.salinity;
    d.strain_rate_1_s = a.strain_rate;
    try {
      d.ice_type = datasets::parse_ice_type(a.ice_type);
      const datasets::IceTargets t = datasets::ice_targets(d);
      c.dataset.clear();
      c.sigma_c_MPa = t.sigma_c_MPa;
      c.sigma_f_MPa = t.sigma_f_MPa;
      c.ratio = 0;
    } catch (const datasets::RangeError& e) {
      throw Exit(kExitBadInput, std::string("calibrate: --ice: ") + e.what());
    } catch (const std::invalid_argument& e) {
      throw Exit(kExitBadInput, std::string("calibrate: --ice: ") + e.what());
    }
  }
  if (a.sigma_c > 0) c.sigma_c_MPa = a.sigma_c;
  if (a.sigma_f > 0) c.sigma_f_MPa = a.sigma_f;
  if (a.ratio > 0) c.ratio = a.ratio;
  if (a.sigma_confined > 0) c.sigma_confined_MPa = a.sigma_confined;
  if (a.modulus > 0) c.modulus_GPa = a.modulus;
  apply_constraint(c, a.constraint);
  if (!a.start.empty()) c.start = *cal::parse_start(a.start);  // CLI11 checked the name
  if (a.max_evaluations > 0) c.max_evaluations = a.max_evaluations;
  if (a.tolerance > 0) c.rel_tolerance = a.tolerance;
  if (a.scatter > 0) c.scatter = a.scatter;
  if (a.threads > 0) c.threads = a.threads;
  if (a.no_sensitivity) c.sensitivity = false;
  // Scene files from the command line are relative to the working directory.
  if (!a.compression.empty()) c.compression = std::filesystem::absolute(a.compression).string();
  if (!a.bending.empty()) c.bending = std::filesystem::absolute(a.bending).string();
  if (!a.confined.empty()) {
    // The confined scene is read only for its target: a file without one would go unchecked.
    if (!(c.sigma_confined_MPa > 0))
      throw Exit(kExitBadInput, "calibrate: --confined " + a.confined +
                                    ": no confined target to run it for (give --sigma-confined)");
    if (!std::filesystem::is_regular_file(a.confined))
      throw Exit(kExitBadInput, "calibrate: --confined " + a.confined + ": no such file");
    c.confined = std::filesystem::absolute(a.confined).string();
  }
  c.set.insert(c.set.end(), a.set.begin(), a.set.end());
  if (!a.section.empty()) c.section = a.section;
  if (!a.replicas.empty()) c.replica_dt_fractions = a.replicas;
  if (a.spheres_across >= 0) c.spheres_across = a.spheres_across;
  if (a.realizations > 0) c.realizations = a.realizations;
  const std::string file = c.file;
  c.file = file.empty() ? "command line" : file + " (with the command line)";
  if (!a.method.empty()) c.method = method_flag(a.method, c);
  c.validate();
  c.file = file;
  return c;
}

// The problem as every rank loads it (cal::load_problem; an io::ConfigError is bad input,
// apps/exit_codes.h). Each run of an ensemble evaluation is printed as it ends, by rank 0 only:
// under mpirun the ranks run them.
cal::Problem load_problem(const CalibrateArgs& a) {
  const bool speak = !a.quiet && parallel::launched_rank() <= 0;
  auto say = [speak](const std::string& line) {
    if (speak) std::fprintf(stderr, "calibrate: %s\n", line.c_str());
  };
  cal::Problem p =
      cal::load_problem(resolve_config(a), say, stderr_scene_packing("calibrate", a.quiet));
  if (speak) p.forward->set_run_progress(say);
  // An io::ConfigError is bad input (apps/exit_codes.h): another kind, damage, other scenes.
  if (!a.table.empty()) cal::start_from_table(p, cal::read_response_table(a.table), a.table);
  return p;
}

// The journal: --out, or the default name (cal::open_journal).
std::unique_ptr<cal::JournalFile> open_journal(const CalibrateArgs& a, const cal::Problem& p,
                                               const cal::CalibrationLog& log) {
  const bool given = a.out_option && a.out_option->count() > 0;
  if (given && a.out.empty()) return nullptr;
  return io::opened_output("calibrate: --out", [&] {
    return cal::open_journal(p, {a.out, !given, a.restart, ""}, log);
  });
}

// Everything after loading: journal, calibration and result file (cal::solve), output.
// executor: where the forward runs go (empty: threads of this process).
void solve(const CalibrateArgs& a, const cal::Problem& p, const cal::BatchExecutor& executor) {
  auto log = [&](const std::string& line) {
    if (!a.quiet) std::fprintf(stderr, "calibrate: %s\n", line.c_str());
  };
  const std::unique_ptr<cal::JournalFile> journal = open_journal(a, p, log);
  // An io::ConfigError is bad input (apps/exit_codes.h).
  const cal::CalibrationResult result =
      cal::solve(p, journal.get(), {a.validate, a.posterior}, log, executor);
  const cal::CalibrationOutcome& r = result.outcome;
  if (a.json) std::printf("%s\n", cal::result_json(result).str().c_str());
  if (r.status == cal::Verdict::NotIdentifiable && !result.posterior)
    throw Exit(kExitBadInput, "calibrate: " + r.fit.identifiability);
  if (!a.json) std::fputs(cal::result_report(result).c_str(), stdout);
  // A problem with no point fit (constraint none) is answered by its posterior: the ridge.
  if (!r.feasible && !(result.posterior && r.status == cal::Verdict::NotIdentifiable))
    throw Exit(kExitNotReached,
               "calibrate: targets not reached (" + cal::to_string(r.status) + "): " + r.reason);
}

void print_config(const CalibrateArgs& a) {
  // The resolved calibration file (every key, its value and a comment), nothing run; an
  // io::ConfigError is bad input (apps/exit_codes.h).
  cal::CalibrationConfig c = resolve_config(a);
  cal::resolve_constraint(c);  // "auto" after every scene override is in
  cal::resolve_method(c);
  std::fputs(cal::to_toml(c).c_str(), stdout);
}

void calibrate_command(const CalibrateArgs& a) {
  if (over_ranks("calibrate")) {
    if (a.print_config) {
      // Nothing to run: rank 0 prints, the others need not even start MPI.
      if (parallel::launched_rank() == 0) print_config(a);
      return;
    }
    std::optional<cal::Problem> p;
    run_over_ranks(
        "calibrate", a.ranks, a.quiet,
        [&]() -> const cal::DemForward& {
          p.emplace(load_problem(a));
          return *p->forward;
        },
        [&](const cal::BatchExecutor& executor) { solve(a, *p, executor); });
    return;
  }
  if (a.print_config) return print_config(a);
  solve(a, load_problem(a), {});
}

// The targets: a dataset, values, a modulus or the generic ice relations.
void add_target_options(CLI::App* cmd, CalibrateArgs* a) {
  cmd->add_option(
         "--target", a->target,
         "Field statistics: bohai-mean or bohai-max (bohai-max pairs the largest sigma_c with the "
         "largest sigma_f of different specimens: it describes no single ice)")
      ->check(CLI::IsMember({"bohai-mean", "bohai-max"}));
  cmd->add_option("--sigma-c", a->sigma_c, "Target compressive strength [MPa]")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--sigma-f", a->sigma_f, "Target flexural strength [MPa]")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--ratio", a->ratio, "Target sigma_c / sigma_f")->check(CLI::PositiveNumber);
  cmd->add_option("--sigma-confined", a->sigma_confined,
                  "Target axial strength of the confined prism (--confined) [MPa]: with --sigma-c "
                  "and --sigma-f it fixes sigma_n^b, alpha and mu_b together (constraint none, "
                  "method " +
                      std::string(cal::method_defaults::kThreeTargetMethod) +
                      " unless another is given)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--modulus-GPa", a->modulus,
                  "Target compression modulus [GPa], gauged inside the sample: the particle E is "
                  "fitted to it first, then the strengths at that E")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--ice", a->ice,
                "Targets from the generic ice relations (icedem ice) at --temperature, --salinity, "
                "--strain-rate, --ice-type");
  cmd->add_option("--temperature", a->temperature, "With --ice: ice temperature [C]")
      ->capture_default_str();
  cmd->add_option("--salinity", a->salinity, "With --ice: bulk salinity [ppt]")
      ->capture_default_str();
  cmd->add_option("--strain-rate", a->strain_rate, "With --ice: strain rate [1/s]")
      ->capture_default_str();
  cmd->add_option("--ice-type", a->ice_type,
                  "With --ice: granular, horizontal-columnar, vertical-columnar")
      ->capture_default_str();
}

// The constraint and the search; the defaults in the help are the calibration file's.
void add_method_options(CLI::App* cmd, CalibrateArgs* a) {
  cmd->add_option("--constraint", a->constraint,
                  "Fix one unknown (docs/model.md 9): alpha=VALUE, mu_b=VALUE, or none (default: "
                  "alpha=1 on lattices, mu_b=0 on random packings)");
  const cal::CalibrationConfig d;
  cmd->add_option("--method", a->method,
                  names_with_default(cal::calibration_methods(), cal::to_string(d.method)));
  const std::vector<std::string> starts(cal::kStartNames.begin(), cal::kStartNames.end());
  cmd->add_option("--start", a->start,
                  "Start of the optimiser: " + names_with_default(starts, cal::to_string(d.start)))
      ->check(CLI::IsMember(starts));
  cmd->add_option("--max-evaluations", a->max_evaluations,
                  "Budget of forward pairs (default " + std::to_string(d.max_evaluations) + ")")
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--tolerance", a->tolerance,
                  "Relative error to reach on every target (default " +
                      io::number_text(d.rel_tolerance) + ")")
      ->check(CLI::Range(1e-6, 0.99));
  cmd->add_option(
         "--scatter", a->scatter,
         "Relative 1-sigma scatter of the targets (default " + io::number_text(d.scatter) + ")")
      ->check(CLI::PositiveNumber);
  cmd->add_option(
         "--threads", a->threads,
         "Points side by side in difference stencils (default " + std::to_string(d.threads) + ")")
      ->check(CLI::Range(1, 64));
}

// The scenes every point runs.
void add_scene_options(CLI::App* cmd, CalibrateArgs* a) {
  cmd->add_option("--compression", a->compression,
                  "Base compression run file (default examples/compression.toml)");
  cmd->add_option("--bending", a->bending, "Base bending run file (default examples/bending.toml)");
  cmd->add_option("--confined", a->confined,
                  "Base confined compression run file, for --sigma-confined (default "
                  "examples/confined.toml)");
  cmd->add_option(
      "--set", a->set,
      "Override a key of the run files (both tests, and the confined one): section.key=value "
      "(repeatable)");
  add_section_option(cmd, a->section);
  cmd->add_option("--replicas", a->replicas,
                  "Each point the mean over runs at these time-step fractions (comma list), e.g. "
                  "0.75,0.8,0.85")
      ->delimiter(',');
  cmd->add_option("--spheres-across", a->spheres_across,
                  "Resolution of both tests: D = each section's shorter side / N (h / D = N; 0 = "
                  "the run files' diameters)")
      ->check(CLI::Number);
  cmd->add_option("--realizations", a->realizations,
                  "Each point the mean over N samples, seeds seed, seed + 1, ... of each scene "
                  "(random packings or imperfections); a target reached within max(tolerance, 2 "
                  "standard errors)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--table", a->table,
                  "Start at this response table's answer for the targets (icedem table on the same "
                  "scenes and constraint): the scaling method's first guess and slopes, the other "
                  "methods' start");
}

// The journal, what is done after the fit, and what is printed.
void add_output_options(CLI::App* cmd, CalibrateArgs* a) {
  a->out_option = cmd->add_option(
      "--out", a->out,
      "Journal and result (HDF5); resumed when it exists; \"\" = none. Default: named after the "
      "targets and the constraint, e.g. calibration_bohai-mean.h5, "
      "calibration_sigma_c3_sigma_f1.2_mu_b0.h5");
  cmd->add_flag("--restart", a->restart,
                "Discard the existing journal (at --out, or this problem's default file)");
  cmd->add_flag("--validate", a->validate,
                "Forward-validate the fit (fresh runs, [validate] of the file; an ensemble also on "
                "fresh seeds)");
  cmd->add_flag("--posterior", a->posterior,
                "Also the posterior over the free parameters given the targets' scatter "
                "([posterior] of the file; docs/calibration.md 8): samples in the result, JSON "
                "\"posterior\"; with --constraint none the ridge of fits");
  cmd->add_flag("--no-sensitivity", a->no_sensitivity,
                "Skip the Jacobian (saves 2 pairs per free parameter)");
  cmd->add_flag("--json", a->json, "Print exactly one JSON object on stdout");
  cmd->add_flag("--quiet", a->quiet, "No progress on stderr");
  cmd->add_flag("--print-config", a->print_config,
                "Print the resolved calibration file (every key with its value) and exit");
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto a = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Bond parameters (sigma_n^b, alpha, mu_b) that reproduce target sigma_c and sigma_f, with "
      "sensitivity and uncertainty; exit 4 when the targets are not reached");
  cmd->add_option("file", a->file, "Calibration file (TOML), e.g. examples/calibrate.toml");
  add_target_options(cmd, a.get());
  add_method_options(cmd, a.get());
  add_scene_options(cmd, a.get());
  add_output_options(cmd, a.get());
  add_rank_options(cmd, a->ranks);
#ifdef ICEDEM_HAVE_MPI
  cmd->footer(
      "Under mpirun the forward runs of every batch (the multistart population, difference "
      "stencils, the sensitivity) go to the ranks; rank 0 writes the output, the same as a "
      "threaded run (docs/distributed.md).");
#endif
  cmd->callback([a] { calibrate_command(*a); });
}

}  // namespace app
