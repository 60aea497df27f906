// The measured-pairs CSV reader (cal::read_pairs_csv). Accepted rows must hold finite, positive
// strengths; refusals must be io::ConfigError.
#include <cmath>

#include "calibrate/workflow/invert.h"
#include "fuzz/fuzz_common.h"
#include "io/config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::write_input(data, size, "pairs.csv");
  try {
    for (const cal::MeasuredPair& p : cal::read_pairs_csv(path))
      if (!(std::isfinite(p.sigma_c_MPa) && p.sigma_c_MPa > 0 && std::isfinite(p.sigma_f_MPa) &&
            p.sigma_f_MPa > 0 && p.line > 0))
        fuzz::violated("an accepted row holds a non-positive or non-finite strength", p.id);
  } catch (const io::ConfigError&) {
  }
  return 0;
}
