// Which failures are bad input, and the messages of outputs that cannot be opened: the one
// classification behind the CLI's exit statuses (apps/exit_codes.cpp) and the Python module's
// exceptions (python/src/module.cpp). The messages name the file or field, the key and the
// allowed range, and are shown as they are.
#pragma once

#include <exception>
#include <stdexcept>
#include <string>

#include "io/output_lock.h"
#include "io/table_file.h"

namespace io {

// io::ConfigError, dem::ParameterError, io::TableMismatch (an output of another problem, or a
// damaged one) and io::OutputBusy (an output another icedem is writing).
bool is_bad_input(const std::exception& e);

// A failure whose message is complete (it names the output and what went wrong): the CLI's exit
// status 1 with the message as it is, icedem.Error in Python.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// open() of an output file (a journal, a table), `where` (e.g. "calibrate: --out") beginning the
// message of its failure: a file of another problem or a damaged one (TableMismatch) and one
// another icedem is writing (OutputBusy) stay bad input; anything else is an OutputError.
template <class Open>
auto opened_output(const std::string& where, Open&& open) -> decltype(open()) {
  try {
    return open();
  } catch (const TableMismatch& e) {
    throw TableMismatch(where + ": " + e.what());
  } catch (const OutputBusy& e) {
    throw OutputBusy(where + " " + e.what());
  } catch (const std::exception& e) {
    throw OutputError(where + ": " + e.what());
  }
}

}  // namespace io
