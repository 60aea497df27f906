// One calibration problem, loaded, journalled and solved by the same calls from `icedem
// calibrate` (on every MPI rank alike) and from the Python module's calibrate(), so that both get
// the same constraint, the same journal (name, fingerprint, resume), the same result record and
// the same errors. The callers only turn their own input (flags, a dict) into a
// CalibrationConfig, and print or convert the CalibrationResult.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/calibration_result.h"
#include "calibrate/workflow/journal.h"
#include "calibrate/workflow/modulus_fit.h"

namespace cal {

struct Problem {
  CalibrationConfig c;                // constraint resolved ("auto" made concrete)
  std::optional<DemForward> forward;  // the scene files, parsed once
  Targets targets;                    // make_targets(c), validated
  ParameterSpace space;               // make_space(c), validated
  std::optional<ModulusFit> modulus;  // targets.modulus_GPa: the particle E fitted first
};

// Resolves the constraint on the scenes' packings, checks the targets and the parameter space,
// fits the particle E first when the targets hold a modulus (logging through log), and parses
// the scene files once. Throws io::ConfigError (bad input) naming what is wrong; "no targets"
// carries the remedy in the CLI's words. packing: the forward's packing progress
// (DemForward::set_packing_progress), given here because the modulus fit already packs.
Problem load_problem(CalibrationConfig c, const CalibrationLog& log = {},
                     const DemForward::PackingProgress& packing = {});

// `--table`: the calibration starts at the table's answer for the targets (CalibrationConfig::
// table_start). Throws io::ConfigError naming path when the table was built on other scenes
// (check_table_scenes), tabulates another constraint than p's, or the targets are no
// (sigma_c, sigma_f) pair the table can answer.
void start_from_table(Problem& p, const ResponseTable& table, const std::string& path);

// The default result file, named after what it holds, so that calibrations of other targets never
// meet in one file and a repeated one resumes its own: calibration_<targets>[_<constraint>],
// e.g. calibration_bohai-mean, calibration_sigma_c3_sigma_f1.2_mu_b0 (the stem, without ".h5").
std::string default_result_stem(const CalibrationConfig& c);

struct JournalRequest {
  std::string path;  // the file; "" with by_default: default_result_stem(c) + ".h5"
  bool by_default = false;
  bool restart = false;     // discard what the file holds
  std::string forward_tag;  // a user's forward model: another problem on the same bases
};

// Opens (resumes or creates) the journal of p. A default name that already holds another problem
// is not an error: that problem keeps its file, and this one goes to the stem plus its
// fingerprint, where a repeat finds it again (said through log). Throws what JournalFile does:
// io::TableMismatch (another problem, a damaged file), io::OutputBusy (a second writer).
std::unique_ptr<JournalFile> open_journal(const Problem& p, const JournalRequest& r,
                                          const CalibrationLog& log = {});

struct SolveOptions {
  bool validate = false;   // forward-validate the fit (DEM forward only)
  bool posterior = false;  // the posterior around the fit (DEM forward only)
};

// The calibration (cal::calibrate), the modulus verdict, the posterior when asked, and the
// result record written to the journal (may be null). forward: a user's forward model in place
// of the DEM (no validation; a posterior asked for is refused); executor: where the forward
// runs go (empty: threads of this process). Throws io::ConfigError as calibrate() does.
CalibrationResult solve(const Problem& p, JournalFile* journal, const SolveOptions& o,
                        const CalibrationLog& log = {}, const BatchExecutor& executor = {},
                        const Forward* forward = nullptr);

}  // namespace cal
