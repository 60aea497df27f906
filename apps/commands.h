// Subcommands of the icedem CLI. Each add_*_command registers one subcommand on the app; its
// callback does the work and throws app::Exit for a non-zero exit status.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace app {

// Exit statuses: a contract that scripts rely on.
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;   // internal error
constexpr int kExitBadInput = 2;  // bad input: the message names file, key, value, range
constexpr int kExitDiverged = 3;  // a simulation diverged: the message names the step

struct Exit : std::runtime_error {
  Exit(int code, const std::string& message) : std::runtime_error(message), code(code) {}
  int code;
};

void add_ice_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_analyze_command(CLI::App& app);
void add_study_command(CLI::App& app);
void add_calibrate_command(CLI::App& app);
void add_invert_command(CLI::App& app);
void add_table_command(CLI::App& app);
void add_validate_command(CLI::App& app);
void add_reference_command(CLI::App& app);

}  // namespace app
