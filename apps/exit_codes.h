// The one mapping from the exception that ends a command to its exit status and message, for
// main() and for every rank under mpirun (apps/over_ranks.cpp).
#pragma once

#include <exception>
#include <string>

#include "apps/commands.h"
#include "io/output_lock.h"
#include "io/table_file.h"

namespace app {

// An Exit as thrown; bad input (io::is_bad_input: the message names the file or field, the key
// and the allowed range) kExitBadInput with its message; anything else kExitFailure with
// "error: <message>".
Exit exit_of(const std::exception& e);

// open() of an output file (a journal, a table), its failure as the Exit it is: a file of another
// problem or a damaged one (io::TableMismatch), or one another icedem is writing
// (io::OutputBusy), is bad input; anything else a failure. `where` begins the message, e.g.
// "calibrate: --out".
template <class Open>
auto opened_output(const std::string& where, Open&& open) -> decltype(open()) {
  try {
    return open();
  } catch (const io::TableMismatch& e) {
    throw Exit(kExitBadInput, where + ": " + e.what());
  } catch (const io::OutputBusy& e) {
    throw Exit(kExitBadInput, where + " " + e.what());
  } catch (const Exit&) {
    throw;
  } catch (const std::exception& e) {
    throw Exit(kExitFailure, where + ": " + e.what());
  }
}

}  // namespace app
