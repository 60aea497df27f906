// The calibration / target TOML reader (cal::load_calibration); accepted files must round-trip
// through cal::to_toml as calibration_config.h promises (checked as: the written text reads back
// and writes the same text again). Refusals must be io::ConfigError.
#include <toml++/toml.h>

#include "calibrate/workflow/calibration_config.h"
#include "fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::write_input(data, size, "calibration.toml");
  cal::CalibrationConfig c;
  try {
    c = cal::load_calibration(path);
  } catch (const io::ConfigError&) {
    return 0;
  }
  const std::string text = cal::to_toml(c);
  std::string again;
  try {
    again =
        cal::to_toml(cal::parse_calibration(toml::parse(text, std::string_view("to_toml")), path));
  } catch (const std::exception& e) {
    fuzz::violated("cal::to_toml output of an accepted calibration is refused",
                   e.what() + ("\n" + text));
  }
  if (again != text)
    fuzz::violated("to_toml(parse(to_toml(c))) != to_toml(c)", text + "\n----\n" + again);
  return 0;
}
