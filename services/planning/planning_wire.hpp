// The planning service's messages <-> the planning library's structs. Every input is decoded and
// validated into one result type that names the rejection counter when it is refused; the library's
// enums are bound to the IDL's constants here, so a renumbered constant fails the build. No
// transport: the node reads and writes, this converts.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mri_msgs/msg/Goal.h"
#include "mri_msgs/msg/InteractionMode.h"
#include "mri_msgs/msg/LocalMap.h"
#include "mri_msgs/msg/PlannerStatus.h"
#include "msg/decoded.hpp"
#include "msg/stamp.hpp"
#include "nav_msgs/msg/Odometry.h"
#include "nav_msgs/msg/Path.h"
#include "session.hpp"

namespace mri::planning::wire {

namespace status_k = mri_msgs::msg::PlannerStatus_Constants;
namespace goal_k = mri_msgs::msg::Goal_Constants;
namespace mode_k = mri_msgs::msg::InteractionMode_Constants;

static_assert(static_cast<std::uint8_t>(State::idle) == status_k::STATE_IDLE);
static_assert(static_cast<std::uint8_t>(State::planning) == status_k::STATE_PLANNING);
static_assert(static_cast<std::uint8_t>(State::following) == status_k::STATE_FOLLOWING);
static_assert(static_cast<std::uint8_t>(State::reached) == status_k::STATE_REACHED);
static_assert(static_cast<std::uint8_t>(State::failed) == status_k::STATE_FAILED);
static_assert(static_cast<std::uint8_t>(State::paused) == status_k::STATE_PAUSED);
static_assert(static_cast<std::uint8_t>(Reason::none) == status_k::REASON_NONE);
static_assert(static_cast<std::uint8_t>(Reason::no_map) == status_k::REASON_NO_MAP);
static_assert(static_cast<std::uint8_t>(Reason::start_occupied) == status_k::REASON_START_OCCUPIED);
static_assert(static_cast<std::uint8_t>(Reason::goal_occupied) == status_k::REASON_GOAL_OCCUPIED);
static_assert(static_cast<std::uint8_t>(Reason::unreachable) == status_k::REASON_UNREACHABLE);
static_assert(static_cast<std::uint8_t>(Reason::timeout) == status_k::REASON_TIMEOUT);
static_assert(static_cast<std::uint8_t>(Reason::goal_invalid) == status_k::REASON_GOAL_INVALID);
static_assert(static_cast<std::uint8_t>(Reason::cancelled) == status_k::REASON_CANCELLED);

// Every rejection counter of the service, as it appears on `diagnostics`.
namespace rejected {
inline constexpr const char* odometry_nonfinite = "rejected.odometry_nonfinite";
inline constexpr const char* mode_unknown = "rejected.mode_unknown";
inline constexpr const char* goal_action = "rejected.goal_action";
inline constexpr const char* goal_nonfinite = "rejected.goal_nonfinite";
inline constexpr const char* cancel_not_active = "rejected.cancel_not_active";
inline constexpr const char* map_ragged = "rejected.map_ragged";
inline constexpr const char* map_resolution = "rejected.map_resolution";
inline constexpr const char* map_center_nonfinite = "rejected.map_center_nonfinite";
inline constexpr const char* map_nonfinite_voxels = "rejected.map_nonfinite_voxels";  // dropped one by one
inline constexpr const char* map_nonfinite_unknown = "rejected.map_nonfinite_unknown";
inline constexpr const char* all[] = {odometry_nonfinite, mode_unknown,   goal_action,          goal_nonfinite,
                                      cancel_not_active,  map_ragged,     map_resolution,       map_center_nonfinite,
                                      map_nonfinite_voxels, map_nonfinite_unknown};
}  // namespace rejected

template <class T>
using Decoded = msg::Decoded<T>;

inline Decoded<Eigen::Vector3d> odometry_position(const nav_msgs::msg::Odometry& m) {
  const auto& p = m.pose().pose().position();
  const Eigen::Vector3d v(p.x(), p.y(), p.z());
  if (!v.allFinite()) return Decoded<Eigen::Vector3d>::refuse(rejected::odometry_nonfinite);
  return Decoded<Eigen::Vector3d>::ok(v);
}

// planning/goal: set one (a non-finite position still goes to the session, which answers it as
// invalid with its id; `nonfinite` tells the node to count it) or cancel one (id 0: the active one).
struct GoalInput {
  enum class Action { set, cancel } action = Action::set;
  std::uint32_t id = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  bool nonfinite = false;
};
inline Decoded<GoalInput> goal(const mri_msgs::msg::Goal& g) {
  GoalInput in;
  in.id = g.goal_id();
  if (g.action() == goal_k::ACTION_CANCEL) {
    in.action = GoalInput::Action::cancel;
    return Decoded<GoalInput>::ok(in);
  }
  if (g.action() != goal_k::ACTION_SET) return Decoded<GoalInput>::refuse(rejected::goal_action);
  in.position = Eigen::Vector3d(g.position().x(), g.position().y(), g.position().z());
  in.nonfinite = !in.position.allFinite();
  return Decoded<GoalInput>::ok(in);
}

// control/mode: whether the planner runs (APVI) or not (FPVI: the active goal ends).
inline Decoded<bool> planner_on(const mri_msgs::msg::InteractionMode& m) {
  if (m.mode() == mode_k::MODE_FPVI) return Decoded<bool>::ok(false);
  if (m.mode() == mode_k::MODE_APVI) return Decoded<bool>::ok(true);
  return Decoded<bool>::refuse(rejected::mode_unknown);
}

// map/local, with non-finite voxels dropped and counted one by one; the rest of the map stands.
struct MapInput {
  std::vector<float> occupied_xyz;
  std::vector<float> unknown_xyz;  // empty when unobserved space is taken as free
  double resolution_m = 0;
  double unknown_cell_m = 0;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  std::uint64_t nonfinite_voxels = 0, nonfinite_unknown = 0;
};
inline Decoded<MapInput> local_map(const mri_msgs::msg::LocalMap& m, bool unknown_is_free) {
  const auto& xyz = m.occupied_xyz();
  if (xyz.size() % 3 != 0 || m.unknown_xyz().size() % 3 != 0) return Decoded<MapInput>::refuse(rejected::map_ragged);
  if (!(m.resolution_m() > 0) || !std::isfinite(m.resolution_m()) || !(m.unknown_cell_m() >= 0) || !std::isfinite(m.unknown_cell_m()))
    return Decoded<MapInput>::refuse(rejected::map_resolution);
  if (!std::isfinite(m.center().x()) || !std::isfinite(m.center().y()) || !std::isfinite(m.center().z()))
    return Decoded<MapInput>::refuse(rejected::map_center_nonfinite);
  auto take = [](const std::vector<float>& in, std::vector<float>& out, std::uint64_t& dropped) {
    out.reserve(in.size());
    for (std::size_t i = 0; i + 2 < in.size(); i += 3) {
      if (std::isfinite(in[i]) && std::isfinite(in[i + 1]) && std::isfinite(in[i + 2]))
        out.insert(out.end(), {in[i], in[i + 1], in[i + 2]});
      else
        ++dropped;
    }
  };
  MapInput out;
  take(xyz, out.occupied_xyz, out.nonfinite_voxels);
  // Unobserved space is not free: its border is kept out like an occupied voxel.
  if (!unknown_is_free && m.unknown_cell_m() > 0) take(m.unknown_xyz(), out.unknown_xyz, out.nonfinite_unknown);
  out.resolution_m = m.resolution_m();
  out.unknown_cell_m = m.unknown_cell_m();
  out.center = Eigen::Vector3d(m.center().x(), m.center().y(), m.center().z());
  return Decoded<MapInput>::ok(std::move(out));
}

inline nav_msgs::msg::Path path(const std::vector<Eigen::Vector3d>& points, Nanoseconds stamp) {
  nav_msgs::msg::Path out;
  out.header(msg::header(stamp, "world"));
  for (const auto& p : points) {
    geometry_msgs::msg::PoseStamped ps;
    ps.header(out.header());
    ps.pose().position().x(p.x());
    ps.pose().position().y(p.y());
    ps.pose().position().z(p.z());
    ps.pose().orientation().w(1.0);
    out.poses().push_back(ps);
  }
  return out;
}

inline mri_msgs::msg::PlannerStatus status(const Status& s, Nanoseconds stamp) {
  mri_msgs::msg::PlannerStatus m;
  m.header(msg::header(stamp, "world"));
  m.goal_id(s.goal_id);
  m.state(static_cast<std::uint8_t>(s.state));
  m.reason(static_cast<std::uint8_t>(s.reason));
  m.detail(s.detail);
  m.goal().x(s.goal.x());
  m.goal().y(s.goal.y());
  m.goal().z(s.goal.z());
  m.planning_time_s(s.planning_time_s);
  return m;
}

}  // namespace mri::planning::wire
