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

// rosbridge's compression of what a subscription receives.
enum class Compression { none, cbor, cbor_raw };

struct ClientOp {
  std::string op;     // advertise, unadvertise, publish, subscribe, unsubscribe, call_service, auth,
                      // set_level, fragment
  std::string id;     // optional request id as text (a subscription's key)
  Json id_json;       // the id as the client sent it (a number stays a number in replies); null if none
  std::string topic;  // publish, subscribe, advertise, unadvertise, unsubscribe
  std::string type;   // advertise, subscribe (optional), normalised to pkg/msg/Type
  std::string service;  // call_service
  Json msg;             // publish
  Json args;            // call_service
  double throttle_rate_ms = 0;  // subscribe
  int queue_length = 0;         // subscribe
  Compression compression = Compression::none;  // subscribe
  std::size_t fragment_size = 0;                // subscribe: larger messages go out as fragments; 0: never
  bool latch = false;                           // advertise
  std::string frame;            // subscribe: "sr" for positions in the headset's SR, else W
  bool delta = true;            // subscribe to map/voxels: false for the whole set every time
  std::string level;            // set_level: none, error, warning, info
  // auth: the plain token, or the rosauth fields (mac = SHA-512 of secret, client, dest, rand, t,
  // level and end, as hex).
  std::string token;
  std::string mac, client, dest, rand, auth_level;
  double t_s = 0, end_s = 0;
  // fragment
  std::string data;
  long long num = 0, total = 0;
};

struct ProtocolError {
  std::string message;  // for the client's status reply
  std::string counter;  // for diagnostics
  Json id;              // the request's id, when it had one
};

// A ROS type name in its ROS 2 spelling: "nav_msgs/Odometry" and "nav_msgs/msg/Odometry" both give
// "nav_msgs/msg/Odometry"; a service type "rosapi/Topics" gives "rosapi/srv/Topics" with kind "srv".
std::string ros2_type(const std::string& type, const char* kind = "msg");

// Parses one text frame. max_bytes: larger frames are refused without parsing.
// Returns the op or the error to reply with.
std::optional<ClientOp> parse_op(const std::string& text, std::size_t max_bytes, ProtocolError& error);
// The same for a message already decoded.
std::optional<ClientOp> parse_op(const Json& message, ProtocolError& error);
// A binary frame holding a CBOR message. Never throws (nlohmann's from_cbor may, even when told not
// to, e.g. on a map that claims 2^61 entries).
std::optional<ClientOp> parse_cbor_op(const std::string& bytes, std::size_t max_bytes, ProtocolError& error);

// {"op": "status", "level": "error", "msg": ..., "id": ...}; no id when id is null or "".
std::string status_message(const std::string& level, const std::string& message, const Json& id = Json());
// {"op": "service_response", "service": ..., "values": ..., "result": true, "id": ...}
std::string service_response(const std::string& service, const Json& values, bool result, const Json& id);

// Status levels in rosbridge's order; a client that set "warning" gets errors and warnings.
// -1 for a name that is not a level.
int status_level(const std::string& name);  // none 0, error 1, warning 2, info 3

// A message split into rosbridge fragments of at most `size` characters of its text each:
// {"op": "fragment", "id": ..., "data": ..., "num": i, "total": n}. One fragment per piece; the
// message itself when it fits.
std::vector<std::string> fragment(const std::string& text, std::size_t size, const std::string& id);

// Reassembles the fragments one client sends. At most max_messages messages in progress and
// max_bytes of data in all; a message that does not complete within timeout_s is dropped.
class Defragmenter {
 public:
  Defragmenter(std::size_t max_bytes, std::size_t max_messages = 8, double timeout_s = 10.0)
      : max_bytes_(max_bytes), max_messages_(max_messages), timeout_s_(timeout_s) {}
  enum class Result { incomplete, complete, refused };
  // Takes one fragment op. complete: `out` holds the whole message's text. refused: error says why.
  Result add(const ClientOp& fragment, double now_s, std::string& out, ProtocolError& error);
  std::size_t bytes() const { return bytes_; }

 private:
  struct Partial {
    std::vector<std::string> parts;
    std::vector<char> have;
    long long received = 0;
    double started_s = 0;
  };
  std::size_t max_bytes_, max_messages_;
  double timeout_s_;
  std::size_t bytes_ = 0;
  std::vector<std::pair<std::string, Partial>> partial_;
};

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
