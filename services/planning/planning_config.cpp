#include "planning_config.hpp"

#include "config/vector3.hpp"

namespace mri::planning {

void PlanningConfig::load(config::Node n) {
  PlannerParams& p = planner;
  n.read("horizon_m", p.horizon_m, 0.2, 50.0);
  std::string region = p.disc ? "disc" : "sphere";
  n.read_choice("region", region, {"sphere", "disc"});
  p.disc = region == "disc";
  n.read("altitude_m", p.altitude_m, -100.0, 100.0);
  n.read("robot_radius_m", p.robot_radius_m, 0.0, 5.0);
  n.read("margin_m", p.margin_m, 0.0, 5.0);
  n.read("time_budget_s", p.time_budget_s, 0.001, 10.0);
  n.read("stop_at_first_solution", p.stop_at_first_solution);
  n.read("corridor_fallback", p.corridor_fallback);
  n.read("range_m", p.range_m, 0.01, 50.0);
  n.read("guide_bias", p.guide_bias, 0.0, 0.95);
  n.read("guide_sigma_m", p.guide_sigma_m, 0.0, 5.0);
  n.read("guide_clearance_m", p.guide_clearance_m, 0.0, 5.0);
  n.read("max_spacing_m", p.max_spacing_m, 0.05, 50.0);
  n.read("goal_tolerance_m", p.goal_tolerance_m, 0.001, 5.0);
  config::read_vector(n, "geofence_min_m", p.geofence_min_m);
  config::read_vector(n, "geofence_max_m", p.geofence_max_m);
  for (int a = 0; a < 3; ++a)
    config::require(p.geofence_min_m[a] < p.geofence_max_m[a], n, "geofence_max_m",
                    "must be above geofence_min_m on every axis");
  n.read("seed", p.seed, 0u, 4000000000u);
  n.read("replan_period_s", session.replan_period_s, 0.01, 60.0);
  n.read("reached_radius_m", session.reached_radius_m, 0.01, 10.0);
  n.read("deviation_m", session.deviation_m, 0.05, 20.0);
  n.read("resume_m", session.resume_m, 0.01, 20.0);
  config::require(session.resume_m < session.deviation_m, n, "resume_m", "must be below deviation_m");
  n.read("update_rate_hz", update_rate_hz, 0.5, 200.0);
  n.read("unknown_is_free", unknown_is_free);
}

}  // namespace mri::planning
