// `icedem table [--compression FILE] [--bending FILE] [--constraint alpha=V|mu_b=V] [--range LO,HI]
// [--points N] [--realizations N] [--reference-sigma-n MPa] --out TABLE.h5`: the response table of
// a pair of scene files (calibrate/workflow/response_table.h), measured once and stored in HDF5
// (calibrate/workflow/response_table_file.h) for `invert --table` and `calibrate --table`. The
// scenes, the constraint and the grid are read as `icedem invert` reads them
// (apps/table_options.h), so both build the same table from the same flags.
#include <cstdio>
#include <memory>

#include "apps/commands.h"
#include "apps/common.h"
#include "apps/table_options.h"
#include "calibrate/problem/executor.h"
#include "calibrate/problem/report_text.h"
#include "calibrate/workflow/response_table_file.h"
#include "io/toml_text.h"

namespace app {

namespace {

struct TableCommandArgs {
  TableArgs table;  // the scenes, the constraint and the grid
  std::string out;
  int threads = 1;
  bool json = false;
  bool quiet = false;
};

// Every option as the file's /options attributes (the resolved ones: what the table was run at).
std::map<std::string, std::string> option_attributes(const TableCommandArgs& a, const TableSetup& s,
                                                     double sn_ref) {
  const cal::TableGrid& g = s.grid;
  std::string set;
  for (const std::string& o : s.c.set) set += (set.empty() ? "" : "\n") + o;
  return {{"calibration", a.table.calibration},
          {"compression", s.forward->compression().path},
          {"bending", s.forward->bending().path},
          {"set", set},
          {"section", s.c.section},
          {"constraint", cal::to_string(g.fixed()) + "=" + cal::shown(g.fixed_value, "%.17g")},
          {"range", cal::shown(g.lower, "%.17g") + "," + cal::shown(g.upper, "%.17g")},
          {"points", std::to_string(g.points)},
          {"realizations", std::to_string(s.forward->realizations())},
          {"reference_sigma_n", cal::shown(sn_ref, "%.17g")},
          {"threads", std::to_string(a.threads)}};
}

void table_command(const TableCommandArgs& a) {
  TableSetup s;
  load_table_setup(a.table, "table", {}, s);
  const auto log = [&](const std::string& line) {
    if (!a.quiet) std::fprintf(stderr, "table: %s\n", line.c_str());
  };
  // Each run of an ensemble point is printed as it ends; each forward pair too.
  if (!a.quiet) s.forward->set_run_progress(log);
  s.forward->set_packing_progress(stderr_scene_packing("table", a.quiet));
  const double sn_ref =
      a.table.reference_sigma_n > 0 ? a.table.reference_sigma_n : s.c.sigma_n.initial;
  log("the " + std::to_string(s.grid.points) + " points of " + cal::to_string(s.grid.shape) +
      " at sigma_n^b " + cal::shown(sn_ref, "%.4g") + " MPa, " +
      std::to_string(s.forward->realizations()) + " realization(s) each");
  cal::ResponseTable tab;
  try {
    // The table's lines read "table mu_b 0.2: ...": said once.
    const auto point_log = [&](const std::string& line) { log(line.substr(line.find(' ') + 1)); };
    tab = cal::build_response_table(cal::thread_executor(s.forward->forward()), s.grid, sn_ref,
                                    a.threads, point_log);
  } catch (const std::runtime_error& e) {
    throw Exit(kExitFailure, std::string("table: ") + e.what());
  }
  tab.realizations = s.forward->realizations();
  tab.seed_c = s.forward->base_seed(cal::SceneKind::Compression);
  tab.seed_f = s.forward->base_seed(cal::SceneKind::Bending);
  tab.fingerprint = cal::scenes_fingerprint(*s.forward);
  try {
    cal::write_response_table(a.out, tab, s.forward->resolved_text(),
                              option_attributes(a, s, sn_ref));
  } catch (const std::runtime_error& e) {
    throw Exit(kExitFailure, std::string("table: --out: ") + e.what());
  }
  if (a.json) {
    io::Json j = cal::response_table_json(tab);
    j.add("out", a.out);
    std::printf("%s\n", j.str().c_str());
  } else {
    std::fputs(cal::response_table_text(tab).c_str(), stdout);
    std::printf("  table            %s (scenes %s)\n", a.out.c_str(), tab.fingerprint.c_str());
  }
}

}  // namespace

void add_table_command(CLI::App& app) {
  auto a = std::make_shared<TableCommandArgs>();
  CLI::App* cmd = app.add_subcommand(
      "table",
      "The response table of a pair of scenes (sigma_c / sigma_n^b, sigma_f / sigma_n^b and their "
      "ratio over the free shape parameter), for invert --table and calibrate --table");
  add_table_options(cmd, a->table);
  cmd->add_option("--points", a->table.points, "Forward pairs in the table")
      ->check(CLI::Range(2, 100))
      ->capture_default_str();
  cmd->add_option("--out", a->out, "The table's HDF5 file")->required();
  cmd->add_option("--threads", a->threads, "Forward pairs side by side (default 1)")
      ->check(CLI::Range(1, 64));
  cmd->add_flag("--json", a->json, "Print exactly one JSON object on stdout");
  cmd->add_flag("--quiet", a->quiet, "No progress on stderr");
  cmd->callback([a] { table_command(*a); });
}

}  // namespace app
