// Rules that tie one service's config to another's. Each service checks its own file when it starts;
// these need two of them, so they are applied to the set of files a pipeline runs with: by `mri sim`
// before it starts anything, and by `mri config check <dir>` for a board's /etc/mri.
#pragma once

namespace mri::config {

// map/local must hold every voxel that can decide whether the planner accepts a state.
struct LocalMapCoverage {
  double local_radius_m = 0;  // mapping.local_radius_m: map/local's radius around mapping's odometry
  double local_rate_hz = 0;   // mapping.local_rate_hz
  double horizon_m = 0;       // planning.horizon_m: the planning region's radius around planning's odometry
  double clearance_m = 0;     // planning.robot_radius_m + planning.margin_m: how far from a state a voxel counts
  double max_speed_m_s = 0;   // admittance.safety.max_speed_m_s: the fastest the drone is commanded
};

// A state at the horizon is judged by voxels up to clearance beyond it, and the two services centre
// their regions on odometry up to one map/local period apart, in which the drone moves at most
// max_speed / local_rate:
//   local_radius_m >= horizon_m + clearance_m + max_speed_m_s / local_rate_hz
double required_local_radius_m(const LocalMapCoverage& c);

// Throws config::Error naming both keys, their values and the radius needed.
void check_local_map_coverage(const LocalMapCoverage& c);

}  // namespace mri::config
