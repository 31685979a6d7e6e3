// The gateway's wire unit: the table of the topics it bridges between rosbridge clients and DDS, and
// the JSON codecs of what goes out, each in W or in the headset's SR frame. No sockets and no DDS
// participant: the messages are the IDL types, the JSON is rosbridge's `msg` object.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "builtin_interfaces/msg/Time.h"
#include "geometry_msgs/msg/Point.h"
#include "geometry_msgs/msg/Vector3.h"
#include "geometry_msgs/msg/PoseStamped.h"
#include "mri_msgs/msg/AdmittanceState.h"
#include "mri_msgs/msg/Goal.h"
#include "mri_msgs/msg/InteractionMode.h"
#include "mri_msgs/msg/MapCommand.h"
#include "mri_msgs/msg/Mesh.h"
#include "mri_msgs/msg/PlannerStatus.h"
#include "mri_msgs/msg/SensorCloud.h"
#include "mri_msgs/msg/ServiceStatus.h"
#include "mri_msgs/msg/VirtualForce.h"
#include "nav_msgs/msg/Odometry.h"
#include "nav_msgs/msg/Path.h"
#include "force_source.hpp"
#include "rejections.hpp"
#include "sensor_msgs/msg/PointCloud2.h"
#include "rosbridge.hpp"
#include "msg/cloud.hpp"
#include "msg/stamp.hpp"
#include "std_msgs/msg/Header.h"
#include "voxel_delta.hpp"

