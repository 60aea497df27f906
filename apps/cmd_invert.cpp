// `icedem invert PAIRS.csv --out FITTED.csv [--constraint alpha=1|mu_b=V] [--check all|none|N]`:
// many measured (sigma_c, sigma_f) pairs to bond parameters at once, sharing a 1-D table of
// forward runs (calibrate/workflow/invert.h, which also builds the JSON and the text report), each
// row forward-checked and marked feasible or not. Under mpirun the forward runs go to the ranks
// (apps/over_ranks.h). With --journal FILE.h5 the forward runs are kept, so a killed inversion
// resumes (calibrate/workflow/run_journal.h). Rows with a sigma_confined_MPa cell are calibrated
// with three targets, nothing fixed (calibrate/workflow/invert_confined.h), through the same
// executor and journal; the confined prism then runs at every point of the inversion.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "apps/commands.h"
#include "apps/common.h"
#include "apps/journal_option.h"
#include "apps/over_ranks.h"
#include "calibrate/problem/executor.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_posterior.h"
#include "calibrate/workflow/invert.h"
#include "calibrate/workflow/invert_confined.h"

namespace app {

namespace {

struct InvertArgs {
  std::string file;
  std::string section;
  std::string out;
  std::string calibration;  // optional calibration file: scenes, set, constraint, bounds
  std::string constraint;
  std::vector<double> range;
  int table_points = 6;
  double reference_sigma_n = 0;
  std::string check = "all";
  int polish = 2;
  double tolerance = 0.01;
  std::string compression, bending, confined;
  std::vector<std::string> set;
  bool json = false;
  bool posterior = false;
  bool quiet = false;
  int threads = 1;       // forward pairs side by side in a batch
  int realizations = 0;  // 0: the calibration file's
  RankOptions ranks;     // under mpirun
  JournalArgs journal;   // --journal, --restart
};

// The problem as every rank loads it (throws Exit: bad input).
struct Problem {
  cal::CalibrationConfig c;
  std::vector<cal::MeasuredPair> pairs;
  std::optional<cal::DemForward> forward;
  cal::InvertOptions o;
};

void load_problem(const InvertArgs& a, Problem& p) {
  cal::CalibrationConfig& c = p.c;
  std::vector<cal::MeasuredPair>& pairs = p.pairs;
  std::optional<cal::DemForward>& forward = p.forward;
  cal::InvertOptions& o = p.o;
  try {
    if (!a.calibration.empty()) c = cal::load_calibration(a.calibration);
    if (c.sigma_confined_MPa > 0)
      throw Exit(kExitBadInput, "invert: " + a.calibration +
                                    ": targets.sigma_confined_MPa: invert takes its targets from "
                                    "the pairs table (its sigma_confined_MPa column)");
    if (!a.compression.empty()) c.compression = std::filesystem::absolute(a.compression).string();
    if (!a.bending.empty()) c.bending = std::filesystem::absolute(a.bending).string();
    if (!a.confined.empty()) {
      if (!std::filesystem::is_regular_file(a.confined))
        throw Exit(kExitBadInput, "invert: --confined " + a.confined + ": no such file");
      c.confined = std::filesystem::absolute(a.confined).string();
    }
    c.set.insert(c.set.end(), a.set.begin(), a.set.end());
    if (!a.section.empty()) c.section = a.section;
    if (a.realizations > 0) c.realizations = a.realizations;
    if (!a.constraint.empty()) {
      const auto eq = a.constraint.find('=');
      const std::string name = a.constraint.substr(0, eq);
      if (name != "alpha" && name != "mu_b")
        throw Exit(kExitBadInput,
                   "invert: --constraint " + a.constraint + ": expected alpha=VALUE or mu_b=VALUE");
      c.fix = *cal::parse_fix(name);
      c.fix_value = eq == std::string::npos ? (name == "alpha" ? 1.0 : 0.0)
                                            : std::stod(a.constraint.substr(eq + 1));
    }
    pairs = cal::read_pairs_csv(a.file);
    // A row with a confined strength runs the confined prism: then every point runs it.
    const bool confined = cal::any_confined(pairs);
    if (!confined && !a.confined.empty())
      throw Exit(kExitBadInput, "invert: --confined " + a.confined +
                                    ": no row has a sigma_confined_MPa to run it for");
    auto make = [&] {
      cal::DemForward f = cal::make_forward(c);
      return confined ? f.with_confined({cal::confined_path(c), cal::scene_overrides(c)}) : f;
    };
    // The scene files are parsed once: here when "auto" needs their packings, else below.
    if (c.fix == cal::Fix::Auto) {
      forward.emplace(make());
      cal::resolve_constraint(c, *forward);
    }
    if (c.fix == cal::Fix::None &&
        std::any_of(pairs.begin(), pairs.end(),
                    [](const cal::MeasuredPair& m) { return !m.confined(); }))
      throw Exit(kExitBadInput,
                 "invert: a pair (sigma_c, sigma_f) fixes two unknowns: give --constraint alpha=V "
                 "or mu_b=V (or a sigma_confined_MPa for each row)");
    if (!forward) forward.emplace(make());
  } catch (const io::ConfigError& e) {
    throw Exit(kExitBadInput, std::string("invert: ") + e.what());
  } catch (const std::invalid_argument&) {
    throw Exit(kExitBadInput,
               "invert: --constraint " + a.constraint + ": the value is not a number");
  }
  // The tabulated parameter is the one the constraint leaves free.
  o.shape = c.fix == cal::Fix::Alpha ? cal::Param::MuB : cal::Param::Alpha;
  o.fixed_value = c.fix_value;
  const cal::ParamEntry& range = o.shape == cal::Param::MuB ? c.mu_b : c.alpha;
  o.lower = range.lower;
  o.upper = range.upper;
  if (!a.range.empty()) {
    if (a.range.size() != 2)
      throw Exit(kExitBadInput, "invert: --range takes two numbers, LOWER,UPPER");
    o.lower = a.range[0], o.upper = a.range[1];
  }
  o.sigma_n_lower = c.sigma_n.lower;
  o.sigma_n_upper = c.sigma_n.upper;
  o.table_points = a.table_points;
  o.reference_sigma_n = a.reference_sigma_n;
  o.polish = a.polish;
  o.rel_tolerance = a.tolerance;
  if (a.check == "all") {
    o.check = -1;
  } else if (a.check == "none") {
    o.check = 0;
  } else {
    try {
      size_t used = 0;
      o.check = std::stoi(a.check, &used);
      if (used != a.check.size() || o.check < 0) throw std::invalid_argument("");
    } catch (const std::exception&) {
      throw Exit(kExitBadInput, "invert: --check " + a.check + ": expected all, none or a count");
    }
  }
  o.threads = a.threads;
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw Exit(kExitBadInput, "invert: " + std::string(e.what()));
  }
}

// The inversion and its output. executor: where the forward runs go (empty: threads).
void solve(const InvertArgs& a, const Problem& p, const cal::BatchExecutor& executor) {
  const cal::InvertOptions& o = p.o;
  cal::InvertReport rep;
  const auto log_line = [&](const std::string& line) {
    if (!a.quiet) std::fprintf(stderr, "%s\n", line.c_str());
  };
  // With --journal every forward pair (the table, the checks, the posteriors) goes through it.
  const std::unique_ptr<cal::RunJournal> journal = open_run_journal(
      a.journal, cal::RunKind::Point, cal::invert_problem(p.c, *p.forward, p.pairs, o, a.posterior),
      "invert", a.quiet, p.forward->has_confined());
  const cal::BatchExecutor runs =
      journal ? journal->executor(executor ? executor : cal::thread_executor(p.forward->forward()))
              : executor;
  try {
    rep = cal::invert_rows(p.c, *p.forward, p.pairs, o, log_line, runs);
  } catch (const io::ConfigError& e) {
    throw Exit(kExitBadInput, std::string("invert: ") + e.what());
  } catch (const std::runtime_error& e) {
    throw Exit(kExitFailure, e.what());
  }
  // A posterior per row around its inverted point: the table rows sharing their forward runs, a
  // three-target row with its own (calibrate/workflow/invert_confined.h).
  std::vector<cal::CalibrationPosterior> post;
  if (a.posterior) post = cal::row_posteriors(p.c, *p.forward, rep.rows, log_line, runs);
  if (journal) {
    try {
      journal->check_written();
    } catch (const std::runtime_error& e) {
      throw Exit(kExitFailure, std::string("invert: --journal: ") + e.what());
    }
    log_line("invert: " + cal::journal_summary_line(*journal));
  }
  if (!a.out.empty()) {
    std::ofstream f(a.out, std::ios::binary);
    f << cal::fitted_csv(rep);
    if (!f) throw Exit(kExitFailure, "invert: cannot write " + a.out);
  }
  if (a.json) {
    std::vector<io::Json> posteriors;
    for (const cal::CalibrationPosterior& x : post) posteriors.push_back(cal::posterior_json(x));
    std::printf("%s\n", cal::invert_json(rep, o, a.out, posteriors).str().c_str());
  } else {
    std::fputs(cal::invert_report(rep, o, a.out).c_str(), stdout);
  }
}

void invert_command(const InvertArgs& a) {
  Problem p;
  if (over_ranks("invert")) {
    run_over_ranks(
        "invert", a.ranks, a.quiet,
        [&]() -> const cal::DemForward& {
          load_problem(a, p);
          return *p.forward;
        },
        [&](const cal::BatchExecutor& executor) { solve(a, p, executor); });
    return;
  }
  load_problem(a, p);
  solve(a, p, {});
}

}  // namespace

