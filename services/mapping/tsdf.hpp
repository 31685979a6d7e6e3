// A truncated signed distance field of the observed surfaces, meshed incrementally.
//
// Voxels live in blocks of 8^3. Each point of a cloud updates the voxels along its ray within the
// truncation band (weighted mean of the signed distance to the surface, positive in front). Only the
// blocks a cloud touched (and the neighbours that share their cells) are meshed again, by marching
// tetrahedra (each cell split into six tetrahedra: no case tables, no ambiguous cases, a watertight
// surface), with vertices shared along cell edges and oriented along the field's gradient, toward
// free space. Vertices are coloured by who observed them.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <iosfwd>
#include <unordered_map>
#include <vector>

namespace mri::mapping {

struct TsdfParams {
  double voxel_m = 0.05;
  double truncation_m = 0.15;
  float max_weight = 64;
};

struct MeshData {
  std::vector<float> vertices;        // x, y, z in W
  std::vector<float> normals;         // unit, per vertex
  std::vector<std::uint8_t> colors;   // r, g, b per vertex
  std::vector<std::uint32_t> triangles;
};

// Vertex colour of each provenance: robot only, device only, both.
std::array<std::uint8_t, 3> source_color(std::uint8_t sources);

class Tsdf {
 public:
  explicit Tsdf(TsdfParams params = {});

  void integrate(const std::vector<Eigen::Vector3f>& points_w, const Eigen::Vector3d& origin_w, std::uint8_t source);
  // Meshes again the blocks changed since the last call; returns how many were meshed.
  std::size_t update_mesh();
  MeshData mesh() const;
  std::size_t block_count() const { return blocks_.size(); }
  std::size_t triangle_count() const;
  // Signed distance at p (interpolation-free: its voxel), false when unobserved.
  bool distance_at(const Eigen::Vector3d& p, float& sdf) const;
  void clear();
  const TsdfParams& params() const { return params_; }
  bool save(std::ostream& out) const;
  bool load(std::istream& in);

 private:
  struct Voxel {
    float sdf = 0;
    float weight = 0;
    std::uint8_t sources = 0;
  };
  struct BlockMesh {
    std::vector<float> vertices, normals;
    std::vector<std::uint8_t> colors;
    std::vector<std::uint32_t> triangles;
  };
  struct Block {
    std::array<Voxel, 512> voxels{};
    bool dirty = true;
    BlockMesh mesh;
  };
  static std::uint64_t block_key(const Eigen::Vector3i& b);
  static Eigen::Vector3i block_of(const Eigen::Vector3i& g);
  const Voxel* voxel(const Eigen::Vector3i& g) const;
  Voxel& touch(const Eigen::Vector3i& g);
  void mesh_block(const Eigen::Vector3i& b, Block& block);

  TsdfParams params_;
  std::unordered_map<std::uint64_t, Block> blocks_;
};

}  // namespace mri::mapping
