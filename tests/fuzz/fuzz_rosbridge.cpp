// What a headset (or anything that opens the gateway's WebSocket) may send: one frame, parsed as a
// rosbridge op from JSON text or from CBOR (a binary frame), reassembled when it is a fragment,
// completed with a type's defaults, and its msg decoded the way the gateway decodes each topic's
// messages.
#include <cstddef>
#include <cstdint>
#include <string>

#include "headset_messages.hpp"
#include "rosbridge.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace mri::gateway;
  const std::string text(reinterpret_cast<const char*>(data), size);
  ProtocolError error;
  auto op = parse_op(text, 1 << 20, error);
  if (!op) op = parse_cbor_op(text, 1 << 20, error);  // as a binary frame
  if (!op) return 0;
  if (op->op == "fragment") {
    static Defragmenter fragments(1 << 16);
    std::string whole;
    if (fragments.add(*op, 0.0, whole, error) == Defragmenter::Result::complete) (void)parse_op(whole, 1 << 20, error);
    return 0;
  }
  std::vector<std::string> filled;
  for (const char* type : {"geometry_msgs/msg/PoseStamped", "std_msgs/msg/Bool", "sensor_msgs/msg/PointCloud2"}) {
    Json m = op->msg;
    complete_message(m, default_message(type), filled);
  }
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
  (void)status_message("error", err, op->id_json);
  return 0;
}
