// A uniform cell grid over a set of points: neighbour queries in O(1) per point.
#pragma once

#include <algorithm>
#include <cmath>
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
    x_ = &x;
    cell_ = cell;
    lo_ = x.empty() ? Vec3::Zero() : x[0];
    Vec3 hi = lo_;
    for (const Vec3& p : x) {
      lo_ = lo_.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    for (int a = 0; a < 3; ++a)
      dims_[a] = std::clamp(static_cast<int>((hi[a] - lo_[a]) / cell_) + 1, 1, 1 << 10);
    // Counting sort of points into cells: start_[c] .. start_[c+1] index into order_.
    const size_t ncell = static_cast<size_t>(dims_[0]) * dims_[1] * dims_[2];
    start_.assign(ncell + 1, 0);
    cell_of_.resize(x.size());
    for (size_t i = 0; i < x.size(); ++i) {
      cell_of_[i] = cell_index(x[i]);
      ++start_[cell_of_[i] + 1];
    }
    for (size_t c = 0; c < ncell; ++c) start_[c + 1] += start_[c];
    order_.resize(x.size());
    std::vector<Index> fill(start_.begin(), start_.end() - 1);
    for (size_t i = 0; i < x.size(); ++i) order_[fill[cell_of_[i]]++] = static_cast<Index>(i);
  }

  // Calls f(j) for every point j in the 27 cells around p (p itself included if in the set).
  template <class F>
  void for_each_near(const Vec3& p, F&& f) const {
    int c[3];
    for (int a = 0; a < 3; ++a) c[a] = coord(p[a], a);
    for (int dz = -1; dz <= 1; ++dz) {
      const int z = c[2] + dz;
      if (z < 0 || z >= dims_[2]) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int y = c[1] + dy;
        if (y < 0 || y >= dims_[1]) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = c[0] + dx;
          if (xx < 0 || xx >= dims_[0]) continue;
          const size_t cell = (static_cast<size_t>(z) * dims_[1] + y) * dims_[0] + xx;
          for (Index k = start_[cell]; k < start_[cell + 1]; ++k) f(order_[k]);
        }
      }
    }
  }

 private:
  int coord(Real v, int a) const {
    return std::clamp(static_cast<int>(std::floor((v - lo_[a]) / cell_)), 0, dims_[a] - 1);
  }
  Index cell_index(const Vec3& p) const {
    return static_cast<Index>((static_cast<size_t>(coord(p[2], 2)) * dims_[1] + coord(p[1], 1)) *
                                  dims_[0] + coord(p[0], 0));
  }

  const std::vector<Vec3>* x_ = nullptr;
  Real cell_ = 1;
  Vec3 lo_ = Vec3::Zero();
  int dims_[3] = {1, 1, 1};
  std::vector<Index> start_, order_, cell_of_;
};

}  // namespace dem
