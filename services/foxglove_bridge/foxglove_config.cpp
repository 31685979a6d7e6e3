#include "foxglove_config.hpp"

#include "dds/raw.hpp"

namespace mri::foxglove {

void FoxgloveConfig::load(config::Node n) {
  n.read("bind_address", bind_address);
  n.read("port", port, 0, 65535);
  unsigned frame = static_cast<unsigned>(max_frame_bytes), queue = static_cast<unsigned>(max_queue), bytes = static_cast<unsigned>(max_queue_bytes);
  n.read("max_frame_bytes", frame, 1024u, 1u << 30);
  n.read("max_queue", queue, 1u, 100000u);
  n.read("max_queue_bytes", bytes, 65536u, 1u << 30);
  max_frame_bytes = frame, max_queue = queue, max_queue_bytes = bytes;
  n.read("time_rate_hz", time_rate_hz, 0.1, 1000.0);
  n.read("client_publish_topics", client_publish_topics);
  for (const auto& t : client_publish_topics)
    if (!dds::pipeline_topic(t)) n.fail("client_publish_topics", "no pipeline topic '" + t + "'");
}

}  // namespace mri::foxglove
