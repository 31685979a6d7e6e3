#include "config/pipeline_check.hpp"

#include <sstream>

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

}  // namespace mri::config
