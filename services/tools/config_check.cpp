#include "config_check.hpp"

#include <filesystem>
#include <iostream>

#include "admittance_config.hpp"
#include "config/config.hpp"
#include "config/pipeline_check.hpp"
#include "gateway_config.hpp"
#include "mapping_config.hpp"
#include "planning_config.hpp"

namespace mri::tools {

namespace {

template <class C>
C load_section(const std::string& dir, const std::string& service) {
  C c;
  const std::string path = dir + "/" + service + ".yaml";
  if (std::filesystem::exists(path)) c.load(config::Node::load_file(path).child(service));
  return c;
}

}  // namespace

RunLimits run_limits(const std::string& dir) {
  const auto admittance = load_section<admittance::AdmittanceConfig>(dir, "admittance");
  const auto gateway = load_section<gateway::GatewayConfig>(dir, "headset_gateway");
  RunLimits r;
  r.command_max_acceleration_m_s2 = admittance.controller.safety.max_acceleration_m_s2;
  r.control_period_s = 1.0 / admittance.rate_hz;
  r.link_drop_hold_s = gateway.marker_timeout_s + admittance.controller.force_timeout_s + r.control_period_s;
  const auto mapping = load_section<mapping::MappingConfig>(dir, "mapping");
  r.map_save_period_s = mapping.map_path.empty() ? 0.0 : mapping.save_period_s;
  r.vehicle_lag_s = admittance.controller.safety.vehicle_lag_s;
  return r;
}

void check_pipeline_configs(const std::string& dir) {
  const auto mapping = load_section<mapping::MappingConfig>(dir, "mapping");
  const auto planning = load_section<planning::PlanningConfig>(dir, "planning");
  const auto admittance = load_section<admittance::AdmittanceConfig>(dir, "admittance");
  config::LocalMapCoverage c;
  c.local_radius_m = mapping.local_radius_m;
  c.local_rate_hz = mapping.local_rate_hz;
  c.horizon_m = planning.planner.horizon_m;
  c.clearance_m = planning.planner.robot_radius_m + planning.planner.margin_m;
  c.max_speed_m_s = admittance.controller.safety.max_speed_m_s;
  config::VehicleAgreement v;
  const auto& pp = planning.planner;
  const auto& ac = admittance.controller;
  v.planning_robot_radius_m = pp.robot_radius_m;
  v.admittance_robot_radius_m = admittance.robot_radius_m;
  v.planning_margin_m = pp.margin_m;
  v.admittance_margin_m = admittance.obstacle_margin_m;
  for (int i = 0; i < 3; ++i) {
    v.planning_geofence_min_m[i] = pp.geofence_min_m[i];
    v.planning_geofence_max_m[i] = pp.geofence_max_m[i];
    v.admittance_geofence_min_m[i] = ac.safety.geofence_min_m[i];
    v.admittance_geofence_max_m[i] = ac.safety.geofence_max_m[i];
  }
  v.planning_disc = pp.disc;
  v.planning_altitude_m = pp.altitude_m;
  v.admittance_fixed_altitude = ac.fixed_altitude;
  v.admittance_altitude_m = ac.altitude_m;
  try {
    config::check_local_map_coverage(c);
    config::check_vehicle_agreement(v);
  } catch (const config::Error& e) {
    throw config::Error(dir + ": " + e.what());
  }
}

int config_command(int argc, char** argv) {
  if (argc != 2 || std::string(argv[0]) != "check") {
    std::cerr << "usage: mri config check <dir>   the services' configs in dir (mapping.yaml, planning.yaml,\n"
                 "                                admittance.yaml), each read as its service reads it and checked against the others\n";
    return 2;
  }
  try {
    check_pipeline_configs(argv[1]);
  } catch (const std::exception& e) {
    std::cerr << "mri config check: " << e.what() << "\n";
    return config::kExitConfig;
  }
  std::cout << "mri config check: " << argv[1] << ": the services' configs agree\n";
  return 0;
}

}  // namespace mri::tools
