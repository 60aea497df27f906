// Basic types of the DEM kernel. SI units everywhere inside dem/.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <cstdint>

namespace dem {

using Real = double;
using Vec3 = Eigen::Vector3d;
using Index = std::int32_t;  // particle, bond and wall indices
using Step = std::int64_t;   // time-step counter

constexpr Real kPi = 3.14159265358979323846;

}  // namespace dem
