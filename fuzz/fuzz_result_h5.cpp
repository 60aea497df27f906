// The calibration result reader of `icedem validate RESULT.h5` (cal::read_result_calibration:
// HDF5 /result/result_toml, then the calibration TOML reader). Accepted files must hold a
// calibration that round-trips through cal::to_toml; refusals must be io::ConfigError. The
// HDF5 library itself is Debian's and not instrumented: a crash inside it is still a finding.
#include <toml++/toml.h>

#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/journal.h"
#include "fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::write_input(data, size, "result.h5");
  cal::CalibrationConfig c;
  try {
    c = cal::read_result_calibration(path);
  } catch (const io::ConfigError&) {
    return 0;
  }
  const std::string text = cal::to_toml(c);
  try {
    if (cal::to_toml(
            cal::parse_calibration(toml::parse(text, std::string_view("to_toml")), path)) != text)
      fuzz::violated("to_toml(parse(to_toml(c))) != to_toml(c)", text);
  } catch (const std::exception& e) {
    fuzz::violated("cal::to_toml output of an accepted result is refused",
                   e.what() + ("\n" + text));
  }
  return 0;
}
