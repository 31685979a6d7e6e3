#include "admittance_config.hpp"

#include "config/vector3.hpp"

namespace mri::admittance {

void AdmittanceConfig::load(config::Node n) {
  ControllerParams& c = controller;
  n.read("rate_hz", rate_hz, 1.0, 1000.0);
  n.read("loop_priority", loop_priority, 0, 99);
  config::read_vector(n, "mass_kg", c.mass_kg, 1e-3, 1e3);
  config::read_vector(n, "stiffness_kg_s2", c.stiffness_kg_s2, 1e-3, 1e5);
  config::read_vector(n, "fpvi_damping_kg_s", c.fpvi_damping_kg_s, 1e-3, 1e5);
  config::read_vector(n, "apvi_damping_min_kg_s", c.apvi_damping_min_kg_s, 1e-3, 1e5);
  config::read_vector(n, "apvi_damping_max_kg_s", c.apvi_damping_max_kg_s, 1e-3, 1e5);
  for (int i = 0; i < 3; ++i)
    config::require(c.apvi_damping_max_kg_s[i] >= c.apvi_damping_min_kg_s[i], n, "apvi_damping_max_kg_s",
                    "must not be below apvi_damping_min_kg_s on any axis");
  std::string fn = "linear";
  n.read_choice("damping_function", fn, {"linear", "squared", "exponential"});
  c.damping_function = *parse_damping(fn);
  n.read("max_user_force_n", c.max_user_force_n, 0.0, 1e4);
  n.read("odometry_timeout_s", c.odometry_timeout_s, 0.005, 10.0);
  n.read("force_timeout_s", c.force_timeout_s, 0.005, 10.0);
  n.read("segment_advance_radius_m", c.segment_advance_radius_m, 0.0, 10.0);
  n.read("segment_advance_max_offset_m", c.segment_advance_max_offset_m, 0.0, 100.0);
  config::require(c.segment_advance_max_offset_m >= c.segment_advance_radius_m, n, "segment_advance_max_offset_m",
                  "must be at least segment_advance_radius_m");
  n.read("handover_s", c.handover_s, 0.0, 60.0);
  unsigned max_points = static_cast<unsigned>(max_path_points);
  n.read("max_path_points", max_points, 2u, 1000000u);
  max_path_points = max_points;

  config::Node rep = n.child("repulsion");
  rep.read("surface_force_n", c.repulsion.surface_force_n, 0.0, 1e4);
  rep.read("decay_per_m", c.repulsion.decay_per_m, 0.0, 100.0);
  rep.read("horizon_m", c.repulsion.horizon_m, 0.01, 20.0);
  rep.read("in_apvi", c.repulsion_in_apvi);

  config::Node yaw = n.child("yaw");
  yaw.read("follows_pull", c.yaw_follows_pull);
  yaw.read("rate_rad_s", c.yaw_rate_rad_s, 0.0, 20.0);
  yaw.read("min_force_n", c.yaw_min_force_n, 0.0, 1000.0);

  config::Node alt = n.child("fixed_altitude");
  alt.read("enabled", c.fixed_altitude);
  alt.read("altitude_m", c.altitude_m, -1e3, 1e3);

  config::Node s = n.child("safety");
  s.read("max_speed_m_s", c.safety.max_speed_m_s, 0.01, 50.0);
  s.read("max_acceleration_m_s2", c.safety.max_acceleration_m_s2, 0.01, 100.0);
  s.read("tracking_gain_per_s", c.safety.tracking_gain_per_s, 0.1, 1000.0);
  config::read_vector(s, "geofence_min_m", c.safety.geofence_min_m, -1e5, 1e5);
  config::read_vector(s, "geofence_max_m", c.safety.geofence_max_m, -1e5, 1e5);
  for (int i = 0; i < 3; ++i)
    config::require(c.safety.geofence_min_m[i] < c.safety.geofence_max_m[i], s, "geofence_max_m",
                    "must be above geofence_min_m on every axis");
  s.read("vehicle_lag_s", c.safety.vehicle_lag_s, 0.01, 5.0);
  s.read("braking_m_s2", c.safety.braking_m_s2, 0.1, 100.0);
  s.read("robot_radius_m", robot_radius_m, 0.0, 10.0);
  s.read("obstacle_margin_m", obstacle_margin_m, 0.0, 10.0);
  c.safety.inflation_m = robot_radius_m + obstacle_margin_m;
}

}  // namespace mri::admittance
