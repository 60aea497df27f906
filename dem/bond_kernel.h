// The arithmetic half of the bond loop: for a range of intact bonds, the pair kinematics and the
// bond law (Eqs. 1-8) on lanes, reading and writing structure-of-arrays columns and producing
// each bond's load, torques and events. Applying the loads to the particles and handling breaks
// stay in bond order in Simulation::bond_forces, so every sum takes its terms in the order of a
// plain loop and the result does not depend on the lane width.
//
// The same source is compiled three times: 2 lanes (SSE2, baseline x86-64), 4 lanes (AVX2) and
// 8 lanes (AVX-512F), the wider ones in their own files with -ffp-contract=off (no FMA, whose
// single rounding would change the results). The widest that the CPU runs is chosen at run time.
// IEEE add, multiply, divide and sqrt round the same in every lane of every width, so all three
// give the same bits (tests/test_bond_kernel.cpp).
#pragma once

#include <cstdint>
#include <vector>

#include "dem/scalar.h"

namespace dem {

// Columns of the structure of arrays, each `stride` values long (a multiple of the widest lanes).
enum BondColumn : int {
  // constants (read)
  kColRi,
  kColRj,
  kColLength0,
  kColKn,
  kColKs,
  kColKb,
  kColKt,
  kColArea,
  kColEdgeTwist,
  kColBendToExtension,
  kColFmax,
  kColU0,
  kColUmax,
  kColKns,
  kColShearStrength,
  kColMuB,
  kColViscN,
  kColViscS,
  // history (read and written): the normal at the last step, shear force, bending moment,
  // twisting moment, damage history, secant factor
  kColNx,
  kColNy,
  kColNz,
  kColShearX,
  kColShearY,
  kColShearZ,
  kColBendX,
  kColBendY,
  kColBendZ,
  kColTwist,
  kColUHist,
  kColSecant,
  // output (written): the force on j, the torques on i and on j
  kColFx,
  kColFy,
  kColFz,
  kColTix,
  kColTiy,
  kColTiz,
  kColTjx,
  kColTjy,
  kColTjz,
  kBondColumns
};
constexpr int kFirstHistoryColumn = kColNx, kHistoryColumns = kColFx - kColNx;

// Events of one bond in one step (bits of BondKernelArgs::events).
constexpr std::int64_t kEventTension = 1, kEventShear = 2, kEventStartsSoftening = 4;

// Raw pointers only: the wider kernels are compiled for other instruction sets and must not
// instantiate any inline function that baseline code shares (no std::vector, no Eigen).
struct BondKernelArgs {
  const Real* x;   // particle positions, 3 per particle
  const Real* v;   // velocities
  const Real* w;   // spins
  const Index* i;  // first and second particle of each bond
  const Index* j;
  Real* columns;  // kBondColumns columns of `stride` values
  Index stride;
  std::int64_t* events;
  Real dt;
  Real zeta;  // viscous damping fraction (viscous kernels only)
};

// Bonds [begin, end) of the columns, begin and end multiples of the kernel's width.
using BondKernel = void (*)(const BondKernelArgs&, Index begin, Index end);

constexpr int kMaxLanes = 8;
// The lane widths this CPU runs (2, and 4 with AVX2, 8 with AVX-512F), narrowest first.
std::vector<int> available_lane_widths();
// The widest available, or the environment's ICEDEM_LANES (2, 4 or 8) if set, for the bond and
// integration kernels alike (dem/integrate_kernel.h); an unknown or unavailable value throws
// std::invalid_argument naming the variable and the allowed values.
int default_lane_width();
// Throws std::invalid_argument naming the kernel if the width is not available.
void require_lane_width(int width, const char* kernel);
// The kernel of that width, with or without viscous damping; an unavailable width throws
// std::invalid_argument.
BondKernel bond_kernel(int width, bool viscous);

}  // namespace dem
