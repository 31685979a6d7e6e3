// The fused map and its mesh together: one mutex-free unit the service guards, with persistence.
//
// The map file (little-endian):
//   magic        8 bytes  "MRI-MAP\n"
//   version      uint32   kMapFileVersion
//   resolution   float64  m, the voxel edge the map was made at
//   payload      uint64   bytes that follow the checksum
//   crc32        uint32   CRC-32 (IEEE 802.3) of version, resolution, payload length and payload
//   payload      the fused octree with provenance (FusedMap::save), then the TSDF (Tsdf::save)
// A file that is not a map, of another version or resolution, truncated or damaged is refused with
// the reason, and the store is left as it was.
#pragma once

#include <cstdint>
#include <string>

#include "fused_map.hpp"
#include "preprocess.hpp"
#include "tsdf.hpp"

namespace mri::mapping {

constexpr std::uint32_t kMapFileVersion = 2;

// CRC-32 (IEEE 802.3, reflected, as zlib's crc32) of `n` bytes, continuing from `crc`.
std::uint32_t crc32(const void* data, std::size_t n, std::uint32_t crc = 0);

struct MapFileHeader {
  std::uint32_t version = 0;
  double resolution_m = 0;
  std::uint64_t payload_bytes = 0;
  std::uint32_t crc = 0;
};
// A whole map file around `payload` (what FusedMap::save then Tsdf::save wrote): the header for a
// map at `resolution_m` and the checksum.
std::string map_file(const std::string& payload, double resolution_m);

// Empty when `bytes` begin with a map file's header (of any version); otherwise why not.
std::string read_map_header(const std::string& bytes, MapFileHeader& header);

struct MapStore {
  FusedMap map;
  Tsdf tsdf;
  bool mesh_enabled = true;

  MapStore(const MapParams& m, const TsdfParams& t, bool mesh) : map(m), tsdf(t), mesh_enabled(mesh) {}

  // A prepared cloud from a source at a sensor origin: into the octree and the TSDF.
  InsertStats insert(const Prepared& cloud, const Eigen::Vector3d& origin_w, SourceBit source);
  void clear();
  // The whole file as bytes.
  std::string serialize() const;
  // Written to path.tmp, then renamed: a crash never leaves half a map. False on any error.
  bool save(const std::string& path) const;
  // Empty when loaded; otherwise why not (missing, not a map file, another version or resolution,
  // truncated, damaged), with the store unchanged.
  std::string load(const std::string& path);
  std::string load_bytes(const std::string& bytes);
};

}  // namespace mri::mapping
