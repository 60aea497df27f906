// The leapfrog step of a range of particles on lanes (one particle per lane): Cundall local
// damping (or none), the velocity, position and spin updates, and each particle's kinetic-energy,
// speed and damping-work terms, summed in particle order (Simulation::integrate_block), so the
// result does not depend on the lane width.
//
// Compiled at the widths of the bond kernel (dem/bond_kernel.h: 2 lanes SSE2, 4 AVX2, 8
// AVX-512F, the wide ones in the same -ffp-contract=off files), chosen with it at run time.
#pragma once

#include "dem/scalar.h"

namespace dem {

// Raw pointers only (dem/bond_kernel.h): 3 values per particle for the vectors.
struct IntegrateKernelArgs {
  Real* x;  // positions, velocities and spins: read and written
  Real* v;
  Real* w;
  const Real* f;  // force and torque
  const Real* t;
  const Real* inv_mass;
  const Real* inv_inertia;
  const Real* mass;
  const Real* radius;
  Real dt;
  Real alpha;  // local damping coefficient (local kernels only)
};

// The sums over the range: sum of m v^2 + I w^2 (twice the kinetic energy), the largest
// v^2 + (R w)^2 (a NaN is skipped, as std::max skips it), and the work damping removed.
struct IntegrateSums {
  Real kinetic = 0, speed2 = 0, damped = 0;
};

// Particles [begin, end): any range; the last few that do not fill the lanes are computed with
// spare lanes repeating the last particle, whose results are dropped.
using IntegrateKernel = IntegrateSums (*)(const IntegrateKernelArgs&, Index begin, Index end);

// The kernel of a width from available_lane_widths() (dem/bond_kernel.h), with Cundall local
// damping or without; an unavailable width throws std::invalid_argument.
IntegrateKernel integrate_kernel(int width, bool local_damping);

}  // namespace dem
