#include "apps/exit_codes.h"

#include <string>

#include "io/errors.h"

namespace app {

Exit exit_of(const std::exception& e) {
  if (const auto* x = dynamic_cast<const Exit*>(&e)) return *x;
  if (io::is_bad_input(e)) return Exit(kExitBadInput, e.what());
  if (dynamic_cast<const io::OutputError*>(&e)) return Exit(kExitFailure, e.what());
  return Exit(kExitFailure, std::string("error: ") + e.what());
}

}  // namespace app
