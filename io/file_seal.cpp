#include "io/file_seal.h"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <vector>

namespace io {

namespace {

constexpr char kMagic[] = "icedem seal fnv1a64 ";
constexpr unsigned char kHdf5Signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

std::vector<char> read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}

std::string digest(const std::vector<char>& bytes) {
  const std::uint64_t h = bytes.size() > kSealBytes ? fnv1a64(kFnvOffset, bytes.data() + kSealBytes,
                                                              bytes.size() - kSealBytes)
                                                    : kFnvOffset;
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

bool hdf5_signature_at(const std::vector<char>& bytes, std::size_t at) {
  return bytes.size() >= at + 8 && std::memcmp(bytes.data() + at, kHdf5Signature, 8) == 0;
}

}  // namespace

void seal_file(const std::string& path) {
  const std::vector<char> bytes = read_all(path);
  if (!hdf5_signature_at(bytes, kSealBytes))
    throw std::runtime_error(path + " has no user block of " + std::to_string(kSealBytes) +
                             " bytes to seal");
  const std::string seal = kMagic + digest(bytes) + "\n";
  std::FILE* f = std::fopen(path.c_str(), "r+b");
  const bool ok = f && std::fwrite(seal.data(), 1, seal.size(), f) == seal.size();
  if (f && std::fclose(f) != 0) throw std::runtime_error("cannot seal " + path);
  if (!ok) throw std::runtime_error("cannot seal " + path);
}

Seal check_seal(const std::string& path, std::string& why) {
  const std::vector<char> bytes = read_all(path);
  if (hdf5_signature_at(bytes, 0)) return Seal::Unsealed;
  const std::size_t n = std::strlen(kMagic);
  if (bytes.size() < kSealBytes || std::memcmp(bytes.data(), kMagic, n) != 0) {
    why = "no icedem seal in its first " + std::to_string(kSealBytes) +
          " bytes and no HDF5 signature at byte 0 (not an icedem table, or damaged)";
    return Seal::Broken;
  }
  const std::string stored(bytes.data() + n, 16), actual = digest(bytes);
  if (stored != actual) {
    why = "its whole-file checksum " + actual + " is not the sealed " + stored +
          " (a torn, truncated or edited file)";
    return Seal::Broken;
  }
  return Seal::Intact;
}

bool is_hdf5_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> head(kSealBytes + 8);
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return hdf5_signature_at(head, 0) || hdf5_signature_at(head, kSealBytes);
}

}  // namespace io
