// The variable admittance controller of the paper (FPVI and APVI), with its safety layer.
//
// Inputs arrive as events (odometry, the user's force, the local map, the planner's path, mode and
// status); step() advances the controller by dt at time now and returns the setpoint and the state.
// It reads no clock and includes no DDS.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "clock/clock.hpp"  // Nanoseconds
#include "damping.hpp"
#include "mass_spring_damper.hpp"
#include "path_reference.hpp"
#include "repulsion.hpp"
#include "safety.hpp"

namespace mri::admittance {

enum class Mode : std::uint8_t { fpvi = 0, apvi = 1 };

// Matches mri_msgs AdmittanceState_Constants::HOLD_*.
enum class HoldReason : std::uint8_t {
  none = 0,
  odometry_stale = 1,
  force_liveliness_lost = 2,
  force_deadline_missed = 3,
  no_odometry = 4,
  no_force = 5,
};
const char* to_string(HoldReason reason);

struct ControllerParams {
  Eigen::Vector3d mass_kg{2.4, 2.4, 2.4};
  Eigen::Vector3d stiffness_kg_s2{20, 20, 20};
  Eigen::Vector3d fpvi_damping_kg_s{20, 20, 20};
  Eigen::Vector3d apvi_damping_min_kg_s{1, 1, 1};
  Eigen::Vector3d apvi_damping_max_kg_s{70, 70, 70};
  DampingFunction damping_function = DampingFunction::linear;
  RepulsionParams repulsion;
  bool repulsion_in_apvi = true;
  SafetyParams safety;
  double max_user_force_n = 40;           // larger forces are scaled down to this
  double odometry_timeout_s = 0.1;        // older odometry: HOLD
  double force_timeout_s = 0.3;           // no force sample for this long: HOLD
  bool fixed_altitude = false;            // the paper flies at a constant height
  double altitude_m = 0.8;
  double segment_advance_radius_m = 0.15;
  double segment_advance_max_offset_m = 0.6;  // past a segment's end only this near it (the bypass bound)
  // When the reference jumps (mode change, new path, next segment, resume after HOLD) it is blended
  // from where it was to where it now is over this time, so p_c never steps.
  double handover_s = 1.5;
  // Heading: the drone turns toward the person's horizontal pull (when above yaw_min_force_n) at up
  // to yaw_rate_rad_s, so its forward camera sees where it is pulled: unobserved space is kept out, and
  // a drone that never looks sideways could never be pulled sideways. Off: the heading at start is kept.
  bool yaw_follows_pull = true;
  double yaw_rate_rad_s = 1.0;
  double yaw_min_force_n = 2.0;
};

struct OdometryInput {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m, W
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s, W
  double yaw_rad = 0;
  Nanoseconds received_ns = 0;
};

struct ForceInput {
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();            // F_usr, W
  Eigen::Vector3d marker_position = Eigen::Vector3d::Zero();    // p^_u, W
  Eigen::Vector3d marker_velocity = Eigen::Vector3d::Zero();    // v^_u, W
  bool active = false;                                          // pinch held
  Nanoseconds received_ns = 0;
  Nanoseconds stamp_ns = 0;  // when the gateway computed it (its header stamp): carried to the output
};

struct ControllerOutput {
  bool publish_setpoint = false;  // false until odometry has been seen
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // p_c after the safety layer
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
  double yaw_rad = 0;
  double yaw_rate_rad_s = 0;
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();     // p_r
  Eigen::Vector3d user_force = Eigen::Vector3d::Zero();    // F_usr
  Eigen::Vector3d repulsive_force = Eigen::Vector3d::Zero();
  Eigen::Vector3d virtual_force = Eigen::Vector3d::Zero(); // F_v
  Eigen::Vector3d damping = Eigen::Vector3d::Zero();
  double theta_rad = 0;
  Mode mode = Mode::fpvi;
  std::size_t segment_index = 0;
  HoldReason hold = HoldReason::no_odometry;
  bool safety_limited = false;
  bool safety_governed = false;  // the braking governor slowed the approach to an obstacle or unknown space
  bool unmapped = false;         // no map yet: the vehicle is held where it is
  double vehicle_clearance_m = INFINITY;  // measured vehicle to the nearest keep-out boundary
  Nanoseconds force_stamp_ns = 0;         // stamp_ns of the force this step used (0: none, holding)
};

class Controller {
 public:
  explicit Controller(ControllerParams params = {});

  void on_odometry(const OdometryInput& odometry);
  void on_force(const ForceInput& force);
  void on_force_liveliness(bool alive);
  // Occupied voxel centres (x0, y0, z0, ...) in W, shared with whoever else reads the map.
  // voxel_edge_m: the map's resolution (the safety boundary keeps half a voxel more). unknown_xyz: the
  // centres of unobserved cells bordering observed space, of edge unknown_edge_m.
  void on_local_map(std::shared_ptr<const std::vector<float>> voxels_xyz, double voxel_edge_m = 0,
                    std::shared_ptr<const std::vector<float>> unknown_xyz = nullptr, double unknown_edge_m = 0);
  // A new path P_S0..P_SN (>= 2 points; fewer clears it), stamped when the planner made it.
  void on_path(std::vector<Eigen::Vector3d> points, Nanoseconds stamp_ns);
  // The mode the person asks for, with a damping function; none keeps the configured one.
  void on_mode(Mode requested, std::optional<DampingFunction> fn = std::nullopt);
  // The planner finished with the goal (reached, cancelled, unreachable) at stamp: back to FPVI until a
  // path newer than that arrives. Stamps make the order of latched samples at start-up irrelevant.
  void on_goal_finished(Nanoseconds stamp_ns);

  ControllerOutput step(Nanoseconds now_ns, double dt_s);

  const ControllerParams& params() const { return params_; }
  Mode mode() const { return mode_; }

 private:
  HoldReason hold_reason(Nanoseconds now) const;
  void rebase(const Eigen::Vector3d& p_r, const Eigen::Vector3d& v_r);
  // p_r and its velocity with the hand-over blend applied; starts a blend when one was requested.
  void blend(Nanoseconds now, Eigen::Vector3d& p_r, Eigen::Vector3d& v_r);

  ControllerParams params_;
  DampingFunction configured_damping_;  // params.damping_function as configured
  SafetyFilter safety_;
  RepulsionField field_;
  PathReference path_;
  Nanoseconds path_stamp_ns_ = -1;
  Nanoseconds finished_stamp_ns_ = -1;
  bool path_usable() const { return path_.active() && path_stamp_ns_ > finished_stamp_ns_; }
  Mode requested_ = Mode::fpvi;
  Mode mode_ = Mode::fpvi;
  std::optional<OdometryInput> odometry_;
  std::optional<ForceInput> force_;
  bool force_alive_ = true;
  KeepOut keep_;
  bool initialised_ = false;
  bool blend_requested_ = false;
  Eigen::Vector3d blend_offset_ = Eigen::Vector3d::Zero();
  Nanoseconds blend_start_ns_ = 0;
  HoldReason hold_ = HoldReason::no_odometry;
  Nanoseconds hold_since_ns_ = 0;
  AxisState axes_[3];
  Eigen::Vector3d last_reference_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d marker_ = Eigen::Vector3d::Zero();
  double yaw_rad_ = 0;
};

}  // namespace mri::admittance
