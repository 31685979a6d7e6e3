// What PX4's commander and offboard mode do with an offboard companion's messages, as far as the
// simulation needs them (PX4 v1.16):
//   - it flies the trajectory setpoint only in OFFBOARD, which it enters on DO_SET_MODE (custom main
//     mode OFFBOARD) when armed and while OffboardControlMode keeps coming (its proof of life);
//   - when that stream stops for offboard_loss_s (PX4's COM_OF_LOSS_T), a fail-safe takes it to
//     AUTO_LOITER, holding where the vehicle is;
//   - in OFFBOARD with setpoints older than setpoint_timeout_s it holds where the vehicle was when they
//     stopped;
//   - DO_SET_MODE AUTO/LOITER holds where the vehicle is; NAV_LAND descends at land_speed_m_s where it
//     is and disarms on the ground; ARM_DISARM arms, or disarms on the ground only.
// No DDS: the node converts PX4's messages and calls this with the time as an argument.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "clock/clock.hpp"
#include "px4_frames.hpp"
#include "quadrotor.hpp"

namespace mri::sim {

struct Px4StandInParams {
  bool start_armed = true;
  double offboard_loss_s = 1.0;     // PX4's COM_OF_LOSS_T
  double setpoint_timeout_s = 0.5;  // older setpoints are not flown
  double land_speed_m_s = 0.5;
  double landed_below_m = 0.05;     // the vehicle counts as landed below this height
  double disarm_above_m = 0.1;      // a disarm above this height is refused (in flight)
};

// A VehicleCommand's fields that the stand-in reads.
struct Px4Command {
  std::uint32_t command = 0;
  float param1 = 0, param2 = 0, param3 = 0;
  std::uint8_t target_system = 1;  // 0: every system
};

// What a command or a step did, for the node to log and count.
enum class Px4Event {
  none,
  offboard_entered,
  offboard_refused_disarmed,
  offboard_refused_no_stream,
  loiter_entered,
  land_started,
  armed,
  disarmed,
  disarm_refused,
  unsupported_command,
  other_system,
  failsafe_offboard_loss,
  landed,
};
// How an event is reported: its log line (nullptr: none), whether that line is a warning, and the
// counter it increments (nullptr: none).
struct Px4EventReport {
  const char* text;
  bool warning;
  const char* counter;
};
const Px4EventReport& report_of(Px4Event e);

class Px4StandIn {
 public:
  // hold: where it holds before any command (the take-off position).
  Px4StandIn(Px4StandInParams params, TrackingSetpoint hold);

  void on_setpoint(const TrackingSetpoint& setpoint, Nanoseconds now);
  void on_control_mode(Nanoseconds now);  // an OffboardControlMode asking for position control
  // vehicle: the vehicle's true position and heading, where a hold starts.
  Px4Event on_command(const Px4Command& command, const Eigen::Vector3d& vehicle, double vehicle_yaw_rad, Nanoseconds now);

  struct Step {
    TrackingSetpoint setpoint;   // what the vehicle flies this step
    bool fresh = false;          // an offboard setpoint, not a hold
    bool motors_on = true;       // false while disarmed
    Px4Event event = Px4Event::none;
  };
  // One physics step of dt_s at now.
  Step step(Nanoseconds now, double dt_s, const Eigen::Vector3d& vehicle, double vehicle_yaw_rad);

  bool armed() const { return armed_; }
  std::uint8_t nav_state() const { return nav_state_; }
  bool failsafe() const { return failsafe_; }
  // True once after the state changed (VehicleStatus is then sent at once).
  bool take_status_changed();

 private:
  void hold_at(const Eigen::Vector3d& vehicle, double yaw_rad);
  bool proof_of_life(Nanoseconds now) const;

  Px4StandInParams params_;
  bool armed_;
  std::uint8_t nav_state_ = px4::kNavStateAutoLoiter;
  bool failsafe_ = false;
  bool status_changed_ = true;
  TrackingSetpoint setpoint_, hold_;
  std::optional<Nanoseconds> setpoint_ns_, mode_ns_;  // when the last of each arrived
  bool was_fresh_ = false;
};

}  // namespace mri::sim
