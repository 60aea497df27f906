// The scalar types of the DEM kernel, without Eigen: the kernels compiled for wider instruction
// sets (dem/bond_kernel_avx2.cpp, dem/bond_kernel_avx512.cpp) include only this.
#pragma once

#include <cstdint>

namespace dem {

using Real = double;
using Index = std::int32_t;  // particle, bond and wall indices
using Step = std::int64_t;   // time-step counter

constexpr Real kPi = 3.14159265358979323846;

}  // namespace dem