namespace mri::gateway::wire {

// ------------------------------------------------------------------------------------ the table

enum class Direction : std::uint8_t {
  in,   // a client publishes it; the gateway decodes it, places it in W and writes DDS
  out,  // DDS to the clients that subscribe
};

// What a client's message on an input topic stands for: the node acts on it by this, not by its name.
enum class Input : std::uint8_t {
  none,            // an output topic
  marker,          // the hand's pose: the marker filter, then F_usr
  pinch,           // the pinch gesture (std_msgs/Bool)
  goal,            // a goal for the planner
  cancel_goal,     // the current goal is cancelled
  mode,            // FPVI or APVI, and the damping function
  clear_map,       // the map is cleared
  spatial_points,  // the headset's spatial-mapping points
  pose,            // the head's pose (the points' sensor origin)
  colocalization,  // T_SR^W: where SR lies in W
};

// One bridged topic. name is relative to the namespace ("headset/marker" -> /<ns>/headset/marker).
struct BridgedTopic {
  const char* name;
  const char* ros_type;  // as rosbridge clients name it: pkg/msg/Type
  Direction direction;
  // out: the newest message is kept and sent to a client that subscribes later; in: the DDS topic
  // it is written to keeps its last sample for late joiners (transient local).
  bool latched;
  const char* binary_field;  // a uint8[] field: base64 in JSON, a byte string in CBOR (nullptr: none)
  Input input;               // in: what it stands for
};

// Every topic the gateway bridges, in one place: the node builds its input and output sets from it,
// and the tests check it against the DDS topics.
inline constexpr BridgedTopic kBridgedTopics[] = {
    {"headset/marker", "geometry_msgs/msg/PoseStamped", Direction::in, false, nullptr, Input::marker},
    {"headset/pinch", "std_msgs/msg/Bool", Direction::in, false, nullptr, Input::pinch},
    {"headset/goal", "geometry_msgs/msg/PoseStamped", Direction::in, true, nullptr, Input::goal},
    {"headset/cancel_goal", "std_msgs/msg/Empty", Direction::in, true, nullptr, Input::cancel_goal},
    {"headset/mode", "mri_msgs/msg/InteractionMode", Direction::in, true, nullptr, Input::mode},
    {"headset/clear_map", "std_msgs/msg/Empty", Direction::in, true, nullptr, Input::clear_map},
    {"headset/spatial_points", "sensor_msgs/msg/PointCloud2", Direction::in, false, nullptr, Input::spatial_points},
    {"headset/pose", "geometry_msgs/msg/PoseStamped", Direction::in, false, nullptr, Input::pose},
    {"headset/colocalization", "geometry_msgs/msg/PoseStamped", Direction::in, false, nullptr, Input::colocalization},
    {"robot/odometry", "nav_msgs/msg/Odometry", Direction::out, false, nullptr, Input::none},
    {"planning/path", "nav_msgs/msg/Path", Direction::out, true, nullptr, Input::none},
    {"control/state", "mri_msgs/msg/AdmittanceState", Direction::out, false, nullptr, Input::none},
    {"planning/status", "mri_msgs/msg/PlannerStatus", Direction::out, true, nullptr, Input::none},
    {"map/voxels", "sensor_msgs/msg/PointCloud2", Direction::out, false, "data", Input::none},
    {"map/mesh", "mri_msgs/msg/Mesh", Direction::out, true, "colors", Input::none},
    {"diagnostics", "mri_msgs/msg/ServiceStatus", Direction::out, false, nullptr, Input::none},
    {"headset/force", "mri_msgs/msg/VirtualForce", Direction::out, false, nullptr, Input::none},
};

// The row of a relative name; nullptr when the gateway does not bridge it.
inline const BridgedTopic* bridged(const std::string& name) {
  for (const BridgedTopic& t : kBridgedTopics)
    if (name == t.name) return &t;
  return nullptr;
}

// ------------------------------------------------------------------------------------ frames

// The frame a message goes out in: W, or SR through T_W^SR.
struct OutFrame {
  Eigen::Isometry3d world_to_out = Eigen::Isometry3d::Identity();
  Eigen::Vector3d point(const Eigen::Vector3d& p) const { return world_to_out * p; }
  Eigen::Vector3d vector(const Eigen::Vector3d& v) const { return world_to_out.linear() * v; }
  Eigen::Quaterniond rotation(const Eigen::Quaterniond& q) const { return Eigen::Quaterniond(world_to_out.linear()) * q; }
};

// ------------------------------------------------------------------------------------ codecs

inline Json time_json(const builtin_interfaces::msg::Time& t) { return {{"sec", t.sec()}, {"nanosec", t.nanosec()}}; }
inline Json header_json(const std_msgs::msg::Header& h) { return {{"stamp", time_json(h.stamp())}, {"frame_id", h.frame_id()}}; }
inline Json xyz_json(const Eigen::Vector3d& v) { return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }
inline Eigen::Vector3d vec(const geometry_msgs::msg::Point& p) { return {p.x(), p.y(), p.z()}; }
inline Eigen::Vector3d vec(const geometry_msgs::msg::Vector3& p) { return {p.x(), p.y(), p.z()}; }

// The pose goes into the frame; the twist stays in the body frame, as ROS has it, and the covariances
// pass as they came (row-major 6 x 6, not rotated).
inline Json to_json(const nav_msgs::msg::Odometry& m, const OutFrame& f) {
  const auto& q = m.pose().pose().orientation();
  const Eigen::Quaterniond r = f.rotation(Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()));
  const Json orientation{{"x", r.x()}, {"y", r.y()}, {"z", r.z()}, {"w", r.w()}};
  const Json pose{{"position", xyz_json(f.point(vec(m.pose().pose().position())))}, {"orientation", orientation}};
  const Json twist{{"linear", xyz_json(vec(m.twist().twist().linear()))}, {"angular", xyz_json(vec(m.twist().twist().angular()))}};
  Json j;
  j["header"] = header_json(m.header());
  j["child_frame_id"] = m.child_frame_id();
  j["pose"] = Json{{"pose", pose}, {"covariance", std::vector<double>(m.pose().covariance().begin(), m.pose().covariance().end())}};
  j["twist"] = Json{{"twist", twist}, {"covariance", std::vector<double>(m.twist().covariance().begin(), m.twist().covariance().end())}};
  return j;
}

// The waypoints carry positions only (identity orientation).
inline Json to_json(const nav_msgs::msg::Path& m, const OutFrame& f) {
  Json poses = Json::array();
  for (const auto& p : m.poses())
    poses.push_back({{"header", header_json(p.header())},
                     {"pose", {{"position", xyz_json(f.point(vec(p.pose().position())))},
                               {"orientation", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 1.0}}}}}});
  return Json{{"header", header_json(m.header())}, {"poses", poses}};
}

