// Binary little-endian PLY of a coloured mesh (opens in MeshLab, CloudCompare, Blender).
#pragma once

#include <string>

#include "tsdf.hpp"

namespace mri::mapping {

bool write_ply(const std::string& path, const MeshData& mesh);

}  // namespace mri::mapping
