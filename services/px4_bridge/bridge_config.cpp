#include "bridge_config.hpp"

#include <cctype>

namespace mri::px4 {

namespace {
bool valid_name_chars(const std::string& t) {
  for (char c : t)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/')) return false;
  return t.find("//") == std::string::npos && (t.empty() || t.back() != '/');
}
bool valid_relative_topic(const std::string& t) { return !t.empty() && t.front() != '/' && valid_name_chars(t); }
bool valid_px4_namespace(const std::string& ns) { return ns.empty() || (ns.size() > 1 && ns.front() == '/' && valid_name_chars(ns)); }
}  // namespace

void BridgeConfig::load(config::Node n) {
  n.read("px4_namespace", px4_namespace);
  config::require(valid_px4_namespace(px4_namespace), n, "px4_namespace",
                  "must be empty or a namespace such as /px4_1, got '" + px4_namespace + "'");
  n.read("vehicle_status_topic", vehicle_status_topic);
  config::require(valid_relative_topic(vehicle_status_topic), n, "vehicle_status_topic",
                  "must be a relative topic name such as fmu/out/vehicle_status_v1, got '" + vehicle_status_topic + "'");
  n.read("vehicle_odometry_topic", vehicle_odometry_topic);
  config::require(valid_relative_topic(vehicle_odometry_topic), n, "vehicle_odometry_topic",
                  "must be a relative topic name such as fmu/out/vehicle_odometry, got '" + vehicle_odometry_topic + "'");
  n.read("setpoint_timeout_s", setpoint_timeout_s, 0.01, 5.0);
  n.read("proof_of_life_period_s", proof_of_life_period_s, 0.005, 0.5);  // 0.5 s: PX4's 2 Hz floor
  n.read("status_timeout_s", status_timeout_s, 0.1, 60.0);
  unsigned window = static_cast<unsigned>(time_sync_window);
  n.read("time_sync_window", window, 1u, 100000u);
  time_sync_window = window;
  n.read("request_offboard", request_offboard);
  n.read("request_arm", request_arm);
  n.read("request_after_s", request_after_s, 0.0, 60.0);
  n.read("request_period_s", request_period_s, 0.05, 60.0);
  n.read("max_requests", max_requests, 1, 1000);
  n.read("target_system", target_system, 0, 255);
  n.read("target_component", target_component, 0, 255);
  n.read("source_system", source_system, 0, 255);
  n.read("source_component", source_component, 0, 65535);
}

std::string px4_topic(const std::string& px4_namespace, const std::string& topic) { return px4_namespace + "/" + topic; }

}  // namespace mri::px4
