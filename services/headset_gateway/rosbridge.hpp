// The rosbridge v2 protocol: parsing and checking what a client sends, and building what it receives.
// No sockets and no DDS here.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mri::gateway {

using Json = nlohmann::json;

struct ClientOp {
  std::string op;     // advertise, unadvertise, publish, subscribe, unsubscribe, call_service, auth
  std::string id;     // optional request id, echoed in replies
  std::string topic;  // publish, subscribe, advertise, unadvertise, unsubscribe
  std::string type;   // advertise, subscribe (optional)
  std::string service;  // call_service
  Json msg;             // publish
  Json args;            // call_service
  double throttle_rate_ms = 0;  // subscribe
  int queue_length = 0;         // subscribe
  bool cbor = false;            // subscribe with compression "cbor": binary CBOR frames
  std::string frame;            // subscribe: "sr" for positions in the headset's SR, else W
  bool delta = true;            // subscribe to map/voxels: false for the whole set every time
  std::string token;            // auth
};

struct ProtocolError {
  std::string message;  // for the client's status reply
  std::string counter;  // for diagnostics
  std::string id;
};

// Parses one text frame. max_bytes: larger frames are refused without parsing.
// Returns the op or the error to reply with.
std::optional<ClientOp> parse_op(const std::string& text, std::size_t max_bytes, ProtocolError& error);

// {"op": "status", "level": "error", "msg": ..., "id": ...}
std::string status_message(const std::string& level, const std::string& message, const std::string& id = "");
// {"op": "service_response", "service": ..., "values": ..., "result": true, "id": ...}
std::string service_response(const std::string& service, const Json& values, bool result, const std::string& id);

std::string base64_encode(const std::uint8_t* data, std::size_t size);
bool base64_decode(const std::string& text, std::vector<std::uint8_t>& out);

// Reads a finite number at key; false (and error text) when missing, not a number or not finite.
bool get_number(const Json& obj, const char* key, double& out, std::string& error);

// A token bucket: `rate` messages per second, bursts up to `burst`.
class RateLimiter {
 public:
  RateLimiter(double rate_per_s, double burst) : rate_(rate_per_s), burst_(burst), tokens_(burst) {}
  bool allow(double now_s);

 private:
  double rate_, burst_, tokens_;
  double last_ = -1;
};

}  // namespace mri::gateway
