// Shared by the libFuzzer targets: the readers under test take file paths, so each input is
// written to a scratch file (in a per-process directory under $TMPDIR) before the reader runs.
// A harness returns normally when the reader accepts the input or refuses it with the reader's
// documented error type; anything else (another exception, a crash, a sanitizer report, a
// broken round trip) is a finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace fuzz {

// A scratch directory for this process, made once; removed at exit.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string tmpl = std::string(tmp && *tmp ? tmp : "/tmp") + "/icedem-fuzz-XXXXXX";
    if (!mkdtemp(tmpl.data())) {
      std::perror("mkdtemp");
      std::abort();
    }
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratch_dir(), ec);
    });
    return std::filesystem::path(tmpl);
  }();
  return dir;
}

// Writes the input to `name` in the scratch directory and returns its path.
inline std::string write_input(const std::uint8_t* data, std::size_t size,
                               const std::string& name) {
  const std::filesystem::path p = scratch_dir() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) std::abort();
  return p.string();
}

// Copies a file of the source tree into the scratch directory (base files that inputs name).
inline void copy_into_scratch(const std::string& source_relative, const std::string& name) {
  const std::filesystem::path from = std::filesystem::path(ICEDEM_SOURCE_DIR) / source_relative;
  std::error_code ec;
  std::filesystem::copy_file(from, scratch_dir() / name,
                             std::filesystem::copy_options::overwrite_existing, ec);
}

// A property the reader promises and the input broke: report and stop, so libFuzzer keeps it.
[[noreturn]] inline void violated(const char* what, const std::string& detail) {
  std::fprintf(stderr, "PROPERTY VIOLATED: %s\n%s\n", what, detail.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace fuzz
