// Config of the PX4 bridge (section `px4_bridge`).
#pragma once

#include <string>

#include "config/config.hpp"
#include "msg/px4_topic_names.hpp"

namespace mri::px4 {

struct BridgeConfig {
  // PX4's uxrce_dds_client namespace (its -n option, UXRCE_DDS_NS): "" gives rt/fmu/..., "/px4_1"
  // gives rt/px4_1/fmu/.... Independent of the pipeline's namespace.
  std::string px4_namespace;
  // PX4 v1.16 publishes VehicleStatus version 1 there; PX4 v1.15 used fmu/out/vehicle_status.
  std::string vehicle_status_topic = msg::px4_topic_names::vehicle_status;
  std::string vehicle_odometry_topic = msg::px4_topic_names::vehicle_odometry;
  double setpoint_timeout_s = 0.3;        // no control/setpoint for this long: the proof of life stops
  double proof_of_life_period_s = 0.1;    // OffboardControlMode every this (PX4 needs at least 2 Hz)
  double status_timeout_s = 2.0;          // no VehicleStatus for this long: diagnostics say PX4 is silent
  std::size_t time_sync_window = 200;     // odometry samples the clock offset is the minimum of
  // Offboard and arming stay with the pilot unless these are set; then the bridge asks PX4 once the
  // setpoints have streamed for request_after_s, again every request_period_s until PX4 reports the
  // state, at most max_requests times per stream.
  bool request_offboard = false;
  bool request_arm = false;
  double request_after_s = 1.0;
  double request_period_s = 1.0;
  int max_requests = 10;
  int target_system = 1;      // MAVLink system id of the autopilot
  int target_component = 1;
  int source_system = 1;
  int source_component = 1;

  // Reads the `px4_bridge` section; throws config::Error naming the bad key and value.
  void load(config::Node node);
};

// "" or "/px4_1" + "fmu/in/trajectory_setpoint" -> "/fmu/in/..." or "/px4_1/fmu/in/...", a name that
// ignores the pipeline's namespace.
std::string px4_topic(const std::string& px4_namespace, const std::string& topic);

}  // namespace mri::px4