// Positions are points, velocities and forces vectors; the damping is per axis of W and stays as it is.
inline Json to_json(const mri_msgs::msg::AdmittanceState& m, const OutFrame& f) {
  return Json{{"header", header_json(m.header())},
              {"reference_position", xyz_json(f.point(vec(m.reference_position())))},
              {"commanded_position", xyz_json(f.point(vec(m.commanded_position())))},
              {"commanded_velocity", xyz_json(f.vector(vec(m.commanded_velocity())))},
              {"user_force", xyz_json(f.vector(vec(m.user_force())))},
              {"repulsive_force", xyz_json(f.vector(vec(m.repulsive_force())))},
              {"virtual_force", xyz_json(f.vector(vec(m.virtual_force())))},
              {"damping", xyz_json(vec(m.damping()))},
              {"theta_rad", m.theta_rad()},
              {"mode", m.mode()},
              {"segment_index", m.segment_index()},
              {"hold_reason", m.hold_reason()},
              {"safety", m.safety()},
              {"vehicle_clearance_m", m.vehicle_clearance_m()},
              {"force_stamp", time_json(m.force_stamp())}};
}

inline Json to_json(const mri_msgs::msg::PlannerStatus& m, const OutFrame& f) {
  return Json{{"header", header_json(m.header())}, {"goal_id", m.goal_id()}, {"state", m.state()}, {"reason", m.reason()},
              {"detail", m.detail()}, {"goal", xyz_json(f.point(vec(m.goal())))}, {"planning_time_s", m.planning_time_s()}};
}

// Vertices are points, normals vectors; the colours (RGB bytes) go as base64.
inline Json to_json(const mri_msgs::msg::Mesh& m, const OutFrame& f) {
  std::vector<float> v = m.vertices(), nrm = m.normals();
  for (std::size_t i = 0; i + 2 < v.size(); i += 3) {
    const Eigen::Vector3d q = f.point(Eigen::Vector3d(v[i], v[i + 1], v[i + 2]));
    v[i] = float(q.x()), v[i + 1] = float(q.y()), v[i + 2] = float(q.z());
  }
  for (std::size_t i = 0; i + 2 < nrm.size(); i += 3) {
    const Eigen::Vector3d q = f.vector(Eigen::Vector3d(nrm[i], nrm[i + 1], nrm[i + 2]));
    nrm[i] = float(q.x()), nrm[i + 1] = float(q.y()), nrm[i + 2] = float(q.z());
  }
  return Json{{"header", header_json(m.header())}, {"revision", m.revision()}, {"vertices", v},
              {"normals", nrm}, {"colors", base64_encode(m.colors().data(), m.colors().size())},
              {"triangles", m.triangles()}};
}

// No geometry: the same in every frame.
inline Json to_json(const mri_msgs::msg::ServiceStatus& m, const OutFrame&) {
  Json counters = Json::array();
  for (const auto& c : m.counters()) counters.push_back({{"name", c.name()}, {"value", c.value()}});
  return Json{{"service", m.service()}, {"header", header_json(m.header())}, {"state", m.state()}, {"message", m.message()},
              {"pid", m.pid()}, {"uptime_s", m.uptime_s()}, {"counters", counters}};
}

inline Json to_json(const mri_msgs::msg::VirtualForce& m, const OutFrame& f) {
  return Json{{"header", header_json(m.header())}, {"force", xyz_json(f.vector(vec(m.force())))},
              {"marker_position", xyz_json(f.point(vec(m.marker_position())))},
              {"marker_velocity", xyz_json(f.vector(vec(m.marker_velocity())))}, {"active", m.active()}, {"user_id", m.user_id()},
              {"input_stamp", time_json(m.input_stamp())}};
}

