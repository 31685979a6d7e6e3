// Every topic of the pipeline: its name under the namespace, its type and its QoS profile.
// Services name topics through these constants, never through string literals.
#pragma once

#include "dds/qos.hpp"
#include "dds/types.hpp"
#include "msg/px4_topic_names.hpp"

namespace mri::dds {

template <class Msg>
struct TopicDef {
  using Type = Msg;
  const char* name;    // relative to the namespace: "control/setpoint" -> rt/<ns>/control/setpoint
  QosProfile profile;  // writers and readers of the topic both use it
};

namespace topics {
// Perception path: big, frequent, stale fast.
inline constexpr TopicDef<mri_msgs::msg::SensorCloud> robot_points{"robot/points", QosProfile::perception};
inline constexpr TopicDef<mri_msgs::msg::SensorCloud> headset_points{"headset/points", QosProfile::perception};
inline constexpr TopicDef<mri_msgs::msg::LocalMap> map_local{"map/local", QosProfile::perception};
// State: newest wins.
inline constexpr TopicDef<nav_msgs::msg::Odometry> robot_odometry{"robot/odometry", QosProfile::state};
inline constexpr TopicDef<mri_msgs::msg::AdmittanceState> control_state{"control/state", QosProfile::state};
inline constexpr TopicDef<geometry_msgs::msg::PoseStamped> headset_pose{"headset/pose", QosProfile::state};
// The simulator's true pose (robot/odometry may carry noise); only the simulation publishes it.
inline constexpr TopicDef<nav_msgs::msg::Odometry> sim_ground_truth{"sim/ground_truth", QosProfile::state};
// What the scripted person did (steps, link drops); only the simulation publishes it.
inline constexpr TopicDef<mri_msgs::msg::SimEvent> sim_events{"sim/events", QosProfile::command};
// Control path: reliable, with deadline and liveliness.
inline constexpr TopicDef<mri_msgs::msg::VirtualForce> headset_force{"headset/force", QosProfile::control};
inline constexpr TopicDef<mri_msgs::msg::Setpoint> control_setpoint{"control/setpoint", QosProfile::control};
// Commands: a late joiner gets the current one.
inline constexpr TopicDef<mri_msgs::msg::Goal> planning_goal{"planning/goal", QosProfile::command};
inline constexpr TopicDef<mri_msgs::msg::InteractionMode> control_mode{"control/mode", QosProfile::command};
inline constexpr TopicDef<nav_msgs::msg::Path> planning_path{"planning/path", QosProfile::command};
inline constexpr TopicDef<mri_msgs::msg::PlannerStatus> planning_status{"planning/status", QosProfile::command};
inline constexpr TopicDef<mri_msgs::msg::MapCommand> map_command{"map/command", QosProfile::command};
// Latched products of the map, and health.
inline constexpr TopicDef<sensor_msgs::msg::PointCloud2> map_voxels{"map/voxels", QosProfile::latched};
inline constexpr TopicDef<mri_msgs::msg::Mesh> map_mesh{"map/mesh", QosProfile::latched};
inline constexpr TopicDef<visualization_msgs::msg::Marker> map_mesh_marker{"map/mesh_marker", QosProfile::latched};
inline constexpr TopicDef<octomap_msgs::msg::Octomap> map_octomap{"map/octomap", QosProfile::latched};
inline constexpr TopicDef<mri_msgs::msg::ServiceStatus> diagnostics{"diagnostics", QosProfile::latched};
}  // namespace topics

// PX4's own topics (its uXRCE-DDS client), named under PX4's namespace rather than the pipeline's:
// px4::px4_topic(px4_namespace, def.name). Their QoS is PX4's.
namespace px4_topics {
namespace names = msg::px4_topic_names;
inline constexpr TopicDef<px4_msgs::msg::TrajectorySetpoint> trajectory_setpoint{names::trajectory_setpoint, QosProfile::px4_in};
inline constexpr TopicDef<px4_msgs::msg::OffboardControlMode> offboard_control_mode{names::offboard_control_mode, QosProfile::px4_in};
inline constexpr TopicDef<px4_msgs::msg::VehicleCommand> vehicle_command{names::vehicle_command, QosProfile::px4_command};
inline constexpr TopicDef<px4_msgs::msg::VehicleOdometry> vehicle_odometry{names::vehicle_odometry, QosProfile::px4_out};
inline constexpr TopicDef<px4_msgs::msg::VehicleStatus> vehicle_status{names::vehicle_status, QosProfile::px4_out};
}  // namespace px4_topics

}  // namespace mri::dds
