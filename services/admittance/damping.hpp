// Variable damping of the APVI mode: D = f(theta), theta the angle between F_v and the path segment.
#pragma once

#include <Eigen/Core>

namespace mri::admittance {

enum class DampingFunction { linear = 0, squared = 1, exponential = 2 };

// theta = acos(l^T F / |F|) in [0, pi]; 0 when |F| or |l| is (numerically) zero.
double force_angle(const Eigen::Vector3d& segment_direction, const Eigen::Vector3d& force);

// f(0) = d_min, f(pi) = d_max, continuous and increasing on [0, pi]:
//   linear       d_min + (d_max - d_min) theta / pi
//   squared      d_min + (d_max - d_min) (theta / pi)^2
//   exponential  d_min (d_max / d_min)^(theta / pi)
double damping(DampingFunction fn, double theta_rad, double d_min, double d_max);

}  // namespace mri::admittance
