// The one mapping from the exception that ends a command to its exit status and message, for
// main() and for every rank under mpirun (apps/over_ranks.cpp).
#pragma once

#include <exception>
#include <string>

#include "apps/commands.h"
#include "io/errors.h"

namespace app {

// An Exit as thrown; bad input (io::is_bad_input: the message names the file or field, the key
// and the allowed range) kExitBadInput with its message; an io::OutputError kExitFailure with
// its message; anything else kExitFailure with "error: <message>". Outputs are opened through
// io::opened_output (io/errors.h).
Exit exit_of(const std::exception& e);

}  // namespace app
