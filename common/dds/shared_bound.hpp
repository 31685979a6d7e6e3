// Which pipeline types go by data sharing on one host, and up to what size.
#pragma once

#include <cstdint>
#include <cstring>

namespace mri::dds {

// The largest sample, in serialized bytes, of the types whose samples run to megabytes: clouds, the
// local map, the map's products. They are declared bounded at that size, which lets Fast DDS deliver
// them between the processes of one host by data sharing (the writer serializes once into shared
// memory, each reader deserializes from there; no transport, no 64 KB fragments). A sample above its
// bound is refused by the writer (a counted write error). 0 for every other type (and for types not
// known here): those go as fastddsgen declares them. The bound reserves address space, not memory: a
// writer's data-sharing segment holds history depth + 1 samples of it, and only the pages a sample
// touches are allocated.
inline std::uint32_t shared_bound_bytes(const char* dds_type_name) {
  struct Bound {
    const char* type;
    std::uint32_t bytes;
  };
  static constexpr std::uint32_t MiB = 1u << 20;
  static constexpr Bound bounds[] = {
      {"mri_msgs::msg::dds_::SensorCloud_", 16 * MiB},    // 1280 x 720 points of 16 bytes
      {"mri_msgs::msg::dds_::LocalMap_", 16 * MiB},       // a million cells in the horizon
      {"sensor_msgs::msg::dds_::PointCloud2_", 64 * MiB},  // map/voxels: the whole map
      {"mri_msgs::msg::dds_::Mesh_", 64 * MiB},
      {"visualization_msgs::msg::dds_::Marker_", 64 * MiB},  // the mesh as a triangle list
      {"octomap_msgs::msg::dds_::Octomap_", 64 * MiB},
  };
  for (const Bound& b : bounds)
    if (std::strcmp(b.type, dds_type_name) == 0) return b.bytes;
  return 0;
}

}  // namespace mri::dds
