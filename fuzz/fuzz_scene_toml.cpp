// The scene TOML reader: io::read_toml_file + io::parse_config on arbitrary bytes. Accepted
// inputs must also keep the documented round trip parse_config(to_toml(c)) == c, and to_toml
// must not throw for anything parse_config accepted. Refusals must be io::ConfigError.
#include <toml++/toml.h>

#include "fuzz/fuzz_common.h"
#include "io/config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::write_input(data, size, "scene.toml");
  io::RunConfig c;
  try {
    c = io::parse_config(io::read_toml_file(path), path);
  } catch (const io::ConfigError&) {
    return 0;
  }
  const std::string text = io::to_toml(c);
  io::RunConfig back;
  try {
    back = io::parse_config(toml::parse(text, std::string_view("to_toml")), "to_toml");
  } catch (const std::exception& e) {
    fuzz::violated("to_toml output of an accepted configuration is refused",
                   e.what() + ("\n" + text));
  }
  if (!(back == c)) fuzz::violated("parse_config(to_toml(c)) != c", text);
  return 0;
}
