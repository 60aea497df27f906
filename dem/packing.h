// Regular lattices of equal spheres (HCP, FCC) and the bonds between touching neighbours.
#pragma once

#include <array>
#include <vector>

#include "dem/params.h"
#include "dem/types.h"

namespace dem {

// Lattice counts: n[0] spheres along a row (D apart), n[1] rows in a layer (sqrt(3)/2 D apart,
// odd rows offset by D/2), n[2] layers (sqrt(2/3) D apart; B layers shifted by (D/2, D/(2 sqrt 3)),
// FCC C layers by twice that).
using Counts = std::array<int, 3>;

// Centre-to-centre extents of a lattice along (row, row-stacking, layer-stacking) [m].
std::array<Real, 3> lattice_extent(Lattice type, Real diameter, const Counts& n);

// The largest lattice whose centre-to-centre extents fit the nominal box (docs/model.md 5.1), with
// a tolerance of 2 % of D so that 4 sqrt(2/3) 16 mm = 52.26 mm counts as fitting 52 mm.
Counts counts_for_box(Lattice type, Real diameter, const std::array<Real, 3>& box);

// Sphere centres in lattice axes (row, row-stacking, layer), the minimum corner at the origin.
// Deterministic: the order is layer-major, then row, then position in the row.
std::vector<Vec3> lattice_positions(Lattice type, Real diameter, const Counts& n);

struct BondPair {
  Index i, j;
};

// Pairs of spheres whose gap is below tol (relative to the sum of radii), found with a cell
// grid; i < j, sorted, so the bond order is deterministic.
std::vector<BondPair> touching_pairs(const std::vector<Vec3>& x, const std::vector<Real>& radius,
                                     Real tol);

}  // namespace dem
