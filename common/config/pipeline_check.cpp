#include "config/pipeline_check.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include "config/config.hpp"

namespace mri::config {

double required_local_radius_m(const LocalMapCoverage& c) {
  return c.horizon_m + c.clearance_m + c.max_speed_m_s / c.local_rate_hz;
}

void check_local_map_coverage(const LocalMapCoverage& c) {
  const double need = required_local_radius_m(c);
  if (c.local_radius_m + 1e-9 >= need) return;
  std::ostringstream s;
  s << "mapping.local_radius_m = " << c.local_radius_m << " does not cover planning.horizon_m = " << c.horizon_m
    << ": map/local must reach the horizon, plus the planner's clearance (" << c.clearance_m
    << " m), plus the drone's motion between two map/local updates (admittance.safety.max_speed_m_s "
    << c.max_speed_m_s << " m/s / mapping.local_rate_hz " << c.local_rate_hz << " Hz), so at least " << need
    << " m; raise mapping.local_radius_m or lower planning.horizon_m";
  throw Error(s.str());
}

void check_vehicle_agreement(const VehicleAgreement& v) {
  auto differ = [](double a, double b) { return std::abs(a - b) > 1e-9; };
  auto fail = [](const std::string& a_key, double a, const std::string& b_key, double b) {
    std::ostringstream s;
    s << a_key << " = " << a << " differs from " << b_key << " = " << b
      << ": the planner and the safety layer must know the same vehicle; set both to one value";
    throw Error(s.str());
  };
  if (differ(v.planning_robot_radius_m, v.admittance_robot_radius_m))
    fail("planning.robot_radius_m", v.planning_robot_radius_m, "admittance.safety.robot_radius_m", v.admittance_robot_radius_m);
  if (differ(v.planning_margin_m, v.admittance_margin_m))
    fail("planning.margin_m", v.planning_margin_m, "admittance.safety.obstacle_margin_m", v.admittance_margin_m);
  const char* axis[3] = {"x", "y", "z"};
  struct Bound {
    const char* key;
    const double *planning, *admittance;
  };
  for (const Bound& b : {Bound{"geofence_min_m", v.planning_geofence_min_m, v.admittance_geofence_min_m},
                         Bound{"geofence_max_m", v.planning_geofence_max_m, v.admittance_geofence_max_m}})
    for (int i = 0; i < 3; ++i)
      if (differ(b.planning[i], b.admittance[i]))
        fail(std::string("planning.") + b.key + " (" + axis[i] + ")", b.planning[i],
             std::string("admittance.safety.") + b.key + " (" + axis[i] + ")", b.admittance[i]);
  if (v.planning_disc && v.admittance_fixed_altitude && differ(v.planning_altitude_m, v.admittance_altitude_m))
    fail("planning.altitude_m", v.planning_altitude_m, "admittance.fixed_altitude.altitude_m", v.admittance_altitude_m);
}

}  // namespace mri::config
