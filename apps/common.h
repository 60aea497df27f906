// Shared plumbing of the subcommands: configuration loading with errors mapped to exit codes,
// progress lines on stderr, and the JSON form of a forward run.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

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

// The random packing's trials on stderr (dem/packing_progress.h), "<label>: packing trial 3:
// draw 0.6125, relaxed in 1,386 FIRE iterations": the first and the last trial, every trial
// that took interval_s or more, any other once interval_s has passed since the last line, and a
// quench still going on once interval_s has passed since the last line.
dem::PackingHook stderr_packing_progress(const std::string& label, double interval_s = 10);

// The contract keys of `icedem run --json`: the JSON fields of io/result_fields.h.
io::Json result_json(const dem::Result& r);

}  // namespace app
