// A mutator for the fuzz targets of table files (io::TableFile: journals), whose seal and row
// checksums refuse nearly every byte-level mutation before the reader's own checks: half of the
// mutations of a readable table change one cell to a value at or beyond the edge of some
// column's range (NaN, +-inf, -1, 0, 2^31, the int64 extremes, an empty or unknown text, a
// flipped bit) and write the file again through io::TableFile, row checksums and seal included;
// the others, and those of an unreadable input, are libFuzzer's own. A target takes it as its
// LLVMFuzzerCustomMutator with ICEDEM_FUZZ_TABLE_MUTATOR("group").
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "fuzz/fuzz_common.h"
#include "io/table_file.h"

extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t max_size);

namespace fuzz {

namespace detail {

using Rng = std::minstd_rand;

// A number at or beyond the edge of some column's range, or the cell's own with one bit flipped.
inline double edge_double(double v, Rng& rng) {
  const double edges[] = {std::nan(""), INFINITY, -INFINITY, -1.0,         -0.0,
                          0.0,          1.0,      5e-324,    2147483648.0, 1e300};
  const std::size_t pick = rng() % (std::size(edges) + 1);
  if (pick < std::size(edges)) return edges[pick];
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(v) ^ (std::uint64_t{1} << rng() % 64));
}

inline std::int64_t edge_int(std::int64_t v, Rng& rng) {
  constexpr std::int64_t kInt = std::numeric_limits<int>::max();
  const std::int64_t edges[] = {-1,
                                0,
                                1,
                                2,
                                4,
                                5,
                                kInt,
                                kInt + 1,
                                std::numeric_limits<std::int64_t>::min(),
                                std::numeric_limits<std::int64_t>::max()};
  const std::size_t pick = rng() % (std::size(edges) + 1);
  return pick < std::size(edges) ? edges[pick] : v ^ (std::int64_t{1} << rng() % 63);
}

inline std::string edge_text(const std::string& v, Rng& rng) {
  const std::string edges[] = {"", "compression", "bending", "shear", "\xc3\xa9", v + "x"};
  const std::size_t pick = rng() % (std::size(edges) + 1);
  return pick < std::size(edges) ? edges[pick] : v.substr(0, rng() % (v.size() + 1));
}

inline io::Cell edge_cell(const io::Cell& c, Rng& rng) {
  if (const double* d = std::get_if<double>(&c)) return edge_double(*d, rng);
  if (const std::int64_t* i = std::get_if<std::int64_t>(&c)) return edge_int(*i, rng);
  return edge_text(std::get<std::string>(c), rng);
}

// The input with one cell changed, written again whole (checksums, seal); nullopt when the input
// is not a readable journal with rows.
inline std::optional<std::string> with_an_edited_cell(const std::uint8_t* data, std::size_t size,
                                                      const std::string& group, Rng& rng) {
  const std::string path = fuzz::write_input(data, size, "mutate.h5");
  try {
    const io::TableFile old = io::TableFile::open(path, group);
    if (old.rows() == 0) return std::nullopt;
    std::vector<io::Row> rows;
    for (std::size_t k = 0; k < old.rows(); ++k) rows.push_back(old.row(k));
    io::Cell& cell = rows[rng() % rows.size()][rng() % old.columns().size()];
    cell = edge_cell(cell, rng);
    io::TableFile::create(path, old.spec()).append_many(rows);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace detail

// The table of group `group` in the input, mutated; the new size.
inline std::size_t mutate_table(std::uint8_t* data, std::size_t size, std::size_t max_size,
                                unsigned int seed, const std::string& group) {
  detail::Rng rng(seed);
  if (rng() % 2 == 0)
    if (const auto edited = detail::with_an_edited_cell(data, size, group, rng);
        edited && edited->size() <= max_size) {
      std::memcpy(data, edited->data(), edited->size());
      return edited->size();
    }
  return LLVMFuzzerMutate(data, size, max_size);
}

}  // namespace fuzz

// The target's LLVMFuzzerCustomMutator: mutate_table on the table group `group`.
#define ICEDEM_FUZZ_TABLE_MUTATOR(group)                                                    \
  extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size,      \
                                                 std::size_t max_size, unsigned int seed) { \
    return fuzz::mutate_table(data, size, max_size, seed, group);                           \
  }
