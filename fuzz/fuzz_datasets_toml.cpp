// The datasets TOML reader (datasets::load_bohai, the Bohai statistics file). Refusals must be
// datasets::DatasetError; an accepted file's targets must hold positive strengths.
#include "datasets/bohai.h"
#include "datasets/errors.h"
#include "fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::write_input(data, size, "bohai.toml");
  try {
    const datasets::BohaiDataset d = datasets::load_bohai(path);
    for (const auto& [name, t] : d.targets)
      if (!(t.sigma_c_MPa > 0 && t.sigma_f_MPa > 0))
        fuzz::violated("a target with a non-positive strength", name);
  } catch (const datasets::DatasetError&) {
  }
  return 0;
}
