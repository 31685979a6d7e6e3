// The names PX4's uXRCE-DDS client gives the topics the pipeline uses, relative to PX4's namespace
// (its -n option, UXRCE_DDS_NS), not the pipeline's. Names only, no DDS: the bridge's config takes
// its defaults from here, and common/dds/topics.hpp pairs each with its type and QoS profile.
#pragma once

namespace mri::msg::px4_topic_names {
inline constexpr const char* trajectory_setpoint = "fmu/in/trajectory_setpoint";
inline constexpr const char* offboard_control_mode = "fmu/in/offboard_control_mode";
inline constexpr const char* vehicle_command = "fmu/in/vehicle_command";
inline constexpr const char* vehicle_odometry = "fmu/out/vehicle_odometry";
// PX4 v1.16 publishes VehicleStatus version 1 here; PX4 v1.15 used fmu/out/vehicle_status.
inline constexpr const char* vehicle_status = "fmu/out/vehicle_status_v1";
}  // namespace mri::msg::px4_topic_names
