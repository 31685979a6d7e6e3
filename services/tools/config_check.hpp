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

// admittance.safety.max_acceleration_m_s2 (m/s^2) and the control period (s, 1 / admittance.rate_hz)
// of the admittance.yaml in dir, as the service reads them.
double command_max_acceleration_m_s2(const std::string& dir);
double control_period_s(const std::string& dir);

int config_command(int argc, char** argv);

}  // namespace mri::tools
