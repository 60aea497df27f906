// `icedem invert PAIRS.csv --out FITTED.csv [--constraint alpha=1|mu_b=V] [--check all|none|N]`:
// many measured (sigma_c, sigma_f) pairs to bond parameters at once, sharing a 1-D table of
// forward runs (calibrate/workflow/invert.h, which also builds the JSON and the text report), each
// row forward-checked and marked feasible or not. Under mpirun the forward runs go to the ranks
// (apps/over_ranks.h). With --journal FILE.h5 the forward runs are kept, so a killed inversion
// resumes (calibrate/workflow/run_journal.h). Rows with a sigma_confined_MPa cell are calibrated
// with three targets, nothing fixed (calibrate/workflow/invert_confined.h), through the same
// executor and journal; the confined prism then runs at every point of the inversion. With
// --table a stored response table (icedem table) answers in place of the table's runs.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>

#include "apps/commands.h"
#include "apps/common.h"
#include "apps/journal_option.h"
#include "apps/over_ranks.h"
#include "apps/table_options.h"
#include "calibrate/problem/executor.h"
#include "calibrate/problem/report_text.h"
#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_posterior.h"
#include "calibrate/workflow/invert.h"
#include "calibrate/workflow/invert_confined.h"
#include "calibrate/workflow/response_table_file.h"
#include "parallel/launcher.h"

