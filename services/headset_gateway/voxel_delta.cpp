#include "voxel_delta.hpp"

#include <cmath>

namespace mri::gateway {

std::uint64_t voxel_key(float x, float y, float z) {
  auto q = [](float c) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::lround(c * 1000.0f)) + (1 << 20)) & 0x1fffff; };
  return (q(x) << 42) | (q(y) << 21) | q(z);
}

void voxel_centre(std::uint64_t key, float& x, float& y, float& z) {
  auto unq = [](std::uint64_t k) { return static_cast<float>(static_cast<std::int64_t>(k & 0x1fffff) - (1 << 20)) / 1000.0f; };
  x = unq(key >> 42);
  y = unq(key >> 21);
  z = unq(key);
}

VoxelFrame VoxelDelta::next(const std::vector<Voxel>& now, bool full) {
  VoxelFrame f;
  std::unordered_map<std::uint64_t, std::uint32_t> copy;
  copy.reserve(now.size());
  for (const auto& v : now) {
    copy[v.key] = v.source;
    if (full) continue;
    auto it = sent_.find(v.key);
    if (it == sent_.end() || it->second != v.source) f.voxels.push_back(v);
  }
  if (full) f.voxels = now;
  f.changed = f.voxels.size();
  if (!full) {
    auto remove = [&](std::uint64_t key) {
      if (copy.count(key)) return;
      Voxel r;
      r.key = key;
      voxel_centre(key, r.x, r.y, r.z);
      f.voxels.push_back(r);
    };
    for (const auto& [key, src] : sent_) remove(key);
    for (const auto key : maybe_)
      if (!sent_.count(key)) remove(key);
    if (f.voxels.empty() && sent_any_) return f;
  }
  sent_ = std::move(copy);
  maybe_.clear();
  sent_any_ = true;
  return f;
}

void VoxelDelta::lost(const VoxelFrame& f) {
  for (std::size_t i = 0; i < f.voxels.size(); ++i) {
    const Voxel& v = f.voxels[i];
    if (i < f.changed) {
      auto it = sent_.find(v.key);
      if (it != sent_.end()) it->second = kUnsure;  // sent again next time
    } else {
      maybe_.insert(v.key);  // removed again next time unless it is back
    }
  }
}

}  // namespace mri::gateway
