// The admittance service's messages <-> the controller's structs. Every input is decoded and
// validated into one result type that names the rejection counter when it is refused; the library's
// enums are bound to the IDL's constants here, so a renumbered constant fails the build. No
// transport: the node reads and writes, this converts.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "controller.hpp"
#include "input_checks.hpp"
#include "mri_msgs/msg/AdmittanceState.h"
#include "mri_msgs/msg/InteractionMode.h"
#include "mri_msgs/msg/LocalMap.h"
#include "mri_msgs/msg/PlannerStatus.h"
#include "mri_msgs/msg/Setpoint.h"
#include "mri_msgs/msg/VirtualForce.h"
#include "msg/decoded.hpp"
#include "msg/geometry.hpp"
#include "msg/stamp.hpp"
#include "nav_msgs/msg/Odometry.h"
#include "nav_msgs/msg/Path.h"

namespace mri::admittance::wire {

namespace state_k = mri_msgs::msg::AdmittanceState_Constants;
namespace mode_k = mri_msgs::msg::InteractionMode_Constants;
namespace status_k = mri_msgs::msg::PlannerStatus_Constants;

static_assert(static_cast<std::uint8_t>(HoldReason::none) == state_k::HOLD_NONE);
static_assert(static_cast<std::uint8_t>(HoldReason::odometry_stale) == state_k::HOLD_ODOMETRY_STALE);
static_assert(static_cast<std::uint8_t>(HoldReason::force_liveliness_lost) == state_k::HOLD_FORCE_LIVELINESS_LOST);
static_assert(static_cast<std::uint8_t>(HoldReason::force_deadline_missed) == state_k::HOLD_FORCE_DEADLINE_MISSED);
static_assert(static_cast<std::uint8_t>(HoldReason::no_odometry) == state_k::HOLD_NO_ODOMETRY);
static_assert(static_cast<std::uint8_t>(HoldReason::no_force) == state_k::HOLD_NO_FORCE);
static_assert(static_cast<std::uint8_t>(Mode::fpvi) == mode_k::MODE_FPVI);
static_assert(static_cast<std::uint8_t>(Mode::apvi) == mode_k::MODE_APVI);
static_assert(static_cast<std::uint8_t>(DampingFunction::linear) == mode_k::DAMPING_LINEAR);
static_assert(static_cast<std::uint8_t>(DampingFunction::squared) == mode_k::DAMPING_SQUARED);
static_assert(static_cast<std::uint8_t>(DampingFunction::exponential) == mode_k::DAMPING_EXPONENTIAL);
static_assert(kDampingConfigured == mode_k::DAMPING_CONFIGURED);

template <class T>
using Decoded = msg::Decoded<T>;

// Every rejection counter of the service, as it appears on `diagnostics`.
namespace rejected {
inline constexpr const char* odometry_nonfinite = "rejected.odometry_nonfinite";
inline constexpr const char* odometry_bad_quaternion = "rejected.odometry_bad_quaternion";
inline constexpr const char* force_nonfinite = "rejected.force_nonfinite";
inline constexpr const char* map_resolution = "rejected.map_resolution";
inline constexpr const char* map_ragged = "rejected.map_ragged";                        // the whole triples are used
inline constexpr const char* map_nonfinite_voxels = "rejected.map_nonfinite_voxels";    // dropped one by one
inline constexpr const char* map_nonfinite_unknown = "rejected.map_nonfinite_unknown";  // dropped one by one
inline constexpr const char* path = "rejected.path";
inline constexpr const char* path_too_short = "rejected.path_too_short";  // taken as "no path"
inline constexpr const char* mode_unknown = "rejected.mode_unknown";
inline constexpr const char* all[] = {odometry_nonfinite, odometry_bad_quaternion, force_nonfinite,
                                      map_resolution,     map_ragged,              map_nonfinite_voxels,
                                      map_nonfinite_unknown, path,                 path_too_short,
                                      mode_unknown};
}  // namespace rejected

// robot/odometry: position and velocity in W (the twist comes in the body frame, as ROS has it).
inline Decoded<OdometryInput> odometry(const nav_msgs::msg::Odometry& m, Nanoseconds received_ns) {
  const auto& q = m.pose().pose().orientation();
  const Eigen::Vector3d p = msg::vec(m.pose().pose().position()), v_body = msg::vec(m.twist().twist().linear());
  if (!finite(p) || !finite(v_body)) return Decoded<OdometryInput>::refuse(rejected::odometry_nonfinite);
  if (!valid_rotation(q.x(), q.y(), q.z(), q.w())) return Decoded<OdometryInput>::refuse(rejected::odometry_bad_quaternion);
  OdometryInput o;
  o.position = p;
  o.velocity = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized() * v_body;
  o.yaw_rad = yaw_of(q.x(), q.y(), q.z(), q.w());
  o.received_ns = received_ns;
  return Decoded<OdometryInput>::ok(o);
}

// headset/force: F_usr with the marker's filtered state, in W.
inline Decoded<ForceInput> force(const mri_msgs::msg::VirtualForce& m, Nanoseconds received_ns) {
  ForceInput f;
  f.force_n = msg::vec(m.force());
  f.marker_position = msg::vec(m.marker_position());
  f.marker_velocity = msg::vec(m.marker_velocity());
  f.active = m.active();
  if (!finite(f.force_n) || !finite(f.marker_position) || !finite(f.marker_velocity))
    return Decoded<ForceInput>::refuse(rejected::force_nonfinite);
  f.received_ns = received_ns;
  f.stamp_ns = msg::to_ns(m.header().stamp());
  return Decoded<ForceInput>::ok(f);
}

// map/local: the occupied voxels and the border of unobserved space, their non-finite points dropped
// and counted; a map without a sound voxel size is refused (the last good map stands).
struct MapInput {
  std::shared_ptr<std::vector<float>> occupied_xyz, unknown_xyz;
  double resolution_m = 0, unknown_cell_m = 0;
  bool ragged = false;
  std::uint64_t nonfinite_voxels = 0, nonfinite_unknown = 0;
};
inline Decoded<MapInput> local_map(const mri_msgs::msg::LocalMap& m) {
  if (!(m.resolution_m() > 0) || !std::isfinite(m.resolution_m()) || !(m.unknown_cell_m() >= 0) || !std::isfinite(m.unknown_cell_m()))
    return Decoded<MapInput>::refuse(rejected::map_resolution);
  MapInput out;
  auto take = [&out](const std::vector<float>& in, std::uint64_t& dropped) {
    auto kept = std::make_shared<std::vector<float>>();
    kept->reserve(in.size());
    for (std::size_t i = 0; i + 2 < in.size(); i += 3) {
      if (std::isfinite(in[i]) && std::isfinite(in[i + 1]) && std::isfinite(in[i + 2])) kept->insert(kept->end(), {in[i], in[i + 1], in[i + 2]});
      else ++dropped;
    }
    if (in.size() % 3 != 0) out.ragged = true;
    return kept;
  };
  out.occupied_xyz = take(m.occupied_xyz(), out.nonfinite_voxels);
  out.unknown_xyz = take(m.unknown_xyz(), out.nonfinite_unknown);
  out.resolution_m = m.resolution_m();
  out.unknown_cell_m = m.unknown_cell_m();
  return Decoded<MapInput>::ok(std::move(out));
}

// planning/path: its points with consecutive repeats removed; fewer than two left means "no path".
struct PathInput {
  std::vector<Eigen::Vector3d> points;
  std::size_t repeated_removed = 0;
  bool too_short = false;  // it had points, but fewer than two distinct ones
  Nanoseconds stamp_ns = 0;
};
inline Decoded<PathInput> path(const nav_msgs::msg::Path& m, std::size_t max_points) {
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(m.poses().size());
  for (const auto& p : m.poses()) pts.push_back(msg::vec(p.pose().position()));
  PathCheck check = check_path(pts, max_points);
  if (!check.error.empty()) return Decoded<PathInput>::refuse(rejected::path, check.error);
  PathInput out;
  out.too_short = !pts.empty() && check.points.size() < 2;
  out.points = std::move(check.points);
  out.repeated_removed = check.repeated_removed;
  out.stamp_ns = msg::to_ns(m.header().stamp());
  return Decoded<PathInput>::ok(std::move(out));
}

// control/mode: FPVI or APVI, with a damping function (none: the configured one).
struct ModeInput {
  Mode mode = Mode::fpvi;
  std::optional<DampingFunction> damping;
};
inline Decoded<ModeInput> mode(const mri_msgs::msg::InteractionMode& m) {
  ModeInput out;
  if (m.mode() != mode_k::MODE_FPVI && m.mode() != mode_k::MODE_APVI) return Decoded<ModeInput>::refuse(rejected::mode_unknown);
  if (!damping_from_wire(m.damping_function(), out.damping)) return Decoded<ModeInput>::refuse(rejected::mode_unknown);
  out.mode = static_cast<Mode>(m.mode());
  return Decoded<ModeInput>::ok(out);
}

// planning/status: whether it ends the goal (reached, failed for any reason, or idle).
inline bool ends_goal(const mri_msgs::msg::PlannerStatus& m) {
  return m.state() == status_k::STATE_IDLE || m.state() == status_k::STATE_REACHED || m.state() == status_k::STATE_FAILED;
}

inline mri_msgs::msg::Setpoint setpoint(const ControllerOutput& out, Nanoseconds stamp) {
  mri_msgs::msg::Setpoint sp;
  sp.header(msg::header(stamp, "world"));
  sp.position(msg::point(out.position));
  sp.velocity(msg::vector3(out.velocity));
  sp.acceleration(msg::vector3(out.acceleration));
  sp.yaw_rad(out.yaw_rad);
  sp.yaw_rate_rad_s(out.yaw_rate_rad_s);
  return sp;
}

// The clearance goes out as 1e9 m when nothing is in the map (the IDL's float64 has no infinity in
// JSON clients).
inline mri_msgs::msg::AdmittanceState state(const ControllerOutput& out, Nanoseconds stamp) {
  mri_msgs::msg::AdmittanceState st;
  st.header(msg::header(stamp, "world"));
  st.reference_position(msg::point(out.reference));
  st.commanded_position(msg::point(out.position));
  st.commanded_velocity(msg::vector3(out.velocity));
  st.user_force(msg::vector3(out.user_force));
  st.repulsive_force(msg::vector3(out.repulsive_force));
  st.virtual_force(msg::vector3(out.virtual_force));
  st.damping(msg::vector3(out.damping));
  st.theta_rad(out.theta_rad);
  st.mode(static_cast<std::uint8_t>(out.mode));
  st.segment_index(static_cast<std::uint32_t>(out.segment_index));
  st.hold_reason(static_cast<std::uint8_t>(out.hold));
  st.safety(static_cast<std::uint8_t>((out.safety_limited ? state_k::SAFETY_LIMITED : 0) |
                                      (out.safety_governed ? state_k::SAFETY_GOVERNED : 0) |
                                      (out.unmapped ? state_k::SAFETY_UNMAPPED : 0)));
  st.vehicle_clearance_m(std::isfinite(out.vehicle_clearance_m) ? out.vehicle_clearance_m : 1e9);
  st.force_stamp(msg::to_time(out.force_stamp_ns));
  return st;
}

}  // namespace mri::admittance::wire
