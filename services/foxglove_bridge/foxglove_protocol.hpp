// The Foxglove WebSocket protocol (subprotocol foxglove.websocket.v1,
// https://github.com/foxglove/ws-protocol/blob/main/docs/spec.md), the part this bridge speaks:
// serverInfo, advertise, status and the binary message data and time frames out; subscribe,
// unsubscribe, and with clientPublish a client's advertise, unadvertise and binary message data
// in. No sockets and no DDS: frames as bytes, client ops decoded and checked into one result.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace mri::foxglove {

using Json = nlohmann::json;

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";

// One topic the server offers: its channel.
struct Channel {
  std::uint32_t id = 0;
  std::string topic;        // ROS name: /mri/robot/odometry
  std::string encoding;     // cdr
  std::string schema_name;  // nav_msgs/msg/Odometry
  std::string schema;       // ros2msg text
  std::string schema_encoding = "ros2msg";
};

// Server -> client, text.
std::string server_info(const std::string& name, const std::vector<std::string>& capabilities, const std::string& session_id);
std::string advertise(const std::vector<Channel>& channels);
enum class Level : int { info = 0, warning = 1, error = 2 };
std::string status(Level level, const std::string& message);

// Server -> client, binary: opcode 1, subscription id (u32 LE), receive time (u64 ns LE), payload.
std::string message_data(std::uint32_t subscription_id, std::uint64_t receive_time_ns, const std::uint8_t* data, std::size_t size);
// opcode 2, the server's time (u64 ns LE).
std::string time_frame(std::uint64_t time_ns);

// Client -> server.
struct Subscribe {
  std::uint32_t id = 0, channel_id = 0;
};
struct ClientChannel {
  std::uint32_t id = 0;
  std::string topic, encoding, schema_name;
};
struct ClientOp {
  enum class Kind { subscribe, unsubscribe, advertise, unadvertise, other } kind = Kind::other;
  std::string op;                            // as sent, for "other"
  std::vector<Subscribe> subscriptions;      // subscribe
  std::vector<std::uint32_t> ids;            // unsubscribe: subscription ids; unadvertise: channel ids
  std::vector<ClientChannel> channels;       // advertise
};
// A text frame; nothing (and why in error) when it is not a JSON object with a known op and the
// fields that op needs, of the types the spec gives.
std::optional<ClientOp> parse_client_op(const std::string& text, std::string& error);

// A binary frame from the client: opcode 1 (message data), the client channel id, the payload.
struct ClientMessage {
  std::uint32_t channel_id = 0;
  std::vector<std::uint8_t> payload;
};
std::optional<ClientMessage> parse_client_binary(const std::string& bytes, std::string& error);

}  // namespace mri::foxglove
