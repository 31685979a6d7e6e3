// The rosapi services the gateway answers (rosbridge clients ask them for the topic list, the nodes
// and the time): the values of one call from what the gateway bridges. No sockets and no DDS.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "clock/clock.hpp"
#include "rosbridge.hpp"

namespace mri::gateway {

// The rosapi services, by name without the leading slash.
inline const std::vector<std::string> kRosapiServices = {"rosapi/topics", "rosapi/topics_for_type", "rosapi/topic_type",
                                                         "rosapi/nodes",  "rosapi/services",        "rosapi/get_time"};

// What the answers are made of. Topic maps: full ROS name -> ROS 2 type (pkg/msg/Type).
struct RosapiView {
  const std::map<std::string, std::string>* inputs = nullptr;
  const std::map<std::string, std::string>* outputs = nullptr;
  std::vector<std::string> nodes;  // full node names
  Nanoseconds now_ns = 0;          // the gateway's clock
};

// The values of a call to service (with or without its leading slash) with args (a JSON object, or
// anything else for none), as rosapi gives them; nullopt when the gateway has no such service.
std::optional<Json> rosapi_call(const std::string& service, const Json& args, const RosapiView& view);

}  // namespace mri::gateway
