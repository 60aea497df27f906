#include "apps/exit_codes.h"

#include <string>

#include "dem/params.h"
#include "io/schema.h"

namespace app {

Exit exit_of(const std::exception& e) {
  if (const auto* x = dynamic_cast<const Exit*>(&e)) return *x;
  if (dynamic_cast<const io::ConfigError*>(&e) || dynamic_cast<const dem::ParameterError*>(&e))
    return Exit(kExitBadInput, e.what());
  return Exit(kExitFailure, std::string("error: ") + e.what());
}

}  // namespace app
