// Named QoS profiles. Their policies live in config/qos/mri_qos.xml; code only names them.
#pragma once

namespace mri::dds {

enum class QosProfile { perception, state, control, command, latched };

inline const char* profile_name(QosProfile profile) {
  switch (profile) {
    case QosProfile::perception: return "perception";
    case QosProfile::state: return "state";
    case QosProfile::control: return "control";
    case QosProfile::command: return "command";
    case QosProfile::latched: return "latched";
  }
  return "command";
}

}  // namespace mri::dds
