// `mri config check <dir>`: the rules between the services' configs (common/config/pipeline_check.hpp)
// applied to the files of one pipeline.
#pragma once

#include <string>

namespace mri::tools {

// Reads mapping.yaml, planning.yaml and admittance.yaml in dir (a file that is not there: that
// service's defaults) with each service's loader (types and ranges; unknown keys are the service's
// to refuse) and applies the cross-service rules.
// Throws config::Error naming the file and key.
void check_pipeline_configs(const std::string& dir);

// What a run's report takes from the configs in dir, as the services read them:
//   - command_max_acceleration_m_s2: admittance.safety.max_acceleration_m_s2;
//   - control_period_s: 1 / admittance.rate_hz;
//   - link_drop_hold_s: how soon after a headset's link drops the drone holds, at the latest: the
//     gateway stops the force when no marker came for headset_gateway.marker_timeout_s (a link that
//     dropped silently), the admittance holds when no force came for admittance.force_timeout_s,
//     and the hold shows in the next control step;
//   - map_save_period_s: mapping.save_period_s when the mapping service saves its map (map_path set),
//     0 when it does not;
//   - vehicle_lag_s: admittance.safety.vehicle_lag_s, the lag the safety filter assumes the vehicle
//     follows its command within.
struct RunLimits {
  double command_max_acceleration_m_s2 = 0;
  double control_period_s = 0;
  double link_drop_hold_s = 0;
  double map_save_period_s = 0;
  double vehicle_lag_s = 0;
};
RunLimits run_limits(const std::string& dir);

int config_command(int argc, char** argv);

}  // namespace mri::tools
