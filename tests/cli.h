// Runs the built icedem binary from a test: exit code, stdout and stderr.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace cli {

struct Output {
  int code = -1;
  std::string out, err;
};

inline std::filesystem::path temp_dir(const std::string& test) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("icedem_" + test + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// `args` is appended to the binary's path as a shell command line; it runs in the working
// directory `cwd` when one is given.
inline Output icedem(const std::string& args, const std::filesystem::path& dir,
                     const std::filesystem::path& cwd = {}) {
  const auto err = dir / "stderr.txt";
  const std::string cd = cwd.empty() ? "" : "cd '" + cwd.string() + "' && ";
  const std::string cmd = cd + std::string(ICEDEM_BINARY) + " " + args + " 2>" + err.string();
  Output o;
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  for (size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) o.out.append(buf, n);
  const int status = pclose(p);
  o.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  o.err = read_file(err);
  return o;
}

// The number after "key": in a JSON text (the first occurrence after the key `after`); NaN if
// absent.
inline double json_number(const std::string& j, const std::string& key,
                          const std::string& after = "") {
  const size_t from = after.empty() ? 0 : j.find("\"" + after + "\"");
  if (from == std::string::npos) return NAN;
  const size_t k = j.find("\"" + key + "\": ", from);
  if (k == std::string::npos) return NAN;
  return std::strtod(j.c_str() + k + key.size() + 4, nullptr);
}

}  // namespace cli
