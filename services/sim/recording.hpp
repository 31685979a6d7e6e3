// What a run's recording holds for the report (read from recording.mcap by recording_mcap.hpp).
// Times are seconds since the recorder started, on the pipeline's shared clock. Positions in m and
// forces in N, in W.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "clock/clock.hpp"

namespace mri::sim {

struct PoseSeries {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> p;
};

struct StateSeries {  // control/state, one row per control step
  std::vector<double> t;
  std::vector<Eigen::Vector3d> reference, commanded, user_force, repulsive_force, damping;
  std::vector<Eigen::Vector3d> commanded_velocity;  // empty in recordings made before it was kept
  std::vector<double> theta;
  std::vector<int> mode, hold;
  std::vector<int> safety;                   // AdmittanceState.safety bits; empty in older recordings
  std::vector<double> vehicle_clearance_m;   // the measured vehicle to the nearest keep-out boundary
};

struct RecordedPath {
  double t_s = 0;
  std::vector<Eigen::Vector3d> points;
};

// The wire's numbers as a recording keeps them. The recorder, which reads the messages, binds each
// to the IDL's constant with a static_assert.
namespace recorded {
inline constexpr int kGoalSet = 1, kGoalCancel = 2;                            // Goal ACTION_*
inline constexpr int kPlannerFollowing = 2, kPlannerReached = 3, kPlannerPaused = 5;  // PlannerStatus STATE_*
inline constexpr int kModeFpvi = 0, kModeApvi = 1;                              // InteractionMode MODE_*
inline constexpr int kHoldNone = 0;                                           // AdmittanceState HOLD_NONE
}  // namespace recorded

struct RecordedGoal {
  double t_s = 0;
  std::uint32_t id = 0;
  int action = 0;  // recorded::kGoalSet or kGoalCancel
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

struct RecordedStatus {
  double t_s = 0;
  std::uint32_t goal_id = 0;
  int state = 0, reason = 0;
  std::string detail;
};

struct RecordedMode {
  double t_s = 0;
  int mode = 0, damping_function = 0;
};

struct RecordedVoxel {
  float x = 0, y = 0, z = 0;
  std::uint32_t source = 0;  // bit 0 robot, bit 1 device
};

struct RecordedEvent {  // sim/events: the person's steps and link drops
  double t_s = 0;
  std::string kind, text;
};

struct ServiceRecord {
  std::vector<std::uint32_t> pids;  // every process id seen; more than one means it restarted
  int state = 0, worst_state = 0;
  std::string message;
  std::map<std::string, std::uint64_t> counters;  // the last report's
};

struct Recording {
  Nanoseconds start_ns = 0, end_ns = 0;
  PoseSeries odometry, truth;
  StateSeries state;
  std::vector<RecordedPath> paths;
  std::vector<RecordedGoal> goals;
  std::vector<RecordedStatus> statuses;
  std::vector<RecordedMode> modes;
  std::vector<RecordedVoxel> voxels;  // the last map/voxels
  std::vector<double> map_t;          // every map/voxels: when, and how many occupied voxels
  std::vector<std::size_t> map_occupied;
  std::vector<RecordedEvent> events;
  std::uint64_t setpoints_received = 0, setpoints_lost = 0;  // control/setpoint, reliable: lost must stay 0
  double resolution_m = 0.05;
  std::vector<double> cloud_to_local_s;
  // The chain from the person's pull to the vehicle, one figure per headset input (marker or pinch)
  // that a pulling force carried, from the stamps each hop writes: the input's arrival at the gateway
  // (VirtualForce.input_stamp), the force (its header stamp), the first control step that used it
  // (AdmittanceState.force_stamp, its header stamp), and that step's setpoint reaching the simulated
  // vehicle (its setpoint trace, join_setpoint_trace).
  struct PullChain {
    std::vector<double> input_to_force_s, force_to_step_s, step_to_setpoint_s, input_to_setpoint_s;
    std::vector<std::pair<Nanoseconds, Nanoseconds>> steps;  // (step stamp, input stamp) of each chain
  } pull;
  std::map<std::string, ServiceRecord> services;
};

}  // namespace mri::sim
