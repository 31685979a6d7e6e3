#include "ply.hpp"

#include <cstdint>
#include <fstream>

namespace mri::mapping {

bool write_ply(const std::string& path, const MeshData& m) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return false;
  const std::size_t nv = m.vertices.size() / 3, nf = m.triangles.size() / 3;
  const bool normals = m.normals.size() == m.vertices.size();
  const bool colors = m.colors.size() == nv * 3;
  out << "ply\nformat binary_little_endian 1.0\ncomment MRI map mesh, frame W, metres\n"
      << "element vertex " << nv << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (normals) out << "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out << "element face " << nf << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (std::size_t i = 0; i < nv; ++i) {
    out.write(reinterpret_cast<const char*>(&m.vertices[3 * i]), 12);
    if (normals) out.write(reinterpret_cast<const char*>(&m.normals[3 * i]), 12);
    if (colors) out.write(reinterpret_cast<const char*>(&m.colors[3 * i]), 3);
  }
  for (std::size_t f = 0; f < nf; ++f) {
    const std::uint8_t three = 3;
    out.write(reinterpret_cast<const char*>(&three), 1);
    for (int k = 0; k < 3; ++k) {
      const std::int32_t idx = static_cast<std::int32_t>(m.triangles[3 * f + static_cast<std::size_t>(k)]);
      out.write(reinterpret_cast<const char*>(&idx), 4);
    }
  }
  return static_cast<bool>(out);
}

}  // namespace mri::mapping
