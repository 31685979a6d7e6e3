// What a headset (or anything that opens the gateway's WebSocket) may send: one text frame, parsed
// as a rosbridge op, and its msg decoded the way the gateway decodes each topic's messages.
#include <cstddef>
#include <cstdint>
#include <string>

#include "headset_messages.hpp"
#include "rosbridge.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace mri::gateway;
  const std::string text(reinterpret_cast<const char*>(data), size);
  ProtocolError error;
  const auto op = parse_op(text, 1 << 20, error);
  if (!op) return 0;
  std::string err;
  (void)frame_id(op->msg);
  Eigen::Vector3d p;
  (void)decode_position(op->msg, p, err);
  Eigen::Quaterniond q;
  bool present = false;
  (void)decode_orientation(op->msg, q, present, err);
  std::uint8_t mode = 0, fn = 0;
  (void)decode_mode(op->msg, mode, fn, err);
  std::vector<Eigen::Vector3f> points;
  (void)decode_points(op->msg, 100000, points, err);
  std::vector<std::uint8_t> bytes;
  if (op->msg.is_object() && op->msg.contains("data") && op->msg["data"].is_string())
    (void)base64_decode(op->msg["data"].get<std::string>(), bytes);
  (void)status_message("error", err, op->id);
  return 0;
}
