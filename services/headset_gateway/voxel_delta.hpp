// map/voxels toward one client: what changed since the copy the client holds. The client's copy is
// what it was sent; a frame that never reached it (dropped from a full queue) is undone here, so the
// next frame carries again what the lost one carried. No sockets and no DDS here.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace mri::gateway {

// One voxel of map/voxels: its centre in W, its sources, and a key (the centre on a 1 mm lattice).
struct Voxel {
  std::uint64_t key = 0;
  float x = 0, y = 0, z = 0;
  std::uint32_t source = 0;
};

// The 1 mm lattice key of a centre (21 bits per axis, +-1048 m), and back.
std::uint64_t voxel_key(float x, float y, float z);
void voxel_centre(std::uint64_t key, float& x, float& y, float& z);

// The voxels of one frame toward a client: the changed ones with their sources, then the removed ones
// with source 0.
struct VoxelFrame {
  std::vector<Voxel> voxels;
  std::size_t changed = 0;  // the first `changed` of them; the rest are removals
};

class VoxelDelta {
 public:
  // The frame that brings the client from its copy to `now`: everything when full, else only what
  // changed. Empty (and nothing recorded) when nothing changed and the client has had a frame.
  // The client's copy is then taken to be `now`.
  VoxelFrame next(const std::vector<Voxel>& now, bool full);
  // The frame did not reach the client: its voxels count as not sent, so the next frame carries
  // them again (removals included).
  void lost(const VoxelFrame& frame);
  bool has_copy() const { return sent_any_; }
  std::size_t held() const { return sent_.size(); }

 private:
  static constexpr std::uint32_t kUnsure = 0xffffffffu;  // the client may or may not hold it
  std::unordered_map<std::uint64_t, std::uint32_t> sent_;
  std::unordered_set<std::uint64_t> maybe_;  // removals that were lost: the client may still show them
  bool sent_any_ = false;
};

}  // namespace mri::gateway
