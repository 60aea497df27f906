#include "calibrate/workflow/calibration_problem.h"

#include <map>
#include <stdexcept>

#include "calibrate/problem/report_text.h"
#include "calibrate/workflow/response_table.h"
#include "calibrate/workflow/response_table_file.h"
#include "io/schema.h"
#include "io/table_file.h"

namespace cal {

Problem load_problem(CalibrationConfig c, const CalibrationLog& log,
                     const DemForward::PackingProgress& packing) {
  Problem p;
  const auto make = [&] {
    p.forward.emplace(make_forward(p.c));
    p.forward->set_packing_progress(packing);
  };
  // The scene files are parsed once, as soon as something needs them: "auto" is resolved on
  // their packings, after every scene override is in.
  const auto forward = [&]() -> const DemForward& {
    if (!p.forward) make();
    return *p.forward;
  };
  p.c = std::move(c);
  if (p.c.fix == Fix::Auto) resolve_constraint(p.c, forward());
  resolve_method(p.c);
  p.targets = make_targets(p.c);
  try {
    p.targets.validate();
  } catch (const std::invalid_argument&) {
    throw io::ConfigError("", "",
                          "calibrate: no targets: give a file with [targets], --target "
                          "bohai-mean|bohai-max, --sigma-c/--sigma-f/--ratio or --ice");
  }
  p.space = make_space(p.c);
  try {
    p.space.validate();
  } catch (const std::invalid_argument& e) {
    throw io::ConfigError(p.c.file.empty() ? "calibration" : p.c.file, "parameters", e.what());
  }
  if (p.c.modulus_GPa > 0) {
    p.modulus = fit_particle_modulus(p.c, forward(), log);
    // The bases again, with the fitted E in c.set where `reproduce` prints it.
    make();
  }
  forward();
  return p;
}

void start_from_table(Problem& p, const ResponseTable& table, const std::string& path) {
  check_table_scenes(table, path, *p.forward);
  const TableGrid& g = table.grid;
  const Fix fixed = g.shape == Param::MuB ? Fix::Alpha : Fix::MuB;
  if (p.c.fix != fixed || p.c.fix_value != g.fixed_value)
    throw io::ConfigError(path, "parameter",
                          "the table tabulates " + to_string(g.shape) + " with " +
                              to_string(g.fixed()) + " = " + shown(g.fixed_value, "%.17g") +
                              ", the calibration's constraint is " + to_string(p.c.fix) +
                              (p.c.fix == Fix::None ? "" : " = " + shown(p.c.fix_value, "%.17g")) +
                              " (give --constraint " + to_string(g.fixed()) + "=" +
                              shown(g.fixed_value, "%.17g") + ", or build a table for it)");
  if (!strength_pair(p.targets))
    throw io::ConfigError(path, "",
                          "a table answers a (sigma_c, sigma_f) pair: give both "
                          "strengths as targets, or one of them and the ratio");
  p.c.table_start = std::make_shared<const ResponseTable>(table);
}

std::string default_result_stem(const CalibrationConfig& c) {
  std::string name = "calibration";
  if (!c.dataset.empty()) name += "_" + c.dataset;
  if (c.sigma_c_MPa > 0) name += "_sigma_c" + shown(c.sigma_c_MPa, "%g");
  if (c.sigma_f_MPa > 0) name += "_sigma_f" + shown(c.sigma_f_MPa, "%g");
  if (c.ratio > 0) name += "_ratio" + shown(c.ratio, "%g");
  if (c.sigma_confined_MPa > 0) name += "_sigma_confined" + shown(c.sigma_confined_MPa, "%g");
  if (c.modulus_GPa > 0) name += "_modulus" + shown(c.modulus_GPa, "%g");
  if (c.fix == Fix::None) return name + "_free";
  // The default constraint, alpha = 1, is left out of the name.
  if (c.fix == Fix::Alpha && c.fix_value == 1.0) return name;
  return name + "_" + to_string(c.fix) + shown(c.fix_value, "%g");
}

std::unique_ptr<JournalFile> open_journal(const Problem& p, const JournalRequest& r,
                                          const CalibrationLog& log) {
  std::string problem = problem_text(p.c, *p.forward);
  if (!r.forward_tag.empty()) problem += "\nforward = " + r.forward_tag;
  const std::string fingerprint = fingerprint_of(problem);
  auto open = [&](const std::string& path, bool restart) {
    return std::make_unique<JournalFile>(
        path, p.space, p.targets, fingerprint,
        std::map<std::string, std::string>{{"problem", problem},
                                           {"calibration_toml", to_toml(p.c)}},
        restart);
  };
  if (!r.by_default) return open(r.path, r.restart);
  const std::string stem = default_result_stem(p.c);
  std::unique_ptr<JournalFile> own;
  try {
    own = open(stem + ".h5", false);
  } catch (const io::TableDamaged&) {
    throw;  // a damaged journal of the default name is refused, not sidestepped
  } catch (const io::TableMismatch&) {
    const std::string path = stem + "_" + fingerprint.substr(0, 8) + ".h5";
    if (log) log(stem + ".h5 holds another calibration problem; this one is kept in " + path);
    return open(path, r.restart);
  }
  if (!r.restart) return own;
  own.reset();
  return open(stem + ".h5", true);
}

CalibrationResult solve(const Problem& p, JournalFile* journal, const SolveOptions& o,
                        const CalibrationLog& log, const BatchExecutor& executor,
                        const Forward* forward) {
  // The posterior's design and predictive check run the DEM scenes themselves.
  if (o.posterior && forward)
    throw io::ConfigError("", "",
                          "calibrate: the posterior needs icedem's DEM forward model, not a "
                          "forward of your own");
  CalibrationResult result = forward
                                 ? calibrate(p.c, *forward, journal, log, executor)
                                 : calibrate(p.c, *p.forward, journal, o.validate, log, executor);
  if (p.modulus) {
    add_modulus_verdict(*p.modulus, result.outcome);
    result.modulus = p.modulus;
  }
  // The posterior around the fit (the ridge over the whole box when there is none).
  if (o.posterior)
    result.posterior = run_posterior(p.c, *p.forward, result.outcome, journal, log, executor);
  if (journal) write_result(*journal, result);
  return result;
}

}  // namespace cal
