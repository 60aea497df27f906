// Basic types of the DEM kernel. SI units everywhere inside dem/.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

#include "dem/scalar.h"

namespace dem {

using Vec3 = Eigen::Vector3d;

}  // namespace dem
