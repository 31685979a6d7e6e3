// A Euclidean distance field over a box around the drone, from the occupied voxels of map/local.
//
// Exact squared distances between cell centres (separable 1-D lower-envelope passes, Felzenszwalb and
// Huttenlocher) on a grid aligned with the map's voxels. Clearance is the exact distance from a point
// to the nearest occupied voxel's cube: the centre distances bound it from both sides (within half a
// cell's diagonal plus half a voxel), and where the bounds straddle the question asked, the cubes
// near the point are measured one by one. A gap is therefore passable exactly when the drone's
// sphere of robot_radius + margin fits between the voxels' cubes, at any angle to the grid.
// The flood fills that check reachability enter every cell that may hold a clear point, so they
// never refuse what the point checks accept.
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
  // Distance (m) from p to the nearest occupied voxel's cube: exact up to exact_within_m, a lower
  // bound beyond; `far_m` outside the box or with no obstacle at all.
  double clearance(const Eigen::Vector3d& p) const;
  // Whether every occupied voxel's cube is at least need_m from p (exact).
  bool clear(const Eigen::Vector3d& p, double need_m) const;
  double resolution() const { return res_; }
  // True when p's cell is itself occupied.
  bool occupied(const Eigen::Vector3d& p) const;
  // Cells reachable from `from` through cells that may hold a point of clearance `need` (26-connected),
  // whether `to`'s cell is among them.
  // allowed: which cell centres the search may enter besides the clearance (the planning region).
  bool connected(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double need_m,
                 const std::function<bool(const Eigen::Vector3d&)>& allowed = nullptr) const;
  // The centres of a chain of cells from `from`'s cell to `to`'s, each a neighbour of the one before,
  // through the cells connected() goes through; empty when connected() would be false (or either
  // lies outside the field). prefer_m 0: not the shortest chain, the first that a best-first search
  // finds. prefer_m > 0: the cheapest chain when a step into a cell whose centre is nearer than
  // prefer_m to an obstacle costs up to five times its length (none at all: 5x), so that of a wide
  // door and a narrow gap of about the same length the chain takes the door.
  std::vector<Eigen::Vector3d> chain(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double need_m,
                                     const std::function<bool(const Eigen::Vector3d&)>& allowed = nullptr,
                                     double prefer_m = 0) const;
  // Of the cells reachable from `from` (as in connected) whose centres are clear, the centre of least
  // cost; false when there is none, or from's own cell is not free or lies outside the field.
  bool best_reachable(const Eigen::Vector3d& from, double need_m, const std::function<bool(const Eigen::Vector3d&)>& allowed,
                      const std::function<double(const Eigen::Vector3d&)>& cost, Eigen::Vector3d& best) const;
  // 26-connected steps from `to` through free, allowed cells, per cell (-1: not reached); empty when
  // to's cell is outside the field or not free. steps_at reads it at a point (-1 outside).
  std::vector<std::int32_t> steps_from(const Eigen::Vector3d& to, double need_m,
                                       const std::function<bool(const Eigen::Vector3d&)>& allowed) const;
  std::int32_t steps_at(const std::vector<std::int32_t>& steps, const Eigen::Vector3d& p) const;
  // The centre of p's cell; false outside the field.
  bool cell_centre(const Eigen::Vector3d& p, Eigen::Vector3d& out) const {
    Eigen::Vector3i c;
    if (!cell_of(p, c)) return false;
    out = centre(c);
    return true;
  }

  static constexpr double far_m = 1e3;
  static constexpr double exact_within_m = 1.0;  // clearance() is exact below this

 private:
  bool cell_of(const Eigen::Vector3d& p, Eigen::Vector3i& c) const;
  double cube_distance(const Eigen::Vector3d& p, const Eigen::Vector3i& voxel) const;
  // The least cube distance from p (in cell c) over the occupied voxels, if below within_m (else
  // within_m); returns at once when one is below stop_below_m.
  double nearest_cube(const Eigen::Vector3d& p, const Eigen::Vector3i& c, double within_m, double stop_below_m) const;
  bool free_cell(const Eigen::Vector3i& c, double need_m) const;
  // free_cell(c, need_m) holds when c's squared centre distance (cells) is at least this.
  float free_cell_d2(double need_m) const;
  Eigen::Vector3i cell_at(std::size_t i) const {  // the inverse of index()
    const std::size_t nx = static_cast<std::size_t>(dims_.x()), ny = static_cast<std::size_t>(dims_.y());
    return {static_cast<int>(i % nx), static_cast<int>((i / nx) % ny), static_cast<int>(i / (nx * ny))};
  }
  // The cell indices of chain(); centres, when given, gets their centres.
  std::vector<std::uint32_t> chain(const Eigen::Vector3i& a, const Eigen::Vector3i& b, double need_m,
                                   const std::function<bool(const Eigen::Vector3d&)>& allowed,
                                   std::vector<Eigen::Vector3d>* centres, double prefer_m = 0) const;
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
