// `--journal FILE.h5` and `--restart` of the commands whose forward runs a journal keeps
// (`invert`, `validate`: calibrate/workflow/run_journal.h), and the journal's opening with its
// faults as exit statuses.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "calibrate/workflow/run_journal.h"

namespace app {

struct JournalArgs {
  std::string path;  // "" = no journal
  bool restart = false;
};

// Adds --journal and --restart to cmd.
void add_journal_options(CLI::App* cmd, JournalArgs& a);

// The journal of a.path for `problem` (nullptr when no --journal), its opening said on stderr
// unless quiet. Another problem's journal, a damaged one, or one another process writes:
// Exit(kExitBadInput) naming the file; a file that cannot be written: Exit(kExitFailure).
std::unique_ptr<cal::RunJournal> open_run_journal(const JournalArgs& a, cal::RunKind kind,
                                                  const std::string& problem,
                                                  const std::string& command, bool quiet,
                                                  bool confined = false);

}  // namespace app