// map/voxels as a sensor_msgs/PointCloud2: x, y, z float32 (the centres, in the frame) and a uint32
// source mask per point, 16 bytes each, little-endian, data as base64.
inline Json voxels_json(const std::vector<Voxel>& voxels, const std_msgs::msg::Header& header, const OutFrame& f) {
  const std::uint32_t n = static_cast<std::uint32_t>(voxels.size());
  std::vector<std::uint8_t> data(16 * static_cast<std::size_t>(n));
  for (std::uint32_t i = 0; i < n; ++i) {
    const Voxel& v = voxels[i];
    const Eigen::Vector3d p = f.point(Eigen::Vector3d(v.x, v.y, v.z));
    const float xyz[3] = {float(p.x()), float(p.y()), float(p.z())};
    std::memcpy(&data[16 * static_cast<std::size_t>(i)], xyz, 12);
    std::memcpy(&data[16 * static_cast<std::size_t>(i) + 12], &v.source, 4);
  }
  Json fields = Json::array();
  const char* names[4] = {"x", "y", "z", "source"};
  // PointField datatypes: 7 FLOAT32, 6 UINT32.
  for (std::uint32_t k = 0; k < 4; ++k) fields.push_back({{"name", names[k]}, {"offset", 4 * k}, {"datatype", k < 3 ? 7 : 6}, {"count", 1}});
  return Json{{"header", header_json(header)}, {"height", 1}, {"width", n}, {"fields", fields},
              {"is_bigendian", false}, {"point_step", 16}, {"row_step", 16 * n},
              {"data", base64_encode(data.data(), data.size())}, {"is_dense", true}};
}

// ------------------------------------------------------------------------------------ what comes in

// What the headset's input becomes on DDS, once decoded and placed in W. stamp_ns: the gateway's clock.

// headset/goal: a new goal at position_w (W), numbered goal_id.
inline mri_msgs::msg::Goal goal_set(std::uint32_t goal_id, const Eigen::Vector3d& position_w, Nanoseconds stamp_ns) {
  mri_msgs::msg::Goal g;
  g.header(msg::header(stamp_ns, "world"));
  g.goal_id(goal_id);
  g.action(mri_msgs::msg::Goal_Constants::ACTION_SET);
  g.position().x(position_w.x());
  g.position().y(position_w.y());
  g.position().z(position_w.z());
  return g;
}

// headset/cancel_goal: the goal goal_id is cancelled.
inline mri_msgs::msg::Goal goal_cancel(std::uint32_t goal_id, Nanoseconds stamp_ns) {
  mri_msgs::msg::Goal g;
  g.header().stamp(msg::to_time(stamp_ns));
  g.goal_id(goal_id);
  g.action(mri_msgs::msg::Goal_Constants::ACTION_CANCEL);
  return g;
}

// headset/force: F_usr in W, with the filtered marker it came from; input_ns: when the newest marker
// or pinch it reflects arrived (on stamp_ns's clock).
inline mri_msgs::msg::VirtualForce virtual_force(const ForceSample& s, Nanoseconds stamp_ns, Nanoseconds input_ns) {
  mri_msgs::msg::VirtualForce f;
  f.header(msg::header(stamp_ns, "world"));
  f.input_stamp(msg::to_time(input_ns));
  f.user_id("headset");
  f.force().x(s.force_n.x());
  f.force().y(s.force_n.y());
  f.force().z(s.force_n.z());
  f.marker_position().x(s.marker_position_m.x());
  f.marker_position().y(s.marker_position_m.y());
  f.marker_position().z(s.marker_position_m.z());
  f.marker_velocity().x(s.marker_velocity_m_s.x());
  f.marker_velocity().y(s.marker_velocity_m_s.y());
  f.marker_velocity().z(s.marker_velocity_m_s.z());
  f.active(s.active);
  return f;
}

// headset/mode: FPVI or APVI and the damping function (kDampingAsConfigured keeps the admittance's).
inline mri_msgs::msg::InteractionMode interaction_mode(std::uint8_t mode, std::uint8_t damping_function, Nanoseconds stamp_ns) {
  mri_msgs::msg::InteractionMode im;
  im.header().stamp(msg::to_time(stamp_ns));
  im.mode(mode);
  im.damping_function(damping_function);
  return im;
}

// headset/clear_map: the map is cleared.
inline mri_msgs::msg::MapCommand clear_map(Nanoseconds stamp_ns) {
  mri_msgs::msg::MapCommand c;
  c.header().stamp(msg::to_time(stamp_ns));
  c.command(mri_msgs::msg::MapCommand_Constants::COMMAND_CLEAR);
  return c;
}

// headset/pose: the head's pose, in W.
inline geometry_msgs::msg::PoseStamped pose_in_world(const Eigen::Vector3d& position_w, const Eigen::Quaterniond& orientation_w,
                                                     Nanoseconds stamp_ns) {
  geometry_msgs::msg::PoseStamped ps;
  ps.header(msg::header(stamp_ns, "world"));
  ps.pose().position().x(position_w.x());
  ps.pose().position().y(position_w.y());
  ps.pose().position().z(position_w.z());
  ps.pose().orientation().x(orientation_w.x());
  ps.pose().orientation().y(orientation_w.y());
  ps.pose().orientation().z(orientation_w.z());
  ps.pose().orientation().w(orientation_w.w());
  return ps;
}

