// The simulated drone's messages <-> the simulation library's structs: the setpoint it flies, the
// odometry and ground truth it sends, the camera's clouds. Inputs decode into one result type that
// names the rejection counter when refused. No transport: the node reads and writes, this converts.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "mri_msgs/msg/SensorCloud.h"
#include "mri_msgs/msg/Setpoint.h"
#include "msg/cloud.hpp"
#include "msg/decoded.hpp"
#include "msg/geometry.hpp"
#include "msg/stamp.hpp"
#include "nav_msgs/msg/Odometry.h"
#include "quadrotor.hpp"

namespace mri::sim::wire {

template <class T>
using Decoded = msg::Decoded<T>;

// Every rejection counter of the simulation's processes, as it appears on `diagnostics`: the drone's
// (the PX4 stand-in's commands are counted by px4_stand_in.hpp's report table) and the recorder's.
namespace rejected {
inline constexpr const char* setpoint_nonfinite = "rejected.setpoint_nonfinite";
inline constexpr const char* px4_setpoint = "px4.rejected.setpoint";
inline constexpr const char* px4_control_mode = "px4.rejected.control_mode";  // this stand-in flies positions only
inline constexpr const char* voxels_layout = "rejected.voxels_layout";        // the recorder: map/voxels it cannot read
inline constexpr const char* all[] = {setpoint_nonfinite, px4_setpoint, px4_control_mode, voxels_layout};
}  // namespace rejected

// control/setpoint, in W.
inline Decoded<TrackingSetpoint> setpoint(const mri_msgs::msg::Setpoint& m) {
  TrackingSetpoint sp;
  sp.position = msg::vec(m.position());
  sp.velocity = msg::vec(m.velocity());
  sp.acceleration = msg::vec(m.acceleration());
  sp.yaw_rad = m.yaw_rad();
  if (!sp.position.allFinite() || !sp.velocity.allFinite() || !sp.acceleration.allFinite() || !std::isfinite(sp.yaw_rad))
    return Decoded<TrackingSetpoint>::refuse(rejected::setpoint_nonfinite);
  return Decoded<TrackingSetpoint>::ok(sp);
}

// robot/odometry and sim/ground_truth: the pose in W, the twist in the body frame (as ROS has it).
inline nav_msgs::msg::Odometry odometry(const QuadrotorState& s, Nanoseconds stamp) {
  nav_msgs::msg::Odometry o;
  o.header(msg::header(stamp, "world"));
  o.child_frame_id("body");
  o.pose().pose().position(msg::point(s.position));
  o.pose().pose().orientation().x(s.attitude.x());
  o.pose().pose().orientation().y(s.attitude.y());
  o.pose().pose().orientation().z(s.attitude.z());
  o.pose().pose().orientation().w(s.attitude.w());
  o.twist().twist().linear(msg::vector3(s.attitude.conjugate() * s.velocity));
  o.twist().twist().angular(msg::vector3(s.angular_velocity));
  return o;
}

// robot/points: the camera's points in its own frame, with the camera's pose in W at capture.
inline mri_msgs::msg::SensorCloud camera_cloud(const std::vector<Eigen::Vector3f>& points, const Eigen::Isometry3d& camera_to_world,
                                               Nanoseconds stamp) {
  mri_msgs::msg::SensorCloud c;
  c.header(msg::header(stamp, "camera"));
  c.source(mri_msgs::msg::SensorCloud_Constants::SOURCE_ROBOT);
  const Eigen::Quaterniond q(camera_to_world.linear());
  c.sensor_pose().position(msg::point(camera_to_world.translation()));
  c.sensor_pose().orientation().x(q.x());
  c.sensor_pose().orientation().y(q.y());
  c.sensor_pose().orientation().z(q.z());
  c.sensor_pose().orientation().w(q.w());
  c.cloud().header(c.header());
  static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float));
  msg::fill_xyz(c.cloud(), reinterpret_cast<const float*>(points.data()), static_cast<std::uint32_t>(points.size()));
  return c;
}

}  // namespace mri::sim::wire
