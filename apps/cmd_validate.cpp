// `icedem validate RESULT.h5|PARAMS.toml [--dt-fractions ...] [--speed-factors ...]
// [--diameter-factors ...] [--seeds N] [--sigma-confined MPa] [--journal FILE.h5] [--json]`: fresh
// forward runs of a fitted parameter set (a calibration result, or a calibration file with a
// [fitted] section), optionally at other time-step fractions, loading speeds or particle sizes,
// with a table of errors against the targets. The work is calibrate/dem/validate.h; --journal keeps
// the runs, so a killed validation resumes (calibrate/workflow/run_journal.h).
#include <cstdio>
#include <memory>

#include "apps/commands.h"
#include "apps/common.h"
#include "apps/journal_option.h"
#include "calibrate/dem/ensemble.h"
#include "calibrate/dem/validate.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_result.h"
#include "calibrate/workflow/journal.h"
#include "io/file_seal.h"
#include "io/json.h"

namespace app {

namespace {

struct ValidateArgs {
  std::string file;
  std::string section;
  std::vector<double> dt_fractions, speed_factors, diameter_factors;
  int seeds = -1;
  double jitter = 0;
  std::string target;
  double sigma_c = 0, sigma_f = 0;
  double sigma_confined = 0;  // --sigma-confined: the confined prism runs in every row
  std::vector<std::string> set;
  bool json = false;
  bool quiet = false;
  CLI::Option* dt_option = nullptr;
  int realizations = 0;        // 0: the calibration's
  long long seed_offset = -1;  // < 0: the calibration's realizations (the first unseen seed)
  JournalArgs journal;         // --journal, --restart
};

// With an ensemble (realizations > 1), the fit is checked on fresh seeds: realizations samples
// from base seed + offset, the default offset the fit's own count, so no seed of the fit recurs.
std::optional<cal::FreshSeedCheck> fresh_check(const ValidateArgs& a,
                                               const cal::CalibrationConfig& c, long long offset,
                                               const cal::DemForward& forward, const cal::Point& p,
                                               const cal::Targets& targets,
                                               const cal::SceneRunner& runner) {
  if (c.realizations <= 1) return std::nullopt;
  if (!a.quiet)
    std::fprintf(stderr, "validate: %d realizations on fresh seeds (offset %lld)\n", c.realizations,
                 offset);
  const cal::FitSems fit{c.fitted_sem_c, c.fitted_sem_f, c.fitted_sem_confined};
  return cal::fresh_seed_check(forward, p, targets, c.realizations, offset,
                               cal::kFreshSeedTolerance, runner, fit);
}

cal::CalibrationConfig load_params(const std::string& path) {
  if (io::is_hdf5_file(path)) return cal::read_result_calibration(path);
  return cal::load_calibration(path);
}

// The parameter file's calibration with the command's flags applied.
void apply_flags(const ValidateArgs& a, cal::CalibrationConfig& c) {
  if (!c.has_fitted())
    throw io::ConfigError(
        a.file, "fitted",
        "no fitted parameters: give [fitted] sigma_n_MPa (> 0), alpha (> 0) and mu_b (>= 0), "
        "or a result file of icedem calibrate");
  if (!a.target.empty()) c.dataset = a.target, c.sigma_c_MPa = c.sigma_f_MPa = c.ratio = 0;
  if (a.sigma_c > 0) c.sigma_c_MPa = a.sigma_c;
  if (a.sigma_f > 0) c.sigma_f_MPa = a.sigma_f;
  if (a.sigma_confined > 0) c.sigma_confined_MPa = a.sigma_confined;
  if (a.dt_option->count() > 0) c.dt_fractions = a.dt_fractions;
  if (!a.speed_factors.empty()) c.speed_factors = a.speed_factors;
  if (!a.diameter_factors.empty()) c.diameter_factors = a.diameter_factors;
  if (a.seeds >= 0) c.seeds = a.seeds;
  if (a.realizations > 0) c.realizations = a.realizations;
  if (c.realizations > 1 && a.dt_option->count() == 0) c.dt_fractions.clear();
  if (a.jitter > 0) c.position_jitter = a.jitter;
  c.set.insert(c.set.end(), a.set.begin(), a.set.end());
  if (!a.section.empty()) c.section = a.section;
  c.validate();
}

// The perturbed runs of c's options at p (after the fit's own fresh run without an ensemble).
cal::ValidationReport run_cases(const ValidateArgs& a, const cal::CalibrationConfig& c,
                                const cal::DemForward& forward, const cal::Point& p,
                                const cal::Targets& targets, bool fresh,
                                const cal::SceneRunner& runner) {
  const cal::ValidationOptions vo = cal::validation_options(c);
  std::vector<cal::ValidationCase> cases;
  if (!fresh) cases.push_back({"as fitted (fresh run)", cal::CaseGroup::Fit, {}, {}, {}});
  for (const auto& k : cal::validation_cases(vo, forward, p)) cases.push_back(k);
  if (!a.quiet)
    std::fprintf(stderr, "validate: sigma_n %.5g MPa, alpha %.4g, mu_b %.4g: %zu forward pairs\n",
                 p.sigma_n_MPa, p.alpha(), p.mu_b, cases.size());
  return cal::run_validation(
      forward, p, targets, cases,
      [&](const cal::ValidationRow& row, int done, int total) {
        if (a.quiet) return;
        char k[64] = "";
        if (row.confined)
          std::snprintf(k, sizeof k, ", sigma_confined %.4g MPa", row.confined->peak_stress_MPa);
        std::fprintf(stderr, "validate: %d/%d %s: sigma_c %.4g MPa, sigma_f %.4g MPa%s (%.1f s)\n",
                     done, total, row.c.label.c_str(), row.compression.peak_stress_MPa,
                     row.bending.peak_stress_MPa, k,
                     std::max(row.compression.wall_s, row.bending.wall_s));
      },
      std::nullopt, runner);
}

void throw_if_diverged(const cal::ValidationReport& rep) {
  for (const cal::ValidationRow& row : rep.rows)
    if (row.compression.status == dem::Status::Diverged ||
        row.bending.status == dem::Status::Diverged)
      throw Exit(kExitDiverged,
                 "validate: " + row.c.label + ": " +
                     (row.compression.status == dem::Status::Diverged ? row.compression.message
                                                                      : row.bending.message));
}

void validate_command(const ValidateArgs& a) {
  cal::CalibrationConfig c;
  int fit_realizations = 1;
  std::optional<cal::DemForward> forward;
  cal::ValidationResult r;
  try {
    c = load_params(a.file);
    fit_realizations = c.realizations;
    apply_flags(a, c);
    r.targets = cal::make_targets(c);
    forward.emplace(cal::make_forward(c));
  } catch (const io::ConfigError& e) {
    throw Exit(kExitBadInput, std::string("validate: ") + e.what());
  }
  forward->set_packing_progress(stderr_scene_packing("validate", a.quiet));
  if (!a.quiet)
    forward->set_run_progress(
        [](const std::string& line) { std::fprintf(stderr, "validate: %s\n", line.c_str()); });
  r.point = c.fitted_point();
  // The fresh seeds start where the fit's stopped, unless --seed-offset says otherwise.
  const long long offset = a.seed_offset >= 0 ? a.seed_offset : fit_realizations;
  const std::unique_ptr<cal::RunJournal> journal =
      open_run_journal(a.journal, cal::RunKind::Scene, cal::validate_problem(c, *forward, offset),
                       "validate", a.quiet);
  const cal::SceneRunner runner = journal ? journal->runner() : cal::SceneRunner{};
  r.fresh = fresh_check(a, c, offset, *forward, r.point, r.targets, runner);
  r.report = run_cases(a, c, *forward, r.point, r.targets, r.fresh.has_value(), runner);
  if (journal) {
    try {
      journal->check_written();
    } catch (const std::runtime_error& e) {
      throw Exit(kExitFailure, std::string("validate: --journal: ") + e.what());
    }
    if (!a.quiet)
      std::fprintf(stderr, "validate: %s\n", cal::journal_summary_line(*journal).c_str());
  }
  r.run_overrides = forward->run_overrides(r.point);
  r.compression_config = cal::compression_path(c);
  r.bending_config = cal::bending_path(c);
  if (a.json)
    std::printf("%s\n", cal::validate_result_json(r).str().c_str());
  else
    std::fputs(cal::validate_result_text(r, a.file).c_str(), stdout);
  throw_if_diverged(r.report);
}

}  // namespace

void add_validate_command(CLI::App& app) {
  auto a = std::make_shared<ValidateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "validate",
      "Forward runs of fitted parameters (a calibrate result .h5, or a .toml with [fitted]) "
      "with a table of errors against the targets");
  cmd->add_option("file", a->file, "RESULT.h5 from icedem calibrate, or PARAMS.toml with [fitted]")
      ->required();
  a->dt_option = cmd->add_option("--dt-fractions", a->dt_fractions,
                                 "Time-step fractions to rerun (comma list)")
                     ->delimiter(',');
  cmd->add_option("--speed-factors", a->speed_factors, "Loading speeds times these (comma list)")
      ->delimiter(',');
  cmd->add_option("--diameter-factors", a->diameter_factors,
                  "Particle diameters times these (comma list)")
      ->delimiter(',');
  cmd->add_option("--seeds", a->seeds, "Seeded runs with position jitter")
      ->check(CLI::Range(0, 100));
  cmd->add_option("--jitter", a->jitter, "Position jitter of the seeded runs, fraction of D")
      ->check(CLI::Range(1e-6, 0.1));
  cmd->add_option("--realizations", a->realizations,
                  "Samples of the fresh ensemble (default: the calibration's realizations)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--seed-offset", a->seed_offset,
                  "With realizations > 1: first seed = each scene's seed + this (default: the "
                  "calibration's realizations, the first seed the fit never ran)")
      ->check(CLI::Range(0LL, 1000000000LL));
  cmd->add_option("--target", a->target,
                  "Compare with bohai-mean or bohai-max instead (bohai-max: maxima of different "
                  "specimens, no single ice)")
      ->check(CLI::IsMember({"bohai-mean", "bohai-max"}));
  cmd->add_option("--sigma-c", a->sigma_c, "Compare with this sigma_c [MPa]")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--sigma-f", a->sigma_f, "Compare with this sigma_f [MPa]")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--sigma-confined", a->sigma_confined,
                  "Compare with this confined strength [MPa] (runs the confined prism of the "
                  "calibration's scenes.confined in every row)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--set", a->set,
                  "Override a key of both run files: section.key=value (repeatable)");
  add_section_option(cmd, a->section);
  cmd->add_flag("--json", a->json, "Print exactly one JSON object on stdout");
  cmd->add_flag("--quiet", a->quiet, "No progress on stderr");
  add_journal_options(cmd, a->journal);
  cmd->callback([a] { validate_command(*a); });
}

}  // namespace app
