// map/voxels toward one client's stream. A frame is built (and encoded) off the io thread, so at most
// one is with the encoder at a time: a map that comes meanwhile waits, and only the newest does. A
// frame dropped from the client's full queue is undone in the client's copy, and what it carried is
// sent once the client's queue drains. No sockets and no DDS.
#pragma once

#include <memory>
#include <mutex>
#include <optional>

#include "gateway_wire.hpp"
#include "outgoing.hpp"
#include "voxel_delta.hpp"

namespace mri::gateway {

class VoxelStream {
 public:
  // io thread. A new map: true when it goes to the encoder now; false when it waits for the frame
  // with the encoder (and replaces any map that waited before it).
  bool offer(std::shared_ptr<const wire::VoxelSet> set) {
    if (encoding_) {
      waiting_ = std::move(set);
      return false;
    }
    encoding_ = true;
    return true;
  }
  // io thread. The encoder's frame is back: the map that waited meanwhile, if one did (offer it).
  std::shared_ptr<const wire::VoxelSet> encoded() {
    encoding_ = false;
    return std::move(waiting_);
  }
  // Encoder thread. The frame toward the client for `set`: everything when full, else what changed
  // since its copy; nothing when nothing changed and the client has had a frame.
  std::optional<VoxelFrame> build(const wire::VoxelSet& set, bool full) {
    std::lock_guard<std::mutex> lock(mutex_);
    VoxelFrame frame = voxels_.next(set.voxels, full);
    if (frame.voxels.empty() && !full && voxels_.has_copy()) return std::nullopt;
    return frame;
  }
  // io thread. A frame never reached the client.
  void lost(const VoxelFrame& frame) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      voxels_.lost(frame);
    }
    resync_ = true;
  }
  // io thread. The client's queue drained: true once after a frame was lost (send the newest map).
  bool take_resync() {
    const bool r = resync_;
    resync_ = false;
    return r;
  }

 private:
  std::mutex mutex_;
  VoxelDelta voxels_;  // guarded by mutex_
  // io thread only:
  bool resync_ = false;
  bool encoding_ = false;
  std::shared_ptr<const wire::VoxelSet> waiting_;
};

// One voxel frame as the message to a client's stream, in W or in SR (topic: its ROS name).
inline std::shared_ptr<Outgoing> voxel_outgoing(const std::string& topic, const VoxelFrame& frame, const std_msgs::msg::Header& header,
                                               const wire::OutFrame& f, bool in_sr) {
  auto out = std::make_shared<Outgoing>();
  out->topic = topic;
  out->binary_fields = {wire::bridged("map/voxels")->binary_field};
  out->message[in_sr ? 1 : 0] = Json{{"op", "publish"}, {"topic", topic}, {"msg", wire::voxels_json(frame.voxels, header, f)}};
  return out;
}

}  // namespace mri::gateway
