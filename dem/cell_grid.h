// A hashed uniform cell grid over a set of points: neighbour queries in O(1) per point, memory
// O(number of points) whatever their spread. (A dense grid over the bounding box grows with
// its volume: one runaway fragment 3 m away made 2e6 cells of 24 mm.)
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "dem/types.h"

namespace dem {

class CellGrid {
 public:
  // cell >= the largest interaction distance, so that a 3x3x3 block of cells holds every
  // neighbour of a point.
  CellGrid(const std::vector<Vec3>& x, Real cell) { build(x, cell); }
  CellGrid() = default;

  void build(const std::vector<Vec3>& x, Real cell) {
    cell_ = cell;
    lo_ = x.empty() ? Vec3::Zero() : x[0];
    for (const Vec3& p : x) lo_ = lo_.cwiseMin(p);
    // Power-of-two table of at least twice the points: few collisions, O(n) memory.
    size_t buckets = 16;
    while (buckets < 2 * x.size()) buckets *= 2;
    mask_ = buckets - 1;
    // Counting sort of points into buckets: start_[b] .. start_[b+1] index into order_.
    start_.assign(buckets + 1, 0);
    key_.resize(x.size());
    std::vector<std::uint32_t> bucket_of(x.size());
    for (size_t i = 0; i < x.size(); ++i) {
      key_[i] = key_of(x[i]);
      bucket_of[i] = bucket(key_[i]);
      ++start_[bucket_of[i] + 1];
    }
    for (size_t b = 0; b < buckets; ++b) start_[b + 1] += start_[b];
    order_.resize(x.size());
    std::vector<Index> fill(start_.begin(), start_.end() - 1);
    for (size_t i = 0; i < x.size(); ++i) order_[fill[bucket_of[i]]++] = static_cast<Index>(i);
  }

  size_t buckets() const { return start_.size() - 1; }

  // Calls f(j) once for every point j in the 27 cells around p (p itself included if in the
  // set). Points of other cells that share a bucket are skipped by their exact cell key.
  template <class F>
  void for_each_near(const Vec3& p, F&& f) const {
    const Key c = key_of(p);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const Key k{c.x + dx, c.y + dy, c.z + dz};
          const std::uint32_t b = bucket(k);
          for (Index n = start_[b]; n < start_[b + 1]; ++n) {
            const Index j = order_[n];
            if (key_[j] == k) f(j);
          }
        }
  }

 private:
  struct Key {
    std::int64_t x, y, z;
    bool operator==(const Key&) const = default;
  };
  Key key_of(const Vec3& p) const {
    // Clamped so that a non-finite or absurdly far point cannot overflow the conversion; the
    // divergence check stops such a run.
    auto c = [&](int a) {
      const Real v = std::floor((p[a] - lo_[a]) / cell_);
      return static_cast<std::int64_t>(std::clamp<Real>(std::isfinite(v) ? v : 0, -1e15, 1e15));
    };
    return {c(0), c(1), c(2)};
  }
  std::uint32_t bucket(const Key& k) const {
    // Teschner et al. (2003) spatial hash primes.
    const std::uint64_t h = static_cast<std::uint64_t>(k.x) * 73856093u ^
                            static_cast<std::uint64_t>(k.y) * 19349663u ^
                            static_cast<std::uint64_t>(k.z) * 83492791u;
    return static_cast<std::uint32_t>(h & mask_);
  }

  Real cell_ = 1;
  Vec3 lo_ = Vec3::Zero();
  std::uint64_t mask_ = 15;
  std::vector<Index> start_, order_;
  std::vector<Key> key_;
};

}  // namespace dem
