// px4_msgs samples <-> the numbers of px4_frames.hpp. Shared by the bridge, the simulator's PX4
// mode and the `mri px4` command.
#pragma once

#include <array>
#include <cmath>
#include <limits>

#include "px4_frames.hpp"
#include "px4_msgs/msg/OffboardControlMode.h"
#include "px4_msgs/msg/TrajectorySetpoint.h"
#include "px4_msgs/msg/VehicleCommand.h"
#include "px4_msgs/msg/VehicleOdometry.h"
#include "px4_msgs/msg/VehicleStatus.h"

namespace mri::px4 {

// The numbers of px4_frames.hpp are the IDL's constants.
static_assert(kCmdDoSetMode == px4_msgs::msg::VehicleCommand_Constants::VEHICLE_CMD_DO_SET_MODE);
static_assert(kCmdNavLand == px4_msgs::msg::VehicleCommand_Constants::VEHICLE_CMD_NAV_LAND);
static_assert(kCmdArmDisarm == px4_msgs::msg::VehicleCommand_Constants::VEHICLE_CMD_COMPONENT_ARM_DISARM);
static_assert(kNavStateAutoLoiter == px4_msgs::msg::VehicleStatus_Constants::NAVIGATION_STATE_AUTO_LOITER);
static_assert(kNavStateOffboard == px4_msgs::msg::VehicleStatus_Constants::NAVIGATION_STATE_OFFBOARD);
static_assert(kNavStateAutoLand == px4_msgs::msg::VehicleStatus_Constants::NAVIGATION_STATE_AUTO_LAND);
static_assert(kArmingStateDisarmed == px4_msgs::msg::VehicleStatus_Constants::ARMING_STATE_DISARMED);
static_assert(kArmingStateArmed == px4_msgs::msg::VehicleStatus_Constants::ARMING_STATE_ARMED);

// Every rejection counter of the PX4 bridge, as it appears on `diagnostics`.
namespace rejected {
inline constexpr const char* setpoint_nonfinite = "rejected.setpoint_nonfinite";
inline constexpr const char* px4_odometry = "rejected.px4_odometry";
inline constexpr const char* all[] = {setpoint_nonfinite, px4_odometry};
}  // namespace rejected

inline std::array<float, 3> f3(const Eigen::Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}
inline Eigen::Vector3d d3(const std::array<float, 3>& a) { return {a[0], a[1], a[2]}; }

inline px4_msgs::msg::TrajectorySetpoint trajectory_setpoint(const NedSetpoint& s, std::uint64_t timestamp_us) {
  px4_msgs::msg::TrajectorySetpoint m;
  m.timestamp(timestamp_us);
  m.position(f3(s.position_m));
  m.velocity(f3(s.velocity_m_s));
  m.acceleration(f3(s.acceleration_m_s2));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  m.jerk({nan, nan, nan});
  m.yaw(static_cast<float>(s.yaw_rad));
  m.yawspeed(static_cast<float>(s.yawspeed_rad_s));
  return m;
}

// NaN fields (PX4's "do not control") become zero in velocity, acceleration and yaw rate; a NaN
// position or yaw is the caller's to handle (check the sample first).
inline NedSetpoint ned_setpoint(const px4_msgs::msg::TrajectorySetpoint& m) {
  auto zero_nan = [](Eigen::Vector3d v) {
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(v[i])) v[i] = 0;
    return v;
  };
  NedSetpoint s;
  s.position_m = d3(m.position());
  s.velocity_m_s = zero_nan(d3(m.velocity()));
  s.acceleration_m_s2 = zero_nan(d3(m.acceleration()));
  s.yaw_rad = m.yaw();
  s.yawspeed_rad_s = std::isfinite(m.yawspeed()) ? m.yawspeed() : 0.0;
  return s;
}

inline px4_msgs::msg::OffboardControlMode position_control_mode(std::uint64_t timestamp_us) {
  px4_msgs::msg::OffboardControlMode m;
  m.timestamp(timestamp_us);
  m.position(true);  // the first true flag: setpoints carry a position (velocity and acceleration feed forward)
  return m;
}

inline Px4Odometry px4_odometry(const px4_msgs::msg::VehicleOdometry& m) {
  Px4Odometry o;
  o.pose_frame = m.pose_frame();
  o.position_m = d3(m.position());
  o.q_wxyz = Eigen::Vector4d(m.q()[0], m.q()[1], m.q()[2], m.q()[3]);
  o.velocity_frame = m.velocity_frame();
  o.velocity_m_s = d3(m.velocity());
  o.angular_velocity_frd_rad_s = d3(m.angular_velocity());
  return o;
}

inline px4_msgs::msg::VehicleOdometry vehicle_odometry(const Px4Odometry& o, std::uint64_t timestamp_us,
                                                       std::uint64_t timestamp_sample_us) {
  px4_msgs::msg::VehicleOdometry m;
  m.timestamp(timestamp_us);
  m.timestamp_sample(timestamp_sample_us);
  m.pose_frame(o.pose_frame);
  m.position(f3(o.position_m));
  m.q({static_cast<float>(o.q_wxyz[0]), static_cast<float>(o.q_wxyz[1]), static_cast<float>(o.q_wxyz[2]),
       static_cast<float>(o.q_wxyz[3])});
  m.velocity_frame(o.velocity_frame);
  m.velocity(f3(o.velocity_m_s));
  m.angular_velocity(f3(o.angular_velocity_frd_rad_s));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  m.position_variance({nan, nan, nan});
  m.orientation_variance({nan, nan, nan});
  m.velocity_variance({nan, nan, nan});
  m.quality(0);
  return m;
}

struct CommandIds {
  int target_system = 1, target_component = 1, source_system = 1, source_component = 1;
};

inline px4_msgs::msg::VehicleCommand vehicle_command(std::uint32_t command, float param1, float param2,
                                                     std::uint64_t timestamp_us, const CommandIds& ids) {
  px4_msgs::msg::VehicleCommand m;
  m.timestamp(timestamp_us);
  m.command(command);
  m.param1(param1);
  m.param2(param2);
  m.target_system(static_cast<std::uint8_t>(ids.target_system));
  m.target_component(static_cast<std::uint8_t>(ids.target_component));
  m.source_system(static_cast<std::uint8_t>(ids.source_system));
  m.source_component(static_cast<std::uint16_t>(ids.source_component));
  m.from_external(true);
  return m;
}

}  // namespace mri::px4
