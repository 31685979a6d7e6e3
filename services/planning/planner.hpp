// OMPL RRT* in a local horizon around the drone. The planner knows the world only through its
// validity checker: inside the horizon and the geofence, and at least robot radius + margin from the
// nearest occupied voxel (a distance field built from map/local). Edges are checked along their length.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "distance_field.hpp"

namespace mri::planning {

// Matches mri_msgs PlannerStatus_Constants::REASON_*.
enum class Reason : std::uint8_t {
  none = 0,
  no_map = 1,
  start_occupied = 2,
  goal_occupied = 3,
  unreachable = 4,
  timeout = 5,
  goal_invalid = 6,
  cancelled = 7,
};
const char* to_string(Reason r);

struct PlannerParams {
  double horizon_m = 3.0;         // radius of the planning region around the drone
  bool disc = false;              // true: plan in x, y at altitude_m (a disc); false: a sphere
  double altitude_m = 0.8;
  double robot_radius_m = 0.2;
  double margin_m = 0.05;
  double time_budget_s = 0.2;     // per plan
  bool stop_at_first_solution = false;
  // When RRT* finds no path in its budget but the distance field's corridor links the drone to the
  // target, fly the corridor (shortened) instead of failing.
  bool corridor_fallback = true;
  double range_m = 0.5;           // RRT* extension step
  // Share of RRT*'s samples drawn near the distance field's chain of free cells from the drone to the
  // target (Gaussian about a point of it, guide_sigma_m per axis); the rest are uniform over the
  // region, which keeps RRT*'s asymptotic optimality. 0: uniform only. The chain prefers room: a
  // cell nearer than guide_clearance_m to an obstacle costs more (DistanceField::chain), so where a
  // wide door and a narrow gap lead the same way the guide takes the door, as uniform sampling nearly
  // always did; where a gap is the only way, it leads through it, and the first path is found much
  // sooner (mri_bench_planning).
  double guide_bias = 0.5;
  double guide_sigma_m = 0.1;
  double guide_clearance_m = 0.6;
  double max_spacing_m = 0.5;     // setpoints P_Si at most this far apart
  double goal_tolerance_m = 0.05;
  Eigen::Vector3d geofence_min_m{-20, -20, 0.0};
  Eigen::Vector3d geofence_max_m{20, 20, 3.0};
  unsigned seed = 0;              // > 0: repeatable plans (tests, benchmarks)
};

struct PlanResult {
  Reason reason = Reason::none;   // none: path holds a valid path
  std::vector<Eigen::Vector3d> path;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // the goal, or the best reachable point toward it
  bool target_is_goal = false;
  // The goal, or the way to it, lies in unobserved space: the target is the reachable observed point
  // nearest to it (or nothing came nearer), and planning goes on as the map grows.
  bool toward_unobserved = false;
  double cost_m = 0;              // path length
  double time_s = 0;              // planning time
  double first_solution_s = -1;   // time to the first exact solution
  bool corridor = false;          // the path is the distance field's corridor, not RRT*'s
  bool guided = false;            // RRT* sampled along the distance field's chain (guide_bias)
  std::string detail;
};

class Planner {
 public:
  explicit Planner(PlannerParams params = {});

  // The occupied voxels around `center` (the drone) at resolution_m; the field covers the horizon.
  // unknown_xyz: the centres of the cells (edge unknown_cell_m) on the border of unobserved space, kept
  // out like occupied voxels; a goal that is clear of occupied voxels but not of unobserved space is
  // approached as far as observed space allows.
  void set_map(const std::vector<float>& voxels_xyz, double resolution_m, const Eigen::Vector3d& center,
               const std::vector<float>& unknown_xyz = {}, double unknown_cell_m = 0);
  bool has_map() const { return has_map_; }

  double required_clearance() const { return params_.robot_radius_m + params_.margin_m; }
  double clearance(const Eigen::Vector3d& p) const { return field_.clearance(p); }
  // Whether p keeps required_clearance() from every occupied voxel's cube.
  bool clear(const Eigen::Vector3d& p) const { return field_.clear(p, required_clearance()); }
  // Valid state: finite, inside the geofence and the horizon, clear of obstacles.
  bool state_valid(const Eigen::Vector3d& p) const;
  // Every point of the segment, at a quarter voxel, is valid.
  bool motion_valid(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;
  bool path_valid(const std::vector<Eigen::Vector3d>& path) const;
  // Every edge keeps its clearance and stays in the geofence (the horizon may have moved on).
  bool path_clear(const std::vector<Eigen::Vector3d>& path) const;

  PlanResult plan(const Eigen::Vector3d& start, const Eigen::Vector3d& goal);
  const PlannerParams& params() const { return params_; }
  const Eigen::Vector3d& center() const { return center_; }

 private:
  bool in_region(const Eigen::Vector3d& p) const;
  // Calls ok at the edge check's points of the segment a-b; false at the first that fails.
  bool edge_samples(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                    const std::function<bool(const Eigen::Vector3d&)>& ok) const;
  // The cells a connectivity search may enter: the horizon (and, on a disc, the altitude's layer).
  std::function<bool(const Eigen::Vector3d&)> region_predicate() const;
  bool choose_target(const Eigen::Vector3d& start, const Eigen::Vector3d& goal, PlanResult& r) const;
  // The reachable valid point nearest to the goal, for a goal behind unobserved space.
  bool approach(const Eigen::Vector3d& start, const Eigen::Vector3d& goal, PlanResult& r) const;
  // At least the required clearance from every occupied voxel (unobserved space not counted).
  bool clear_of_occupied(const Eigen::Vector3d& p) const;
  std::vector<Eigen::Vector3d> densify(const std::vector<Eigen::Vector3d>& path) const;
  // A path along the distance field's corridor from start to target: down the breadth-first steps
  // toward the target through cell centres that are valid states, then shortened where a straight
  // edge is valid. What the planner flies when RRT* finds nothing in its budget although the
  // corridor exists (a narrow passage the samples missed, a loaded machine). False when no such
  // chain of valid centres exists.
  bool corridor_path(const Eigen::Vector3d& start, const Eigen::Vector3d& target, std::vector<Eigen::Vector3d>& out) const;

  PlannerParams params_;
  // The last plan sampled along the guide and found no path in its budget: the next one samples
  // uniformly, so that a guide RRT* cannot follow (a chain through cells that only might hold a clear
  // state) never fails plan after plan.
  bool guide_failed_ = false;
  DistanceField field_;
  std::vector<float> occupied_;  // the occupied voxels in the field's box (unobserved space left out)
  bool has_unknown_ = false;
  Eigen::Vector3d field_lo_ = Eigen::Vector3d::Zero(), field_hi_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d center_ = Eigen::Vector3d::Zero();
  bool has_map_ = false;
};

}  // namespace mri::planning
