#include "dem/packing.h"

#include <algorithm>
#include <cmath>

#include "dem/cell_grid.h"

namespace dem {

namespace {
const Real kRowPitch = std::sqrt(3.0) / 2;      // row spacing / D
const Real kLayerPitch = std::sqrt(2.0 / 3);    // layer spacing / D
const Real kShiftB = 1 / (2 * std::sqrt(3.0));  // B-layer shift across rows / D

// In-layer offset of layer k: HCP alternates A B A B, FCC cycles A B C.
int layer_phase(Lattice type, int k) {
  return type == Lattice::HCP ? k % 2 : k % 3;
}
}  // namespace

std::vector<Vec3> lattice_positions(Lattice type, Real d, const Counts& n) {
  std::vector<Vec3> x;
  x.reserve(static_cast<size_t>(n[0]) * n[1] * n[2]);
  for (int k = 0; k < n[2]; ++k) {
    const int phase = layer_phase(type, k);
    for (int j = 0; j < n[1]; ++j) {
      // FCC's C layer shift (D, D/sqrt(3)) would push x out by D: wrap it to (0, D/sqrt 3).
      const Real layer_dx = (phase == 1) ? 0.5 : 0.0;
      const Real row_dx = (j % 2) ? 0.5 : 0.0;
      for (int i = 0; i < n[0]; ++i)
        x.emplace_back(d * (i + row_dx + layer_dx), d * (j * kRowPitch + phase * kShiftB),
                       d * k * kLayerPitch);
    }
  }
  // Minimum corner at the origin.
  if (!x.empty()) {
    Vec3 lo = x[0];
    for (const Vec3& p : x) lo = lo.cwiseMin(p);
    for (Vec3& p : x) p -= lo;
  }
  return x;
}

std::array<Real, 3> lattice_extent(Lattice type, Real d, const Counts& n) {
  const auto x = lattice_positions(type, d, n);
  Vec3 lo = x[0], hi = x[0];
  for (const Vec3& p : x) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]};
}

Counts counts_for_box(Lattice type, Real d, const std::array<Real, 3>& box) {
  // The extent along each axis grows with its own count, and with the others only through
  // whether they exceed 1 or 2 (row and layer offsets): fix the layers, then rows, then rows'
  // length, each the largest that fits.
  const Real tol = 0.02 * d;
  auto fits = [&](const Counts& n, int axis) {
    return lattice_extent(type, d, n)[axis] <= box[axis] + tol;
  };
  Counts n{1, 1, 1};
  for (int axis : {2, 1, 0}) {
    while (n[axis] < 100000) {
      Counts m = n;
      ++m[axis];
      if (!fits(m, axis)) break;
      n = m;
    }
  }
  // A larger count on one axis can push another axis' extent over (offsets): shrink back.
  for (int axis : {0, 1})
    while (n[axis] > 1 && !fits(n, axis)) --n[axis];
  return n;
}

std::vector<BondPair> touching_pairs(const std::vector<Vec3>& x, const std::vector<Real>& radius,
                                     Real tol) {
  std::vector<BondPair> pairs;
  if (x.empty()) return pairs;
  const Real rmax = *std::max_element(radius.begin(), radius.end());
  CellGrid grid(x, 2 * rmax * (1 + tol));
  for (Index i = 0; i < static_cast<Index>(x.size()); ++i) {
    grid.for_each_near(x[i], [&](Index j) {
      if (j <= i) return;
      const Real reach = (radius[i] + radius[j]) * (1 + tol);
      if ((x[j] - x[i]).squaredNorm() <= reach * reach) pairs.push_back({i, j});
    });
  }
  std::sort(pairs.begin(), pairs.end(), [](const BondPair& a, const BondPair& b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  });
  return pairs;
}

}  // namespace dem
