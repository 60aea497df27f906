#include "apps/journal_option.h"

#include <cstdio>

#include "apps/commands.h"
#include "apps/exit_codes.h"
#include "io/output_lock.h"
#include "io/table_file.h"

namespace app {

void add_journal_options(CLI::App* cmd, JournalArgs& a) {
  cmd->add_option("--journal", a.path,
                  "Keep every finished forward run in this HDF5 journal and resume from it: the "
                  "same command killed and run again gives the uninterrupted output "
                  "(docs/stability.md 6)");
  cmd->add_flag("--restart", a.restart,
                "Discard the --journal file (of another problem, or to run everything again)");
}

std::unique_ptr<cal::RunJournal> open_run_journal(const JournalArgs& a, cal::RunKind kind,
                                                  const std::string& problem,
                                                  const std::string& command, bool quiet,
                                                  bool confined) {
  if (a.path.empty()) return nullptr;
  return io::opened_output(command + ": --journal", [&] {
    auto j = std::make_unique<cal::RunJournal>(a.path, kind, problem, a.restart, confined);
    if (!quiet)
      std::fprintf(stderr, "%s: %s\n", command.c_str(), cal::journal_opened_line(*j).c_str());
    return j;
  });
}

}  // namespace app