void add_invert_command(CLI::App& app) {
  auto a = std::make_shared<InvertArgs>();
  CLI::App* cmd = app.add_subcommand(
      "invert", "Many (sigma_c, sigma_f) pairs to bond parameters at once, sharing forward runs");
  cmd->add_option("file", a->file,
                  "CSV with columns sigma_c_MPa, sigma_f_MPa (and id, sigma_confined_MPa)")
      ->required();
  cmd->add_option("--out", a->out, "Write the fitted rows to this CSV");
  cmd->add_option(
      "--calibration", a->calibration,
      "Calibration file for scenes, overrides, constraint and bounds (examples/calibrate.toml)");
  cmd->add_option("--constraint", a->constraint,
                  "alpha=VALUE (tabulate mu_b) or mu_b=VALUE (tabulate alpha); default: alpha=1 on "
                  "lattices, mu_b=0 on random packings");
  cmd->add_option("--range", a->range, "Range of the tabulated parameter, LOWER,UPPER")
      ->delimiter(',');
  cmd->add_option("--table-points", a->table_points, "Forward pairs in the table")
      ->check(CLI::Range(2, 100))
      ->capture_default_str();
  cmd->add_option("--reference-sigma-n", a->reference_sigma_n,
                  "sigma_n of the table [MPa] (default: from the pairs)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--check", a->check, "Forward-check all pairs, none, or N spread pairs")
      ->capture_default_str();
  cmd->add_option("--polish", a->polish,
                  "Newton corrections per checked pair outside the tolerance")
      ->check(CLI::Range(0, 20))
      ->capture_default_str();
  cmd->add_option("--tolerance", a->tolerance, "Relative error a check must reach")
      ->check(CLI::Range(1e-6, 0.99))
      ->capture_default_str();
  cmd->add_option("--compression", a->compression, "Base compression run file");
  cmd->add_option("--bending", a->bending, "Base bending run file");
  cmd->add_option("--confined", a->confined,
                  "Base confined compression run file, for rows with sigma_confined_MPa (default "
                  "examples/confined.toml)");
  cmd->add_option("--set", a->set,
                  "Override a key of both run files: section.key=value (repeatable)");
  add_section_option(cmd, a->section);
  cmd->add_flag("--json", a->json, "Print exactly one JSON object on stdout");
  cmd->add_flag("--posterior", a->posterior,
                "Also a posterior per pair (each row's JSON \"posterior\"), the pairs sharing "
                "their forward runs ([posterior] of --calibration; docs/calibration.md 8)");
  cmd->add_flag("--quiet", a->quiet, "No progress on stderr");
  cmd->add_option(
         "--threads", a->threads,
         "Forward pairs side by side in a batch: the table, each round of checks (default 1)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--realizations", a->realizations,
                  "Each forward pair the mean over N samples, seeds seed, seed + 1, ... (random "
                  "packings or imperfections)")
      ->check(CLI::Range(1, 1000));
  add_journal_options(cmd, a->journal);
  add_rank_options(cmd, a->ranks);
#ifdef ICEDEM_HAVE_MPI
  cmd->footer(
      "Under mpirun the forward runs (the table, each round of checks) go to the ranks; rank 0 "
      "writes the output, the same as a threaded run (docs/distributed.md).");
#endif
  cmd->callback([a] { invert_command(*a); });
}

}  // namespace app
