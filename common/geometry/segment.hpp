// Points and segments in 3-D.
#pragma once

#include <Eigen/Core>
#include <algorithm>

namespace mri::geometry {

struct Projection {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // closest point of the segment, clamped to it
  double t = 0;                                     // 0 at the segment start, 1 at its end (unclamped)
};

// Projects q onto segment [a, b]; a degenerate segment (a == b) gives a with t = 1.
inline Projection project_onto_segment(const Eigen::Vector3d& q, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  Projection p;
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (!(len2 > 1e-18)) {
    p.point = a;
    p.t = 1.0;
    return p;
  }
  p.t = (q - a).dot(ab) / len2;
  p.point = a + std::clamp(p.t, 0.0, 1.0) * ab;
  return p;
}

}  // namespace mri::geometry
