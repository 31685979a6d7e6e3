// Checks of the admittance service's inputs, before anything reaches the controller.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace mri::admittance {

inline bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// A rotation quaternion must be finite and of unit norm (within tolerance); a zero one is rejected.
inline bool valid_rotation(double x, double y, double z, double w, double tolerance = 1e-2) {
  const double n2 = x * x + y * y + z * z + w * w;
  return std::isfinite(n2) && std::abs(std::sqrt(n2) - 1.0) <= tolerance;
}

// Yaw of the body x axis about W's z, from a unit quaternion.
inline double yaw_of(double x, double y, double z, double w) {
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

struct PathCheck {
  std::vector<Eigen::Vector3d> points;  // consecutive repeats removed
  std::size_t repeated_removed = 0;
  std::string error;  // non-empty: reject the whole path
};

// Rejects a path with a non-finite point or more than max_points; removes consecutive repeated
// points (closer than 1 mm). A path left with fewer than 2 points is valid and means "no path".
inline PathCheck check_path(const std::vector<Eigen::Vector3d>& in, std::size_t max_points) {
  PathCheck r;
  if (in.size() > max_points) {
    r.error = "path has " + std::to_string(in.size()) + " points, more than " + std::to_string(max_points);
    return r;
  }
  for (const auto& p : in) {
    if (!finite(p)) {
      r.error = "path has a non-finite point";
      r.points.clear();
      return r;
    }
    if (!r.points.empty() && (r.points.back() - p).norm() < 1e-3) {
      ++r.repeated_removed;
      continue;
    }
    r.points.push_back(p);
  }
  return r;
}

}  // namespace mri::admittance
