// The fused map and its mesh together: one mutex-free unit the service guards, with persistence.
#pragma once

#include <string>

#include "fused_map.hpp"
#include "preprocess.hpp"
#include "tsdf.hpp"

namespace mri::mapping {

struct MapStore {
  FusedMap map;
  Tsdf tsdf;
  bool mesh_enabled = true;

  MapStore(const MapParams& m, const TsdfParams& t, bool mesh) : map(m), tsdf(t), mesh_enabled(mesh) {}

  // A prepared cloud from a source at a sensor origin: into the octree and the TSDF.
  InsertStats insert(const Prepared& cloud, const Eigen::Vector3d& origin_w, SourceBit source);
  void clear();
  // Written to path.tmp, then renamed: a crash never leaves half a map. False on any error.
  bool save(const std::string& path) const;
  // False (and the store unchanged) when the file is missing, foreign or corrupt.
  bool load(const std::string& path);
};

}  // namespace mri::mapping
