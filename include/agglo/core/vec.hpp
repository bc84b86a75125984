// Vector types used throughout agglo: 3-vectors of doubles (SI units) from Eigen.
//
// Eigen::Vector3d is not a "fixed-size vectorizable" type, so it carries no alignment requirement and may live in
// std::vector and in users' structs freely.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace agglo {

using vec3 = Eigen::Vector3d;
using mat3 = Eigen::Matrix3d;

}  // namespace agglo
