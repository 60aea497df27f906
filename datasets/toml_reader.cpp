#include "datasets/toml_reader.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#ifndef ICEDEM_DATASETS_DIR
#error "ICEDEM_DATASETS_DIR must name the datasets/ directory (set by datasets/CMakeLists.txt)"
#endif

namespace datasets {

std::string dataset_path(std::string_view relative) {
  return std::string(ICEDEM_DATASETS_DIR) + "/" + std::string(relative);
}

toml::table parse_dataset(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw DatasetError(path + ": cannot read the file: expected " + what + " (TOML) there");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (const auto at = io::non_ascii_outside_strings(text.str()))
    throw DatasetError(path + ": line " + std::to_string(at->line) + ", column " +
                       std::to_string(at->column) +
                       ": not valid TOML (a non-ASCII character outside a string or comment)");
  try {
    return toml::parse(text.str(), path);
  } catch (const toml::parse_error& e) {
    throw DatasetError(path + ": line " + std::to_string(e.source().begin.line) + ", column " +
                       std::to_string(e.source().begin.column) + ": not valid TOML (" +
                       std::string(e.description()) + ")");
  }
}

}  // namespace datasets
