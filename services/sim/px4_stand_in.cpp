#include "px4_stand_in.hpp"

#include <algorithm>
#include <cmath>

namespace mri::sim {

const Px4EventReport& report_of(Px4Event e) {
  // In the order of Px4Event.
  static const Px4EventReport table[] = {
      {nullptr, false, nullptr},                                                         // none
      {"OFFBOARD", false, nullptr},                                                      // offboard_entered
      {"offboard refused (disarmed)", true, "px4.offboard_refused"},                     // offboard_refused_disarmed
      {"offboard refused (no OffboardControlMode stream)", true, "px4.offboard_refused"},  // offboard_refused_no_stream
      {"AUTO_LOITER", false, nullptr},                                                   // loiter_entered
      {"AUTO_LAND", false, nullptr},                                                     // land_started
      {"armed", false, nullptr},                                                         // armed
      {"disarmed", false, nullptr},                                                      // disarmed
      {"disarm refused in flight", true, "px4.disarm_refused"},                          // disarm_refused
      {nullptr, false, "px4.commands_unsupported"},                                      // unsupported_command
      {nullptr, false, nullptr},                                                         // other_system
      {"offboard signal lost: fail-safe, AUTO_LOITER", true, "px4.failsafe.offboard_loss"},  // failsafe_offboard_loss
      {"landed, disarmed", false, nullptr},                                              // landed
  };
  static_assert(sizeof(table) / sizeof(table[0]) == static_cast<std::size_t>(Px4Event::landed) + 1);
  return table[static_cast<std::size_t>(e)];
}

Px4StandIn::Px4StandIn(Px4StandInParams params, TrackingSetpoint hold)
    : params_(params), armed_(params.start_armed), hold_(hold) {}

bool Px4StandIn::proof_of_life(Nanoseconds now) const {
  return mode_ns_ && now - *mode_ns_ < from_seconds(params_.offboard_loss_s);
}

void Px4StandIn::hold_at(const Eigen::Vector3d& vehicle, double yaw_rad) {
  hold_ = TrackingSetpoint{};
  hold_.position = vehicle;
  hold_.yaw_rad = yaw_rad;
}

void Px4StandIn::on_setpoint(const TrackingSetpoint& setpoint, Nanoseconds now) {
  setpoint_ = setpoint;
  setpoint_ns_ = now;
}

void Px4StandIn::on_control_mode(Nanoseconds now) { mode_ns_ = now; }

Px4Event Px4StandIn::on_command(const Px4Command& c, const Eigen::Vector3d& vehicle, double yaw, Nanoseconds now) {
  if (c.target_system != 1 && c.target_system != 0) return Px4Event::other_system;
  const bool custom = std::lround(c.param1) == 1;
  if (c.command == px4::kCmdDoSetMode && custom && std::lround(c.param2) == std::lround(px4::kPx4MainModeOffboard)) {
    if (!armed_) return Px4Event::offboard_refused_disarmed;
    if (!proof_of_life(now)) return Px4Event::offboard_refused_no_stream;
    const bool entered = nav_state_ != px4::kNavStateOffboard;
    nav_state_ = px4::kNavStateOffboard;
    failsafe_ = false;
    status_changed_ = true;
    return entered ? Px4Event::offboard_entered : Px4Event::none;
  }
  if (c.command == px4::kCmdDoSetMode && custom && std::lround(c.param2) == std::lround(px4::kPx4MainModeAuto) &&
      std::lround(c.param3) == std::lround(px4::kPx4AutoSubModeLoiter)) {
    const bool entered = nav_state_ != px4::kNavStateAutoLoiter;
    nav_state_ = px4::kNavStateAutoLoiter;
    failsafe_ = false;
    status_changed_ = true;
    hold_at(vehicle, yaw);
    return entered ? Px4Event::loiter_entered : Px4Event::none;
  }
  if (c.command == px4::kCmdNavLand) {
    nav_state_ = px4::kNavStateAutoLand;
    status_changed_ = true;
    hold_at(vehicle, yaw);
    return Px4Event::land_started;
  }
  if (c.command == px4::kCmdArmDisarm) {
    const bool arm = c.param1 > 0.5f;
    if (!arm && vehicle.z() > params_.disarm_above_m) return Px4Event::disarm_refused;
    armed_ = arm;
    status_changed_ = true;
    return arm ? Px4Event::armed : Px4Event::disarmed;
  }
  return Px4Event::unsupported_command;
}

Px4StandIn::Step Px4StandIn::step(Nanoseconds now, double dt, const Eigen::Vector3d& vehicle, double yaw) {
  Step out;
  if (nav_state_ == px4::kNavStateOffboard && !proof_of_life(now)) {
    nav_state_ = px4::kNavStateAutoLoiter;
    failsafe_ = true;
    status_changed_ = true;
    hold_at(vehicle, yaw);
    out.event = Px4Event::failsafe_offboard_loss;
  }
  if (nav_state_ == px4::kNavStateAutoLand) {
    hold_.position.z() = std::max(0.0, hold_.position.z() - params_.land_speed_m_s * dt);
    if (armed_ && vehicle.z() < params_.landed_below_m && hold_.position.z() == 0) {
      armed_ = false;
      status_changed_ = true;
      out.event = Px4Event::landed;
    }
  }
  out.fresh = nav_state_ == px4::kNavStateOffboard && setpoint_ns_ && now - *setpoint_ns_ < from_seconds(params_.setpoint_timeout_s);
  if (!out.fresh && was_fresh_) hold_at(vehicle, yaw);  // setpoints just stopped: hold where it is
  was_fresh_ = out.fresh;
  out.setpoint = out.fresh ? setpoint_ : hold_;
  out.motors_on = armed_;
  return out;
}

bool Px4StandIn::take_status_changed() {
  const bool changed = status_changed_;
  status_changed_ = false;
  return changed;
}

}  // namespace mri::sim
