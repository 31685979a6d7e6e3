// Variable damping of the APVI mode: D = f(theta), theta the angle between F_v and the path segment.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

namespace mri::admittance {

// The numbers are mri_msgs InteractionMode DAMPING_* (bound by static_assert where the IDL is seen).
enum class DampingFunction { linear = 0, squared = 1, exponential = 2 };

// The one mapping between the functions and their names (config, scripts, the headset page).
const char* damping_name(DampingFunction fn);
std::optional<DampingFunction> parse_damping(const std::string& name);
// A wire number: 0-2 a function; kDampingConfigured (255) keeps the configured one (nullopt);
// false for anything else.
constexpr unsigned kDampingConfigured = 255;
bool damping_from_wire(unsigned value, std::optional<DampingFunction>& fn);

// theta = acos(l^T F / |F|) in [0, pi]; 0 when |F| or |l| is (numerically) zero.
double force_angle(const Eigen::Vector3d& segment_direction, const Eigen::Vector3d& force);

// f(0) = d_min, f(pi) = d_max, continuous and increasing on [0, pi]:
//   linear       d_min + (d_max - d_min) theta / pi
//   squared      d_min + (d_max - d_min) (theta / pi)^2
//   exponential  d_min (d_max / d_min)^(theta / pi)
double damping(DampingFunction fn, double theta_rad, double d_min, double d_max);

}  // namespace mri::admittance
