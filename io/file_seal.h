// A checksum of a whole HDF5 file, checked before the HDF5 library reads it. The row checksums
// of io::TableFile guard the values; this guards the file's own structure, which a damaged byte
// can turn into a crash inside the library (libhdf5 1.10.8 frees a bad pointer on a corrupted
// link table: docs/stability.md section 6). The seal lives in the file's user block, the first
// kSealBytes bytes, which HDF5 skips: "icedem seal fnv1a64 <16 hex digits>\n", the FNV-1a 64 of
// every byte after the block.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace io {

// FNV-1a 64: the hash of the file seal and of io::TableFile's row checksums. Continues from h
// (kFnvOffset to start) over n bytes.
constexpr std::uint64_t kFnvOffset = 1469598103934665603ull;
inline std::uint64_t fnv1a64(std::uint64_t h, const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

constexpr std::size_t kSealBytes = 512;  // the user block (HDF5 wants a multiple of 512)

// Writes the seal of a closed file that was created with a kSealBytes user block.
void seal_file(const std::string& path);

enum class Seal {
  Intact,    // the seal matches the bytes after it
  Unsealed,  // an HDF5 file without a user block (signature at byte 0): written before seals
  Broken,    // a seal that does not match, or no seal where one belongs; `why` says which
};
Seal check_seal(const std::string& path, std::string& why);

// An HDF5 file: the HDF5 signature at byte 0, or at the end of a sealed user block.
bool is_hdf5_file(const std::string& path);

}  // namespace io
