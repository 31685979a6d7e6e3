// The safety layer between the admittance and the flight stack.
//
// The output follows the desired setpoint through a saturated tracker: speed and acceleration are
// limited, position integrates the limited velocity (so position, velocity and acceleration stay
// consistent and the output never jumps), the geofence box is never left (a setpoint already outside
// may only move back in), and the commanded position never moves deeper into obstacles inflated by
// the robot radius plus margin and half a voxel (motion toward them is removed, motion along them
// kept). HOLD decelerates to a stop at the acceleration limit.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace mri::admittance {

struct SafetyParams {
  double max_speed_m_s = 1.5;
  double max_acceleration_m_s2 = 3.0;
  double tracking_gain_per_s = 8.0;  // pulls the output onto the desired position
  Eigen::Vector3d geofence_min_m{-20, -20, 0.0};
  Eigen::Vector3d geofence_max_m{20, 20, 3.0};
  double inflation_m = 0.25;             // robot radius plus margin
  double clearance_tolerance_m = 0.005;  // how far below inflation_m a slide along an obstacle may dip
};

struct SafetyOutput {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
  bool limited = false;   // any rule changed the desired motion
  bool geofenced = false;
  bool obstacle_blocked = false;
};

// Distance from p to the nearest of the voxel centres (x0, y0, z0, ...); +inf when there are none.
// nearest receives that voxel's centre.
double nearest_voxel(const Eigen::Vector3d& p, const std::vector<float>& voxels_xyz, Eigen::Vector3d* nearest);

class SafetyFilter {
 public:
  explicit SafetyFilter(SafetyParams params = {}) : params_(params) {}
  // The voxel edge of the map the voxels come from. A surface inside an occupied voxel may lie up to
  // half an edge nearer than its centre, so the boundary is kept that much further out.
  void set_voxel_size(double edge_m) { voxel_half_m_ = std::isfinite(edge_m) && edge_m > 0 ? 0.5 * edge_m : 0.0; }
  // The distance kept from voxel centres: inflation_m plus half a voxel.
  double boundary_m() const { return params_.inflation_m + voxel_half_m_; }
  void reset(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity = Eigen::Vector3d::Zero());
  // One step of dt seconds toward the desired position and velocity (ignored when hold).
  SafetyOutput step(const Eigen::Vector3d& desired_position, const Eigen::Vector3d& desired_velocity,
                    const std::vector<float>& voxels_xyz, double dt_s, bool hold);
  const Eigen::Vector3d& position() const { return p_; }
  const Eigen::Vector3d& velocity() const { return v_; }
  const SafetyParams& params() const { return params_; }

 private:
  SafetyParams params_;
  double voxel_half_m_ = 0;
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_ = Eigen::Vector3d::Zero();
};

}  // namespace mri::admittance
