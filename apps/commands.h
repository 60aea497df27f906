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
constexpr int kExitFailure = 1;    // internal error
constexpr int kExitBadInput = 2;   // bad input: the message names file, key, value, range
constexpr int kExitDiverged = 3;   // a simulation diverged: the message names the step

struct Exit : std::runtime_error {
  Exit(int code, const std::string& message) : std::runtime_error(message), code(code) {}
  int code;
};

// The body of a command run under mpirun, inside its dist::Session: an Exit or error is said at
// once, as main() would say it, and passed on without its message. MPI_Finalize (the Session's
// end) is a fence, and once a worker has exited non-zero mpirun may end rank 0 before main()
// gets to print.
template <class Body>
void say_exits_now(Body&& body) {
  try {
    body();
  } catch (const Exit& e) {
    if (e.what()[0]) std::fprintf(stderr, "icedem: %s\n", e.what());
    std::fflush(stderr);
    throw Exit(e.code, "");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "icedem: error: %s\n", e.what());
    std::fflush(stderr);
    throw Exit(kExitFailure, "");
  }
}

void add_ice_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_analyze_command(CLI::App& app);
void add_study_command(CLI::App& app);
void add_calibrate_command(CLI::App& app);
void add_invert_command(CLI::App& app);
void add_validate_command(CLI::App& app);
void add_reference_command(CLI::App& app);

}  // namespace app
