// One outgoing rosbridge message, encoded once per encoding on first use: as JSON text or CBOR, in
// W or in SR, and CBOR of the DDS sample's CDR bytes (cbor-raw). No sockets and no DDS.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "clock/clock.hpp"
#include "rosbridge.hpp"

namespace mri::gateway {

// One outgoing message in W and, when someone asked, in SR, and its CDR bytes when a stream asked for
// cbor-raw; each encoding made once, on first use (io thread only).
struct Outgoing {
  std::string topic;
  Json message[2];  // {"op": "publish", ...}: [0] in W, [1] in SR
  std::vector<std::string> binary_fields;  // msg fields that are uint8[] (base64 in JSON, bytes in CBOR)
  std::vector<std::uint8_t> raw;           // the DDS sample's CDR (cbor-raw)
  Nanoseconds received_ns = 0;
  std::shared_ptr<const std::string> text[2], cbor[2], raw_cbor;
  std::shared_ptr<const std::string> encoded(bool in_sr, Compression c) {
    const int f = in_sr ? 1 : 0;
    if (c == Compression::cbor_raw) {
      if (raw.empty()) return nullptr;
      if (!raw_cbor) {
        const Json m{{"op", "publish"}, {"topic", topic},
                     {"msg", {{"secs", received_ns / 1000000000}, {"nsecs", received_ns % 1000000000}, {"bytes", Json::binary(raw)}}}};
        const std::vector<std::uint8_t> bytes = Json::to_cbor(m);
        raw_cbor = std::make_shared<const std::string>(bytes.begin(), bytes.end());
      }
      return raw_cbor;
    }
    if (message[f].is_null()) return nullptr;
    if (c == Compression::none) {
      if (!text[f]) text[f] = std::make_shared<const std::string>(message[f].dump());
      return text[f];
    }
    if (!cbor[f]) {
      Json m = message[f];
      for (const auto& field : binary_fields) {
        auto it = m["msg"].find(field);
        std::vector<std::uint8_t> bytes;
        if (it != m["msg"].end() && it->is_string() && base64_decode(it->get<std::string>(), bytes)) *it = Json::binary(std::move(bytes));
      }
      const std::vector<std::uint8_t> bytes = Json::to_cbor(m);
      cbor[f] = std::make_shared<const std::string>(bytes.begin(), bytes.end());
    }
    return cbor[f];
  }
};

// The WebSocket frames one message becomes on a stream: one binary frame (CBOR; CBOR of the CDR, or
// plain CBOR when no CDR was kept, as for the voxels), or text, in rosbridge fragments of at most
// fragment_size characters when it is longer (0: never). Empty when the message has nothing for the
// stream's frame.
struct StreamFrames {
  std::vector<std::shared_ptr<const std::string>> frames;
  bool binary = false;
};

inline StreamFrames stream_frames(Outgoing& out, bool in_sr, Compression c, std::size_t fragment_size, const std::string& fragment_id) {
  StreamFrames r;
  auto frame = out.encoded(in_sr, c);
  if (!frame && c == Compression::cbor_raw) frame = out.encoded(in_sr, Compression::cbor);
  if (!frame) return r;
  r.binary = c != Compression::none;
  if (r.binary || fragment_size == 0 || frame->size() <= fragment_size) {
    r.frames.push_back(std::move(frame));
    return r;
  }
  for (auto& p : fragment(*frame, fragment_size, fragment_id)) r.frames.push_back(std::make_shared<const std::string>(std::move(p)));
  return r;
}

}  // namespace mri::gateway
