// Config of the Foxglove bridge.
#pragma once

#include <string>
#include <vector>

#include "config/config.hpp"

namespace mri::foxglove {

struct FoxgloveConfig {
  std::string bind_address = "127.0.0.1";  // 0.0.0.0 to serve Foxglove on another machine
  int port = 8765;                         // Foxglove's default; 0: any free port (logged)
  std::size_t max_frame_bytes = 16 << 20;  // a client's frames up to this are read; beyond, refused
  std::size_t max_queue = 256;             // per client outgoing frames; a slow client loses its own oldest
  std::size_t max_queue_bytes = 64 << 20;  // per client outgoing bytes, the same rule
  double time_rate_hz = 10;                // the server's time (capability "time")
  // What a client may publish (clientPublish), relative to the namespace: the commands a person gives.
  std::vector<std::string> client_publish_topics{"planning/goal", "control/mode", "map/command"};

  void load(config::Node node);
};

}  // namespace mri::foxglove