namespace app {

namespace {

struct InvertArgs {
  std::string file;
  std::string out;
  TableArgs table;         // the scenes, the constraint and the table's grid (apps/table_options.h)
  std::string table_file;  // --table: a stored response table in place of the table's runs
  std::string confined;    // --confined: the confined prism, for rows with sigma_confined_MPa
  std::string check = "all";
  int polish = 2;
  double tolerance = 0.01;
  bool json = false;
  bool posterior = false;
  bool quiet = false;
  int threads = 1;      // forward pairs side by side in a batch
  RankOptions ranks;    // under mpirun
  JournalArgs journal;  // --journal, --restart
};

// The problem as every rank loads it (throws Exit: bad input).
struct Problem {
  cal::CalibrationConfig c;
  std::vector<cal::MeasuredPair> pairs;
  std::optional<cal::DemForward> forward;
  cal::InvertOptions o;
  std::optional<cal::ResponseTable> table;  // --table
};

int parse_check(const std::string& check) {
  if (check == "all") return -1;
  if (check == "none") return 0;
  try {
    size_t used = 0;
    const int n = std::stoi(check, &used);
    if (used != check.size() || n < 0) throw std::invalid_argument("");
    return n;
  } catch (const std::exception&) {
    throw Exit(kExitBadInput, "invert: --check " + check + ": expected all, none or a count");
  }
}

// --table: the stored table, on these scenes; its grid and constraint are the inversion's.
void load_table(const InvertArgs& a, Problem& p) {
  const TableArgs& t = a.table;
  if (!t.range.empty() || t.points != 6 || t.reference_sigma_n > 0)
    throw Exit(kExitBadInput, "invert: --table " + a.table_file +
                                  ": the table fixes the grid; drop --range, --table-points and "
                                  "--reference-sigma-n");
  try {
    p.table = cal::read_response_table(a.table_file);
    cal::check_table_scenes(*p.table, a.table_file, *p.forward);
  } catch (const io::ConfigError& e) {
    throw Exit(kExitBadInput, std::string("invert: --table: ") + e.what());
  }
  const cal::TableGrid& g = p.table->grid;
  if (!t.constraint.empty() && (g.shape != p.o.shape || g.fixed_value != p.o.fixed_value))
    throw Exit(kExitBadInput, "invert: --table " + a.table_file + ": the table tabulates " +
                                  cal::to_string(g.shape) + " with " + cal::to_string(g.fixed()) +
                                  " = " + cal::shown(g.fixed_value, "%.17g") +
                                  ", not --constraint " + t.constraint);
  p.o.shape = g.shape, p.o.fixed_value = g.fixed_value;
  p.o.lower = g.lower, p.o.upper = g.upper, p.o.table_points = g.points;
  p.o.reference_sigma_n = p.table->sigma_n_ref;
  p.c.fix = g.shape == cal::Param::MuB ? cal::Fix::Alpha : cal::Fix::MuB;
  p.c.fix_value = g.fixed_value;
}

void load_problem(const InvertArgs& a, Problem& p) {
  try {
    p.pairs = cal::read_pairs_csv(a.file);
  } catch (const io::ConfigError& e) {
    throw Exit(kExitBadInput, std::string("invert: ") + e.what());
  }
  // A row with a confined strength runs the confined prism: then every point runs it.
  const bool confined = cal::any_confined(p.pairs);
  if (!confined && !a.confined.empty())
    throw Exit(kExitBadInput, "invert: --confined " + a.confined +
                                  ": no row has a sigma_confined_MPa to run it for");
  if (!a.confined.empty() && !std::filesystem::is_regular_file(a.confined))
    throw Exit(kExitBadInput, "invert: --confined " + a.confined + ": no such file");
  TableRules rules;
  rules.confined_target =
      "invert takes its targets from the pairs table (its sigma_confined_MPa column)";
  rules.make = [&](cal::CalibrationConfig& c) {
    if (!a.confined.empty()) c.confined = std::filesystem::absolute(a.confined).string();
    cal::DemForward f = cal::make_forward(c);
    return confined ? f.with_confined({cal::confined_path(c), cal::scene_overrides(c)}) : f;
  };
  // Constraint none: only when every row fixes the three parameters itself.
  rules.free_hint = " (or a sigma_confined_MPa for each row)";
  rules.free_allowed = std::all_of(p.pairs.begin(), p.pairs.end(),
                                   [](const cal::MeasuredPair& m) { return m.confined(); });
  TableSetup s;
  load_table_setup(a.table, "invert", rules, s);
  p.c = std::move(s.c);
  p.forward.emplace(std::move(*s.forward));
  p.forward->set_packing_progress(stderr_scene_packing("invert", a.quiet));
  // Each run of an ensemble pair is printed as it ends, by rank 0 only (as calibrate does).
  if (!a.quiet && parallel::launched_rank() <= 0)
    p.forward->set_run_progress(
        [](const std::string& line) { std::fprintf(stderr, "invert: %s\n", line.c_str()); });
  cal::InvertOptions& o = p.o;
  o.shape = s.grid.shape, o.fixed_value = s.grid.fixed_value;
  o.lower = s.grid.lower, o.upper = s.grid.upper, o.table_points = s.grid.points;
  o.sigma_n_lower = p.c.sigma_n.lower;
  o.sigma_n_upper = p.c.sigma_n.upper;
  o.reference_sigma_n = a.table.reference_sigma_n;
  o.polish = a.polish;
  o.rel_tolerance = a.tolerance;
  o.check = parse_check(a.check);
  o.threads = a.threads;
  if (!a.table_file.empty()) load_table(a, p);
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw Exit(kExitBadInput, "invert: " + std::string(e.what()));
  }
}

// With a table and an ensemble, the checks run at fresh seeds (seeds the table never saw, as
// `icedem validate` does: calibrate/dem/ensemble.h); else the forward itself. Under mpirun the
// ranks hold the table's forward: the checks keep its seeds there.
// sets: how many sets of the table's realizations the seeds move on (1: the checks; 2: the
// validation of polished rows, seeds neither the table nor the checks used).
std::optional<cal::DemForward> fresh_forward(const Problem& p, const cal::BatchExecutor& executor,
                                             const std::function<void(const std::string&)>& log,
                                             int sets = 1) {
  if (!p.table || p.table->realizations < 2) return std::nullopt;
  if (executor) {
    if (sets == 1) log("invert: under mpirun the checks run at the table's seeds");
    return std::nullopt;
  }
  cal::SceneEdit c, b;
  const int offset = sets * p.table->realizations;
  c.seed = p.forward->base_seed(cal::SceneKind::Compression) + offset;
  b.seed = p.forward->base_seed(cal::SceneKind::Bending) + offset;
  log(std::string("invert: the ") + (sets == 1 ? "checks" : "validations of polished rows") +
      " run at fresh seeds " + std::to_string(*c.seed) + ", " + std::to_string(*b.seed) +
      " and on (" + std::to_string(p.forward->realizations()) + " realizations)");
  return p.forward->with_base_edits(c, b, p.forward->realizations());
}

// The journal's problem: invert's, plus the table and the checks' seeds when there is a table.
std::string journal_problem(const InvertArgs& a, const Problem& p, bool fresh) {
  std::string s = cal::invert_problem(p.c, *p.forward, p.pairs, p.o, a.posterior);
  if (p.table)
    s += "# table\nfingerprint " + p.table->fingerprint + "\nchecks at fresh seeds " +
         (fresh ? "true" : "false") + "\n" + cal::response_table_json(*p.table).str() + "\n";
  return s;
}

// The inversion and its output. executor: where the forward runs go (empty: threads).
void solve(const InvertArgs& a, const Problem& p, const cal::BatchExecutor& executor) {
  const cal::InvertOptions& o = p.o;
  cal::InvertReport rep;
  const auto log_line = [&](const std::string& line) {
    if (!a.quiet) std::fprintf(stderr, "%s\n", line.c_str());
  };
  const std::optional<cal::DemForward> fresh = fresh_forward(p, executor, log_line);
  const cal::DemForward& forward = fresh ? *fresh : *p.forward;
  // With --journal every forward pair (the table, the checks, the posteriors) goes through it.
  const std::unique_ptr<cal::RunJournal> journal =
      open_run_journal(a.journal, cal::RunKind::Point, journal_problem(a, p, fresh.has_value()),
                       "invert", a.quiet, p.forward->has_confined());
  const cal::BatchExecutor runs =
      journal ? journal->executor(executor ? executor : cal::thread_executor(forward.forward()))
              : executor;
  try {
    rep = cal::invert_rows(p.c, forward, p.pairs, o, log_line, runs, p.table ? &*p.table : nullptr);
    // Not through the journal: it keys runs by point, and these are points it holds at the
    // checks' seeds.
    if (fresh) {
      const bool polished =
          std::any_of(rep.rows.begin(), rep.rows.end(), cal::needs_validation_run);
      const std::optional<cal::DemForward> second =
          polished ? fresh_forward(p, executor, log_line, 2) : std::nullopt;
      cal::validate_polished_rows(
          rep, o, second ? cal::thread_executor(second->forward()) : cal::BatchExecutor{},
          log_line);
    }
  } catch (const io::ConfigError& e) {
    throw Exit(kExitBadInput, std::string("invert: ") + e.what());
  } catch (const std::runtime_error& e) {
    throw Exit(kExitFailure, e.what());
  }
  // A posterior per row around its inverted point: the table rows sharing their forward runs, a
  // three-target row with its own (calibrate/workflow/invert_confined.h).
  std::vector<cal::CalibrationPosterior> post;
  if (a.posterior) post = cal::row_posteriors(p.c, forward, rep.rows, log_line, runs);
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
  add_table_options(cmd, a->table);
  cmd->add_option("--table-points", a->table.points, "Forward pairs in the table")
      ->check(CLI::Range(2, 100))
      ->capture_default_str();
  cmd->add_option("--table", a->table_file,
                  "Answer from this response table (icedem table) instead of building one: no "
                  "table runs; with an ensemble the checks run at fresh seeds");
  cmd->add_option("--confined", a->confined,
                  "Base confined compression run file, for rows with sigma_confined_MPa (default "
                  "examples/confined.toml)");
  cmd->add_option("--check", a->check, "Forward-check all pairs, none, or N spread pairs")
      ->capture_default_str();
  cmd->add_option("--polish", a->polish,
                  "Newton corrections per checked pair outside the tolerance")
      ->check(CLI::Range(0, 20))
      ->capture_default_str();
  cmd->add_option("--tolerance", a->tolerance, "Relative error a check must reach")
      ->check(CLI::Range(1e-6, 0.99))
      ->capture_default_str();
  cmd->add_flag("--json", a->json, "Print exactly one JSON object on stdout");
  cmd->add_flag("--posterior", a->posterior,
                "Also a posterior per pair (each row's JSON \"posterior\"), the pairs sharing "
                "their forward runs ([posterior] of --calibration; docs/calibration.md 8)");
  cmd->add_flag("--quiet", a->quiet, "No progress on stderr");
  cmd->add_option(
         "--threads", a->threads,
         "Forward pairs side by side in a batch: the table, each round of checks (default 1)")
      ->check(CLI::Range(1, 64));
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
