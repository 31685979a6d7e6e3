// Named QoS profiles. Their policies live in config/qos/mri_qos.xml; code only names them.
#pragma once

namespace mri::dds {

enum class QosProfile { perception, state, control, command, latched, px4_in, px4_out, px4_command };

inline const char* profile_name(QosProfile profile) {
  switch (profile) {
    case QosProfile::perception: return "perception";
    case QosProfile::state: return "state";
    case QosProfile::control: return "control";
    case QosProfile::command: return "command";
    case QosProfile::latched: return "latched";
    case QosProfile::px4_in: return "px4_in";
    case QosProfile::px4_out: return "px4_out";
    case QosProfile::px4_command: return "px4_command";
  }
  return "command";
}

}  // namespace mri::dds
