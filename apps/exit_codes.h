// The one mapping from the exception that ends a command to its exit status and message, for
// main() and for every rank under mpirun (apps/over_ranks.cpp).
#pragma once

#include <exception>

#include "apps/commands.h"

namespace app {

// An Exit as thrown; bad input (io::ConfigError, dem::ParameterError: the message names the
// file or field, the key and the allowed range) kExitBadInput with its message; anything else
// kExitFailure with "error: <message>".
Exit exit_of(const std::exception& e);

}  // namespace app
