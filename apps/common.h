// Shared plumbing of the subcommands: configuration loading with errors mapped to exit codes,
// progress lines on stderr, and the JSON form of a forward run.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "calibrate/dem/dem_forward.h"
#include "calibrate/dem/packing_lines.h"
#include "dem/simulate.h"
#include "io/config.h"
#include "io/json.h"

namespace app {

// load_config; a dem::ParameterError names the file (an io::ConfigError already does).
io::RunConfig load_run_config(const std::string& path, const std::vector<std::string>& overrides);

// `--section RULE`: the section rule of both tests (compression.section and bending.section,
// docs/model.md 5.6); "" when not given.
CLI::Option* add_section_option(CLI::App* cmd, std::string& rule);

// A progress line on stderr about once a second: "<label> step ... stress ... peak ...", and
// before it the random packing's trials (stderr_packing_progress).
dem::Hooks stderr_progress(const std::string& label);

// The random packing's trials on stderr (calibrate/dem/packing_lines.h), "<label>: packing trial
// 3: draw 0.6125, relaxed in 1,386 FIRE iterations", rate-limited to a line per interval_s.
dem::PackingHook stderr_packing_progress(const std::string& label,
                                         double interval_s = cal::kPackingLineInterval_s);

// The forward model's packing trials on stderr (cal::scene_packing_lines): "<command>: compression
// seed 3: packing trial 2: draw 0.6125, relaxed in 1,386 FIRE iterations", a worker rank under
// mpirun saying "<command>: rank N: ..." (its runs' packings are its own). quiet: none (empty).
cal::DemForward::PackingProgress stderr_scene_packing(const std::string& command, bool quiet);

// The contract keys of `icedem run --json`: the JSON fields of io/result_fields.h.
io::Json result_json(const dem::Result& r);

// One human line per quantity, for stdout.
std::string result_summary(const dem::Result& r);

}  // namespace app
