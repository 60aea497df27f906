// The contact loop's arithmetic on lanes: for a range of frictional contacts (broken bonds and
// pairs found by the search), the pair kinematics and the contact law (docs/model.md 2.3), with
// or without viscous damping, updating each contact's normal and shear spring in place and
// writing its load. The loads are added to the particles afterwards, in contact order
// (Simulation::gather_loads), so the result does not depend on the lane width.
//
// Compiled at the widths of the bond kernel (dem/bond_kernel.h: 2 lanes SSE2, 4 AVX2, 8
// AVX-512F, the wide ones in the same -ffp-contract=off files), chosen with it at run time.
#pragma once

#include <cstddef>
#include <type_traits>

#include "dem/scalar.h"

namespace dem {

// A field of an array of structures: the field of element k is at base + k * bytes. The kernel
// reads State::contacts (dem/state.h) in place through these; raw pointers only, as the wide
// kernels must not see Eigen (dem/bond_kernel.h).
template <class T>
struct Strided {
  T* base;
  std::size_t bytes;
  using Byte = std::conditional_t<std::is_const_v<T>, const char, char>;
  [[gnu::always_inline]] T* operator[](Index k) const {
    return reinterpret_cast<T*>(reinterpret_cast<Byte*>(base) +
                                static_cast<std::size_t>(k) * bytes);
  }
};

struct ContactKernelArgs {
  const Real* x;  // particle positions, 3 per particle
  const Real* v;  // velocities
  const Real* w;  // spins
  const Real* radius;
  const Real* inv_mass;
  // The contacts' fields (Contact in dem/state.h).
  Strided<const Index> i, j;
  Strided<Real> shear, normal;  // 3 values each, read and written
  Strided<const bool> from_bond;
  Strided<const Real> rest, kn, ks;
  Real* load;  // written: 9 per contact, the force on j, the torques on i and on j
  Real dt;
  Real mu;    // contact friction coefficient
  Real zeta;  // viscous damping fraction (viscous kernels only)
};

// Contacts [begin, end): any range; a last group shorter than the width repeats its last
// contact in the spare lanes (computed and dropped).
using ContactKernel = void (*)(const ContactKernelArgs&, Index begin, Index end);

// The contact kernel of a width from available_lane_widths() (dem/bond_kernel.h), with or
// without viscous damping; an unavailable width throws std::invalid_argument.
ContactKernel contact_kernel(int width, bool viscous);

}  // namespace dem
