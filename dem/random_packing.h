// Dense random packings of spheres in a box, each at the box's own jamming point (docs/model.md
// 5.5): spheres are drawn at full size at random positions up to a solid fraction and their
// overlaps with each other and with the six faces of the box are quenched away by FIRE; the
// draw fraction is bisected to the densest whose quench relaxes (O'Hern et al. 2003), each
// trial quenched from its own fresh draw, and four draws up to 0.01 above it are tried too. The
// faces are the tools' planes (the platens, the beam's top and bottom), and the spheres on the
// loaded ones (z) are then moved onto them, so the packing is seated. Deterministic per seed.
#pragma once

#include <cstdint>
#include <vector>

#include "dem/packing.h"
#include "dem/packing_progress.h"
#include "dem/params.h"
#include "dem/types.h"

namespace dem {

struct RandomPackingSpec {
  Vec3 box = Vec3(0.1, 0.1, 0.1);  // extents; spheres fill [0, box] [m]
  Real d_min = 0.010;              // smallest diameter [m]
  Real d_max = 0.015;              // largest diameter [m] (= d_min: monodisperse)
  SizeDistribution distribution = SizeDistribution::Uniform;
  Real lognormal_sigma = 0.25;  // sd of ln D (lognormal, clipped to [d_min, d_max]) [-]
  // The draw fraction is bisected to within this of the densest whose quench relaxes. Dense
  // random packings jam near 0.64 (monodisperse) and a little above it (polydisperse); the
  // wall layers lower what a small box holds [-].
  Real fraction_tolerance = 0.001;
  std::uint64_t seed = 1;
  // The face at z = box.z tilted about the y axis through the middle of x: it is the plane
  // z = box.z + tan(top_tilt) (x - box.x / 2), so that a tilted platen is seated too [rad].
  Real top_tilt = 0;
};

// The bisection's own figures: the draw fraction of the packing (the densest that relaxed), the
// quenches tried and the FIRE iterations of all of them.
struct PackingProtocol {
  Real draw_fraction = 0;
  int trials = 0;
  long long fire_iterations = 0;
};

struct RandomPacking {
  std::vector<Vec3> x;
  std::vector<Real> radius;
  Real max_overlap = 0;  // largest remaining overlap / mean diameter (pairs and faces) [-]
  int iterations = 0;    // FIRE iterations of the quench that made this packing
  PackingProtocol protocol;
};

// Its spheres are in spatial order (order_spatially over cells of (d_min + d_max) / 2). Throws
// std::invalid_argument naming the field for an impossible spec (empty box, d_min > d_max, a box
// that cannot hold one sphere). `hook`, when set, is told of every trial of the bisection
// (dem/packing_progress.h); the packing does not depend on it.
RandomPacking pack_random(const RandomPackingSpec& spec, const PackingHook& hook = {});

// One trial of the bisection: the spheres drawn for `draw_fraction` (a prefix of one draw order
// per seed), quenched; true when the overlaps vanished (below 1e-3 mean diameters), false when
// they stayed (jammed). Unordered; no bisection fields. Tests scan the draw fraction with it.
bool quench_draw(const RandomPackingSpec& spec, Real draw_fraction, RandomPacking& p);

// Reorders the spheres by cubic cells of edge `cell` from the origin: z, then y, then x, and
// in their present order within a cell (so deterministic). Spheres near in space are then near
// in memory, and so are the bonds, contacts and incidence lists built from them: a step of a
// large packing walks memory in order instead of at random (20,000-51,000 spheres: 1.4-1.8
// times faster than in drawing order, docs/performance.md section 3).
void order_spatially(RandomPacking& p, Real cell);

// What a user needs to judge a packing: how full it is, how connected, and whether its contact
// directions favour an axis.
struct PackingStats {
  Index particles = 0;
  Real porosity = 0;      // 1 - sphere volume / box volume [-]
  Real coordination = 0;  // mean bonds per sphere [-]
  // Deviatoric fabric: with F = <n (x) n> over the bonds and a = 15/2 dev(F) (the density of
  // bond directions E(n) = (1 + a : n n) / 4 pi), the scalar sqrt(3/2 a : a). 0 for isotropic
  // directions, and for the HCP and FCC lattices too (their 12 directions have an isotropic
  // second moment); N random directions give about 7 / sqrt(N) by chance.
  Real fabric_anisotropy = 0;
};
PackingStats packing_stats(const std::vector<Vec3>& x, const std::vector<Real>& radius,
                           const std::vector<BondPair>& bonds, Real box_volume);

// Solid fraction of the box [margin, box - margin] (sphere volume of the centres inside it over
// its volume: unbiased for a packing uniform on the scale of a sphere) [-]. The interior of a
// sample, away from its wall layers; NaN when the margin leaves no interior.
Real interior_solid_fraction(const std::vector<Vec3>& x, const std::vector<Real>& radius,
                             const Vec3& box, Real margin);

// Mean coordination against the distance of the centre from the nearest box face, in bins of
// `bin` [m]: entry k covers [k bin, (k + 1) bin). Wall layers show as a dip or a peak near 0.
std::vector<Real> coordination_by_wall_distance(const std::vector<Vec3>& x,
                                                const std::vector<BondPair>& bonds, const Vec3& box,
                                                Real bin, int bins);

}  // namespace dem