// headset/points: spatial-mapping points (x0, y0, z0, ... in the sensor's frame) from a sensor at
// sensor_to_world in W; frame "headset" when the head's pose placed them, "sr" when SR's origin did.
inline mri_msgs::msg::SensorCloud device_cloud(const std::vector<float>& xyz_sensor, const Eigen::Isometry3d& sensor_to_world,
                                               bool from_headset, Nanoseconds stamp_ns) {
  mri_msgs::msg::SensorCloud c;
  c.header(msg::header(stamp_ns, from_headset ? "headset" : "sr"));
  c.source(mri_msgs::msg::SensorCloud_Constants::SOURCE_DEVICE);
  const Eigen::Quaterniond q(sensor_to_world.linear());
  c.sensor_pose().position().x(sensor_to_world.translation().x());
  c.sensor_pose().position().y(sensor_to_world.translation().y());
  c.sensor_pose().position().z(sensor_to_world.translation().z());
  c.sensor_pose().orientation().x(q.x());
  c.sensor_pose().orientation().y(q.y());
  c.sensor_pose().orientation().z(q.z());
  c.sensor_pose().orientation().w(q.w());
  auto& pc = c.cloud();
  pc.header(c.header());
  msg::fill_xyz(pc, xyz_sensor.data(), static_cast<std::uint32_t>(xyz_sensor.size() / 3));
  return c;
}

// ------------------------------------------------------------------------------------ the pipeline's messages in

// One map/voxels message as the gateway keeps it: its header and its (finite) voxels.
struct VoxelSet {
  std_msgs::msg::Header header;
  std::vector<Voxel> voxels;
};

// map/voxels in the mapping service's layout: x, y, z float32 at 0, 4, 8 and a uint32 source at 12,
// point_step >= 16. Points with a non-finite coordinate are left out. Nothing (count
// rejected::voxels_layout) when the layout is not that.
inline std::optional<VoxelSet> decode_voxels(const sensor_msgs::msg::PointCloud2& m) {
  const std::size_t n = static_cast<std::size_t>(m.width()) * m.height();
  if (m.point_step() < 16 || static_cast<std::size_t>(m.point_step()) * n != m.data().size()) return std::nullopt;
  VoxelSet set;
  set.header = m.header();
  set.voxels.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = &m.data()[i * m.point_step()];
    Voxel v;
    std::memcpy(&v.x, p, 4);
    std::memcpy(&v.y, p + 4, 4);
    std::memcpy(&v.z, p + 8, 4);
    std::memcpy(&v.source, p + 12, 4);
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) continue;
    v.key = voxel_key(v.x, v.y, v.z);
    set.voxels.push_back(v);
  }
  return set;
}

// The drone's state for F_usr from robot/odometry: the position in W and the velocity turned from the
// body frame (the twist's frame, child_frame_id) into W.
struct DroneState {
  Eigen::Vector3d position_w = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_w = Eigen::Vector3d::Zero();
};

// The state, or the rejection counter that refuses it: a non-finite field, or an orientation that is
// no rotation (|q| <= 0.5; a nearly unit one is normalised).
inline std::optional<DroneState> decode_odometry(const nav_msgs::msg::Odometry& m, const char*& refused) {
  const Eigen::Vector3d p = vec(m.pose().pose().position());
  const auto& q = m.pose().pose().orientation();
  const Eigen::Quaterniond rot(q.w(), q.x(), q.y(), q.z());
  refused = nullptr;
  if (!p.allFinite() || !vec(m.twist().twist().linear()).allFinite() || !vec(m.twist().twist().angular()).allFinite() ||
      !std::isfinite(rot.norm())) {
    refused = rejected::odometry_nonfinite;
    return std::nullopt;
  }
  if (!(rot.norm() > 0.5)) {
    refused = rejected::odometry_bad_quaternion;
    return std::nullopt;
  }
  return DroneState{p, rot.normalized() * vec(m.twist().twist().linear())};
}

}  // namespace mri::gateway::wire
