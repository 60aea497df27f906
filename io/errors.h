// Which failures are bad input: the one classification behind the CLI's exit status 2
// (apps/exit_codes.cpp) and the Python module's icedem.BadInput (python/src/module.cpp). Their
// messages name the file or field, the key and the allowed range, and are shown as they are.
#pragma once

#include <exception>

namespace io {

// io::ConfigError, dem::ParameterError, io::TableMismatch (an output of another problem, or a
// damaged one) and io::OutputBusy (an output another icedem is writing).
bool is_bad_input(const std::exception& e);

}  // namespace io
