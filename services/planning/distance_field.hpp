// A Euclidean distance field over a box around the drone, from the occupied voxels of map/local.
//
// Exact squared distances between cell centres (separable 1-D lower-envelope passes, Felzenszwalb and
// Huttenlocher) on a grid aligned with the map's voxels. clearance(p) is the distance from p's cell
// centre to the nearest occupied centre minus the voxel size (half for the voxel's extent, half for
// where p lies in its cell). Along an axis that never exceeds the distance from p to the occupied
// voxel's cube; toward a corner it can exceed it by up to (sqrt(3) - 1) x resolution (0.037 m at
// 5 cm), which the planner's margin_m (0.05 m) absorbs. The safety filter, the vehicle's guard, treats
// every cell as its circumscribed sphere.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

namespace mri::planning {

class DistanceField {
 public:
  DistanceField() = default;
  // Builds the field for the box [lo, hi] from voxel centres (x0, y0, z0, ...) at resolution_m.
  void build(const std::vector<float>& voxels_xyz, double resolution_m, const Eigen::Vector3d& lo,
             const Eigen::Vector3d& hi);
  bool empty() const { return dims_.prod() == 0; }
  // Conservative clearance (m) to the nearest occupied voxel; `far_m` outside the box or with no
  // obstacle at all.
  double clearance(const Eigen::Vector3d& p) const;
  double resolution() const { return res_; }
  // True when p's cell is itself occupied.
  bool occupied(const Eigen::Vector3d& p) const;
  // Cells reachable from `from` through cells whose clearance is at least `need` (26-connected),
  // whether `to`'s cell is among them.
  // allowed: which cell centres the search may enter besides the clearance (the planning region).
  bool connected(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double need_m,
                 const std::function<bool(const Eigen::Vector3d&)>& allowed = nullptr) const;
  // The centre of the cell reachable from `from` (as in connected) of the least cost; false when from's
  // own cell is not free or lies outside the field.
  bool best_reachable(const Eigen::Vector3d& from, double need_m, const std::function<bool(const Eigen::Vector3d&)>& allowed,
                      const std::function<double(const Eigen::Vector3d&)>& cost, Eigen::Vector3d& best) const;
  // 26-connected steps from `to` through free, allowed cells, per cell (-1: not reached); empty when
  // to's cell is outside the field or not free. steps_at reads it at a point (-1 outside).
  std::vector<std::int32_t> steps_from(const Eigen::Vector3d& to, double need_m,
                                       const std::function<bool(const Eigen::Vector3d&)>& allowed) const;
  std::int32_t steps_at(const std::vector<std::int32_t>& steps, const Eigen::Vector3d& p) const;

  static constexpr double far_m = 1e3;

 private:
  bool cell_of(const Eigen::Vector3d& p, Eigen::Vector3i& c) const;
  bool free_cell(const Eigen::Vector3i& c, double need_m) const;
  // Breadth-first over free, allowed cells from `a`; visit(cell), when given, returns true to stop.
  // Returns the steps from a per cell (-1: not reached).
  std::vector<std::int32_t> flood(const Eigen::Vector3i& a, double need_m,
                                  const std::function<bool(const Eigen::Vector3d&)>& allowed,
                                  const std::function<bool(const Eigen::Vector3i&)>& visit) const;
  Eigen::Vector3d centre(const Eigen::Vector3i& c) const { return origin_ + (c.cast<double>() + Eigen::Vector3d::Constant(0.5)) * res_; }
  std::size_t index(const Eigen::Vector3i& c) const {
    return (static_cast<std::size_t>(c.z()) * static_cast<std::size_t>(dims_.y()) + static_cast<std::size_t>(c.y())) *
               static_cast<std::size_t>(dims_.x()) + static_cast<std::size_t>(c.x());
  }
  double res_ = 0.05;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();  // corner of cell (0, 0, 0)
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  std::vector<float> dist2_;      // squared distance in cells
  std::vector<std::uint8_t> occ_;
  bool any_obstacle_ = false;
};

}  // namespace mri::planning
