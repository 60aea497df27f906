// A small deterministic generator (splitmix64): the same seed gives the same numbers on every
// platform and standard library, unlike std::uniform_real_distribution.
#pragma once

#include <cstdint>

namespace dem {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return (next() >> 11) * 0x1.0p-53; }               // [0, 1)
  double uniform_open() { return ((next() >> 11) + 0.5) * 0x1.0p-53; }  // (0, 1)
  double symmetric() { return 2 * uniform() - 1; }                      // [-1, 1)

 private:
  std::uint64_t state_;
};

}  // namespace dem
