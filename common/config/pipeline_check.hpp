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

// The vehicle as the planner and the admittance's safety layer see it. Both keep its body and the
// margin from what the map holds and its setpoints in one box; a planner that knows a smaller
// vehicle plans paths the safety layer stops on, a larger one refuses gaps the vehicle fits.
struct VehicleAgreement {
  double planning_robot_radius_m = 0, admittance_robot_radius_m = 0;  // planning.robot_radius_m, admittance.safety.robot_radius_m
  double planning_margin_m = 0, admittance_margin_m = 0;              // planning.margin_m, admittance.safety.obstacle_margin_m
  double planning_geofence_min_m[3] = {0, 0, 0}, admittance_geofence_min_m[3] = {0, 0, 0};
  double planning_geofence_max_m[3] = {0, 0, 0}, admittance_geofence_max_m[3] = {0, 0, 0};
  // Fixed-altitude flight on both sides (planning.region disc, admittance.fixed_altitude.enabled):
  // then planning.altitude_m and admittance.fixed_altitude.altitude_m must be the same height.
  bool planning_disc = false, admittance_fixed_altitude = false;
  double planning_altitude_m = 0, admittance_altitude_m = 0;
};

// Throws config::Error naming the first pair of keys that differ, with both values.
void check_vehicle_agreement(const VehicleAgreement& v);

}  // namespace mri::config
