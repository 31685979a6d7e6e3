#include "tsdf.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <cstring>
#include <istream>
#include <map>
#include <ostream>

namespace mri::mapping {

namespace {
constexpr int kBlock = 8;
constexpr std::int64_t kOffset = 1 << 20;
constexpr char kMagic[8] = {'M', 'R', 'I', 'T', 'S', 'D', 'F', '1'};

// Cube corners and the six tetrahedra around the 0-6 diagonal.
const int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
const int kTets[6][4] = {{0, 5, 1, 6}, {0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6}, {0, 7, 4, 6}, {0, 4, 5, 6}};

std::uint64_t pack_point(const Eigen::Vector3i& g) {
  return (static_cast<std::uint64_t>(g.x() + kOffset) << 42) | (static_cast<std::uint64_t>(g.y() + kOffset) << 21) |
         static_cast<std::uint64_t>(g.z() + kOffset);
}

struct EdgeHash {
  std::size_t operator()(const std::pair<std::uint64_t, std::uint64_t>& e) const {
    return std::hash<std::uint64_t>()(e.first * 0x9E3779B97F4A7C15ull ^ e.second);
  }
};

// Inverse of the matrix whose rows are (P_i - P_0), i = 1..3, for each unit-cube tetrahedron: the
// gradient of the linear interpolant is inverse * (f_i - f_0) / voxel size.
const std::array<Eigen::Matrix3d, 6>& tet_inverses() {
  static const std::array<Eigen::Matrix3d, 6> inv = [] {
    std::array<Eigen::Matrix3d, 6> out;
    for (int t = 0; t < 6; ++t) {
      Eigen::Matrix3d m;
      for (int i = 1; i < 4; ++i)
        for (int a = 0; a < 3; ++a) m(i - 1, a) = kCorner[kTets[t][i]][a] - kCorner[kTets[t][0]][a];
      out[static_cast<std::size_t>(t)] = m.inverse();
    }
    return out;
  }();
  return inv;
}
}  // namespace

std::array<std::uint8_t, 3> source_color(std::uint8_t s) {
  if ((s & 3) == 3) return {110, 210, 120};  // both: green
  if (s & 2) return {80, 170, 255};          // device: blue
  return {225, 225, 225};                    // robot: white
}

Tsdf::Tsdf(TsdfParams params) : params_(params) {}

std::uint64_t Tsdf::block_key(const Eigen::Vector3i& b) { return pack_point(b); }

Eigen::Vector3i Tsdf::block_of(const Eigen::Vector3i& g) {
  auto div = [](int a) { return a >= 0 ? a / kBlock : -((-a + kBlock - 1) / kBlock); };
  return {div(g.x()), div(g.y()), div(g.z())};
}

const Tsdf::Voxel* Tsdf::voxel(const Eigen::Vector3i& g) const {
  const Eigen::Vector3i b = block_of(g);
  auto it = blocks_.find(block_key(b));
  if (it == blocks_.end()) return nullptr;
  const Eigen::Vector3i l = g - b * kBlock;
  return &it->second.voxels[static_cast<std::size_t>((l.z() * kBlock + l.y()) * kBlock + l.x())];
}

Tsdf::Voxel& Tsdf::touch(const Eigen::Vector3i& g) {
  const Eigen::Vector3i b = block_of(g);
  Block& block = blocks_[block_key(b)];
  block.dirty = true;
  const Eigen::Vector3i l = g - b * kBlock;
  // Cells of the blocks below share this voxel when it sits on a low face, edge or corner of its
  // block: every block one step lower along any set of the axes on which it is at 0.
  for (int mask = 1; mask < 8; ++mask) {
    Eigen::Vector3i nb = b;
    bool shares = true;
    for (int a = 0; a < 3; ++a)
      if (mask & (1 << a)) {
        shares = shares && l[a] == 0;
        nb[a] -= 1;
      }
    if (!shares) continue;
    auto it = blocks_.find(block_key(nb));
    if (it != blocks_.end()) it->second.dirty = true;
  }
  return block.voxels[static_cast<std::size_t>((l.z() * kBlock + l.y()) * kBlock + l.x())];
}

void Tsdf::integrate(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3d& origin, std::uint8_t source) {
  const double vs = params_.voxel_m, tau = params_.truncation_m;
  const double step = vs * 0.5;
  for (const auto& pf : points) {
    const Eigen::Vector3d p = pf.cast<double>();
    Eigen::Vector3d dir = p - origin;
    const double dist = dir.norm();
    if (dist < 1e-6) continue;
    dir /= dist;
    Eigen::Vector3i last(INT32_MIN, INT32_MIN, INT32_MIN);
    for (double t = -tau; t <= tau + 1e-9; t += step) {
      if (t > dist) break;  // never behind the sensor
      const Eigen::Vector3d q = p - dir * t;
      const Eigen::Vector3i g((q / vs).array().floor().cast<int>());
      if (g == last) continue;
      last = g;
      const Eigen::Vector3d c = (g.cast<double>() + Eigen::Vector3d::Constant(0.5)) * vs;
      const double sdf = std::clamp((p - c).dot(dir), -tau, tau);
      Voxel& v = touch(g);
      const float w = v.weight;
      v.sdf = static_cast<float>((v.sdf * w + sdf) / (w + 1.0f));
      v.weight = std::min(w + 1.0f, params_.max_weight);
      v.sources |= source;
    }
  }
}

void Tsdf::mesh_block(const Eigen::Vector3i& b, Block& block) {
  BlockMesh m;
  std::unordered_map<std::pair<std::uint64_t, std::uint64_t>, std::uint32_t, EdgeHash> edge_vertex;
  const double vs = params_.voxel_m;
  const auto& inverses = tet_inverses();
  for (int k = 0; k < kBlock; ++k) {
    for (int j = 0; j < kBlock; ++j) {
      for (int i = 0; i < kBlock; ++i) {
        const Eigen::Vector3i base = b * kBlock + Eigen::Vector3i(i, j, k);
        const Voxel* c[8];
        bool valid = true;
        float min_abs = 1e9f;
        bool pos = false, neg = false;
        for (int n = 0; n < 8 && valid; ++n) {
          c[n] = voxel(base + Eigen::Vector3i(kCorner[n][0], kCorner[n][1], kCorner[n][2]));
          if (!c[n] || c[n]->weight <= 0) valid = false;
          else {
            min_abs = std::min(min_abs, std::abs(c[n]->sdf));
            (c[n]->sdf < 0 ? neg : pos) = true;
          }
        }
        // A surface crosses the cell only with both signs and a corner near it (not where two
        // truncation bands meet).
        if (!valid || !pos || !neg || min_abs > vs) continue;
        for (int t = 0; t < 6; ++t) {
          const int* tet = kTets[t];
          float f[4];
          Eigen::Vector3i g[4];
          int inside = 0;
          for (int a = 0; a < 4; ++a) {
            f[a] = c[tet[a]]->sdf;
            g[a] = base + Eigen::Vector3i(kCorner[tet[a]][0], kCorner[tet[a]][1], kCorner[tet[a]][2]);
            if (f[a] < 0) inside |= 1 << a;
          }
          if (inside == 0 || inside == 15) continue;
          const Eigen::Vector3d df(f[1] - f[0], f[2] - f[0], f[3] - f[0]);
          Eigen::Vector3d grad = inverses[static_cast<std::size_t>(t)] * df / vs;
          const double gn = grad.norm();
          if (gn < 1e-12) continue;
          grad /= gn;
          auto vertex = [&](int a, int bb) -> std::uint32_t {
            std::uint64_t ka = pack_point(g[a]), kb = pack_point(g[bb]);
            if (ka > kb) std::swap(ka, kb);
            auto it = edge_vertex.find({ka, kb});
            if (it != edge_vertex.end()) {
              for (int d = 0; d < 3; ++d) m.normals[3 * it->second + static_cast<std::uint32_t>(d)] += static_cast<float>(grad[d]);
              return it->second;
            }
            const double s = f[a] / (f[a] - f[bb]);
            const Eigen::Vector3d pa = (g[a].cast<double>() + Eigen::Vector3d::Constant(0.5)) * vs;
            const Eigen::Vector3d pb = (g[bb].cast<double>() + Eigen::Vector3d::Constant(0.5)) * vs;
            const Eigen::Vector3d p = pa + s * (pb - pa);
            const std::uint32_t idx = static_cast<std::uint32_t>(m.vertices.size() / 3);
            m.vertices.insert(m.vertices.end(), {float(p.x()), float(p.y()), float(p.z())});
            m.normals.insert(m.normals.end(), {float(grad.x()), float(grad.y()), float(grad.z())});
            const auto col = source_color(std::abs(f[a]) <= std::abs(f[bb]) ? c[tet[a]]->sources : c[tet[bb]]->sources);
            m.colors.insert(m.colors.end(), col.begin(), col.end());
            edge_vertex[{ka, kb}] = idx;
            return idx;
          };
          auto emit = [&](std::uint32_t v0, std::uint32_t v1, std::uint32_t v2) {
            const Eigen::Vector3f a(&m.vertices[3 * v0]), bv(&m.vertices[3 * v1]), cv(&m.vertices[3 * v2]);
            const Eigen::Vector3f n = (bv - a).cross(cv - a);
            if (n.squaredNorm() < 1e-20f) return;  // degenerate
            if (n.cast<double>().dot(grad) < 0) std::swap(v1, v2);
            m.triangles.insert(m.triangles.end(), {v0, v1, v2});
          };
          const int count = __builtin_popcount(static_cast<unsigned>(inside));
          if (count == 1 || count == 3) {
            // The lone vertex (inside or outside) against the other three.
            const int lone_mask = count == 1 ? inside : (~inside & 15);
            const int a = __builtin_ctz(static_cast<unsigned>(lone_mask));
            int o[3], n = 0;
            for (int q = 0; q < 4; ++q)
              if (q != a) o[n++] = q;
            emit(vertex(a, o[0]), vertex(a, o[1]), vertex(a, o[2]));
          } else {
            int in[2], out[2], ni = 0, no = 0;
            for (int q = 0; q < 4; ++q) (inside & (1 << q) ? in[ni++] : out[no++]) = q;
            const std::uint32_t e00 = vertex(in[0], out[0]), e01 = vertex(in[0], out[1]);
            const std::uint32_t e11 = vertex(in[1], out[1]), e10 = vertex(in[1], out[0]);
            emit(e00, e01, e11);
            emit(e00, e11, e10);
          }
        }
      }
    }
  }
  for (std::size_t v = 0; v + 2 < m.normals.size(); v += 3) {
    Eigen::Map<Eigen::Vector3f> n(&m.normals[v]);
    const float len = n.norm();
    if (len > 1e-12f) n /= len;
  }
  block.mesh = std::move(m);
  block.dirty = false;
}

std::size_t Tsdf::update_mesh() {
  std::size_t meshed = 0;
  for (auto& [key, block] : blocks_) {
    if (!block.dirty) continue;
    const Eigen::Vector3i b(static_cast<int>(static_cast<std::int64_t>(key >> 42) - kOffset),
                            static_cast<int>(static_cast<std::int64_t>((key >> 21) & 0x1fffff) - kOffset),
                            static_cast<int>(static_cast<std::int64_t>(key & 0x1fffff) - kOffset));
    mesh_block(b, block);
    ++meshed;
  }
  return meshed;
}

MeshData Tsdf::mesh() const {
  MeshData out;
  for (const auto& [key, block] : blocks_) {
    const auto& m = block.mesh;
    const std::uint32_t base = static_cast<std::uint32_t>(out.vertices.size() / 3);
    out.vertices.insert(out.vertices.end(), m.vertices.begin(), m.vertices.end());
    out.normals.insert(out.normals.end(), m.normals.begin(), m.normals.end());
    out.colors.insert(out.colors.end(), m.colors.begin(), m.colors.end());
    for (const auto t : m.triangles) out.triangles.push_back(base + t);
  }
  return out;
}

std::size_t Tsdf::triangle_count() const {
  std::size_t n = 0;
  for (const auto& [k, b] : blocks_) n += b.mesh.triangles.size() / 3;
  return n;
}

bool Tsdf::distance_at(const Eigen::Vector3d& p, float& sdf) const {
  const Eigen::Vector3i g((p / params_.voxel_m).array().floor().cast<int>());
  const Voxel* v = voxel(g);
  if (!v || v->weight <= 0) return false;
  sdf = v->sdf;
  return true;
}

void Tsdf::clear() { blocks_.clear(); }

bool Tsdf::save(std::ostream& out) const {
  out.write(kMagic, sizeof kMagic);
  const std::uint64_t count = blocks_.size();
  out.write(reinterpret_cast<const char*>(&count), sizeof count);
  for (const auto& [key, block] : blocks_) {
    out.write(reinterpret_cast<const char*>(&key), sizeof key);
    for (const auto& v : block.voxels) {
      out.write(reinterpret_cast<const char*>(&v.sdf), sizeof v.sdf);
      out.write(reinterpret_cast<const char*>(&v.weight), sizeof v.weight);
      out.write(reinterpret_cast<const char*>(&v.sources), sizeof v.sources);
    }
  }
  return static_cast<bool>(out);
}

bool Tsdf::load(std::istream& in) {
  char magic[8];
  if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0) return false;
  std::uint64_t count = 0;
  if (!in.read(reinterpret_cast<char*>(&count), sizeof count) || count > (1ull << 26)) return false;
  std::unordered_map<std::uint64_t, Block> blocks;
  for (std::uint64_t i = 0; i < count; ++i) {
    std::uint64_t key;
    if (!in.read(reinterpret_cast<char*>(&key), sizeof key)) return false;
    Block& b = blocks[key];
    for (auto& v : b.voxels) {
      if (!in.read(reinterpret_cast<char*>(&v.sdf), sizeof v.sdf) ||
          !in.read(reinterpret_cast<char*>(&v.weight), sizeof v.weight) ||
          !in.read(reinterpret_cast<char*>(&v.sources), sizeof v.sources))
        return false;
      if (!std::isfinite(v.sdf) || !std::isfinite(v.weight)) return false;
    }
    b.dirty = true;
  }
  blocks_ = std::move(blocks);
  return true;
}

}  // namespace mri::mapping
