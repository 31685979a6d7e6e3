// The APVI reference: the marker projected onto the current segment [P_S(i-1), P_Si] of the path.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "geometry/segment.hpp"

namespace mri::admittance {

using geometry::Projection;
using geometry::project_onto_segment;

class PathReference {
 public:
  // Takes a new path; the current segment becomes the one nearest to `drone`. Needs >= 2 points.
  void set_path(std::vector<Eigen::Vector3d> points, const Eigen::Vector3d& drone);
  void clear();
  bool active() const { return points_.size() >= 2; }

  // Advances the segment index while the drone has passed the current segment's end: within
  // advance_radius_m of P_Si, or its projection at t >= 1 with the drone within max_offset_m of P_Si (a
  // drone far to the side has not passed it, it is being taken round); and to a later segment that is
  // nearer to the drone than the current one by more than advance_radius_m (a bypass that rejoins the
  // path further on); never back, never beyond the last segment.
  void advance(const Eigen::Vector3d& drone, double advance_radius_m, double max_offset_m);

  // p_r: q projected onto the current segment. velocity: q's velocity along it (0 when clamped).
  Projection reference(const Eigen::Vector3d& q) const;
  Eigen::Vector3d reference_velocity(const Eigen::Vector3d& q, const Eigen::Vector3d& q_velocity) const;

  // Unit direction l_i of the current segment (zero for a degenerate one).
  Eigen::Vector3d direction() const;
  // i in [1, N]: the segment from P_S(i-1) to P_Si.
  std::size_t segment_index() const { return index_; }
  const std::vector<Eigen::Vector3d>& points() const { return points_; }
  // True when the current segment is the last and the drone is within radius of its end.
  bool at_end(const Eigen::Vector3d& drone, double radius_m) const;

 private:
  std::vector<Eigen::Vector3d> points_;
  std::size_t index_ = 1;
};

}  // namespace mri::admittance
