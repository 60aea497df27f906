// The sweep TOML reader (study::load_sweep): reads, expands and validates every run point. The
// scratch directory holds copies of examples/compression.toml and bending.toml, so inputs that
// name them as base files resolve as examples/*.toml do. Refusals must be io::ConfigError.
#include "fuzz/fuzz_common.h"
#include "study/sweep.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool bases = [] {
    fuzz::copy_into_scratch("examples/compression.toml", "compression.toml");
    fuzz::copy_into_scratch("examples/bending.toml", "bending.toml");
    return true;
  }();
  (void)bases;
  const std::string path = fuzz::write_input(data, size, "sweep.toml");
  try {
    const study::Sweep s = study::load_sweep(path);
    if (s.scenes.empty() ? !s.runs.empty() : s.runs.size() % s.scenes.size() != 0)
      fuzz::violated("runs are not points x scenes", path);
  } catch (const io::ConfigError&) {
  }
  return 0;
}
