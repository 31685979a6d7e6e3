#include "path_reference.hpp"

#include <algorithm>
#include <limits>

namespace mri::admittance {

void PathReference::set_path(std::vector<Eigen::Vector3d> points, const Eigen::Vector3d& drone) {
  points_ = std::move(points);
  index_ = 1;
  if (points_.size() < 2) return;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < points_.size(); ++i) {
    const double d = (project_onto_segment(drone, points_[i - 1], points_[i]).point - drone).squaredNorm();
    if (d < best - 1e-12) {
      best = d;
      index_ = i;
    }
  }
}

void PathReference::clear() {
  points_.clear();
  index_ = 1;
}

void PathReference::advance(const Eigen::Vector3d& drone, double advance_radius_m, double max_offset_m) {
  while (active() && index_ + 1 < points_.size()) {
    const Projection p = project_onto_segment(drone, points_[index_ - 1], points_[index_]);
    const double to_end = (drone - points_[index_]).norm();
    if (to_end <= advance_radius_m || (p.t >= 1.0 && to_end <= max_offset_m)) ++index_;
    else break;
  }
  // A drone guided past part of the path (the person's bypass) rejoins it further on: a later segment
  // nearer than the current one by more than the advance radius becomes the current one.
  if (!active()) return;
  const double current = (drone - project_onto_segment(drone, points_[index_ - 1], points_[index_]).point).norm();
  double best = current - advance_radius_m;
  std::size_t best_index = index_;
  for (std::size_t j = index_ + 1; j < points_.size(); ++j) {
    const double d = (drone - project_onto_segment(drone, points_[j - 1], points_[j]).point).norm();
    if (d < best) {
      best = d;
      best_index = j;
    }
  }
  index_ = best_index;
}

Projection PathReference::reference(const Eigen::Vector3d& q) const {
  if (!active()) return Projection{q, 0};
  return project_onto_segment(q, points_[index_ - 1], points_[index_]);
}

Eigen::Vector3d PathReference::reference_velocity(const Eigen::Vector3d& q, const Eigen::Vector3d& qv) const {
  if (!active()) return qv;
  const Projection p = reference(q);
  if (p.t <= 0.0 || p.t >= 1.0) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d l = direction();
  return l * l.dot(qv);
}

Eigen::Vector3d PathReference::direction() const {
  if (!active()) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d d = points_[index_] - points_[index_ - 1];
  const double n = d.norm();
  return n > 1e-9 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::Zero();
}

bool PathReference::at_end(const Eigen::Vector3d& drone, double radius_m) const {
  return active() && index_ + 1 == points_.size() && (drone - points_.back()).norm() <= radius_m;
}

}  // namespace mri::admittance
