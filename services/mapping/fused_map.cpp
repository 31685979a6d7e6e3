#include "fused_map.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>

namespace mri::mapping {

namespace {
constexpr std::uint8_t kOccupied = 0x80;
constexpr char kMagic[8] = {'M', 'R', 'I', 'M', 'A', 'P', '0', '1'};

float logodds(double p) { return static_cast<float>(std::log(p / (1.0 - p))); }
}  // namespace

void FlatKeySet::reset(std::size_t expected) {
  std::size_t cap = 1024;
  while (cap < expected * 2) cap <<= 1;
  if (slots_.size() != cap) slots_.assign(cap, kEmpty);
  else std::fill(slots_.begin(), slots_.end(), kEmpty);
  keys_.clear();
}

void FlatKeySet::insert(std::uint64_t key) {
  if ((keys_.size() + 1) * 2 > slots_.size()) {
    std::vector<std::uint64_t> old = std::move(keys_);
    reset(old.size() * 2);
    for (const auto k : old) insert(k);
  }
  const std::size_t mask = slots_.size() - 1;
  std::size_t i = static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 20) & mask;
  while (slots_[i] != kEmpty) {
    if (slots_[i] == key) return;
    i = (i + 1) & mask;
  }
  slots_[i] = key;
  keys_.push_back(key);
}

FusedMap::FusedMap(MapParams params) : params_(params) { clear(); }

void FusedMap::clear() {
  tree_ = std::make_unique<octomap::OcTree>(params_.resolution_m);
  tree_->setClampingThresMin(params_.clamp_min);
  tree_->setClampingThresMax(params_.clamp_max);
  tree_->setOccupancyThres(params_.occupancy_threshold);
  voxels_.clear();
  inner_dirty_ = false;
  ++revision_;
}

InsertStats FusedMap::insert(const std::vector<Eigen::Vector3f>& hits, const std::vector<Eigen::Vector3f>& far,
                             const Eigen::Vector3d& origin, SourceBit source, const std::vector<Eigen::Vector3f>& clear) {
  InsertStats st;
  const SourceParams& sp = source == kRobot ? params_.robot : params_.device;
  const float hit_lo = logodds(sp.prob_hit), miss_lo = logodds(sp.prob_miss);
  const octomap::point3d o(static_cast<float>(origin.x()), static_cast<float>(origin.y()), static_cast<float>(origin.z()));

  // Endpoint keys first: a ray never clears a voxel that this same cloud hits.
  std::vector<std::uint64_t> hit_keys;
  hit_keys.reserve(hits.size());
  octomap::OcTreeKey key;
  for (const auto& h : hits)
    if (tree_->coordToKeyChecked(octomap::point3d(h.x(), h.y(), h.z()), key)) hit_keys.push_back(pack(key));
  std::sort(hit_keys.begin(), hit_keys.end());
  hit_keys.erase(std::unique(hit_keys.begin(), hit_keys.end()), hit_keys.end());

  if (sp.clear_free_space) {
    scratch_.reset((hits.size() + far.size()) * 16);
    octomap::KeyRay ray;
    auto cast = [&](const Eigen::Vector3f& end) {
      if (!tree_->computeRayKeys(o, octomap::point3d(end.x(), end.y(), end.z()), ray)) return;
      for (const auto& k : ray) scratch_.insert(pack(k));
    };
    for (const auto& h : clear.empty() ? hits : clear) cast(h);
    for (const auto& f : far) cast(f);
    for (const std::uint64_t k : scratch_.keys()) {
      if (std::binary_search(hit_keys.begin(), hit_keys.end(), k)) continue;
      octomap::OcTreeNode* n = tree_->updateNode(unpack(k), miss_lo, true);
      ++st.free_cells;
      auto it = voxels_.find(k);
      if (it != voxels_.end() && (it->second & kOccupied) && !tree_->isNodeOccupied(n)) {
        it->second &= static_cast<std::uint8_t>(~kOccupied);
        ++st.newly_free;
      }
    }
  }
  for (const std::uint64_t k : hit_keys) {
    octomap::OcTreeNode* n = tree_->updateNode(unpack(k), hit_lo, true);
    ++st.hits;
    std::uint8_t& v = voxels_[k];
    v |= source;
    if (tree_->isNodeOccupied(n) && !(v & kOccupied)) {
      v |= kOccupied;
      ++st.newly_occupied;
    }
  }
  inner_dirty_ = true;
  if (st.newly_occupied || st.newly_free || st.hits) ++revision_;
  return st;
}

VoxelList FusedMap::occupied(std::uint8_t mask) const {
  VoxelList out;
  for (const auto& [k, v] : voxels_) {
    if (!(v & kOccupied) || !(v & mask)) continue;
    const octomap::point3d c = tree_->keyToCoord(unpack(k));
    out.xyz.insert(out.xyz.end(), {c.x(), c.y(), c.z()});
    out.sources.push_back(v & (kRobot | kDevice));
  }
  return out;
}

VoxelList FusedMap::local(const Eigen::Vector3d& center, double radius) const {
  VoxelList out;
  const double r2 = radius * radius;
  for (const auto& [k, v] : voxels_) {
    if (!(v & kOccupied)) continue;
    const octomap::point3d c = tree_->keyToCoord(unpack(k));
    const double dx = c.x() - center.x(), dy = c.y() - center.y(), dz = c.z() - center.z();
    if (dx * dx + dy * dy + dz * dz > r2) continue;
    out.xyz.insert(out.xyz.end(), {c.x(), c.y(), c.z()});
    out.sources.push_back(v & (kRobot | kDevice));
  }
  return out;
}

std::vector<float> FusedMap::unknown_border(const Eigen::Vector3d& center, double radius, double cell,
                                            std::size_t max_cells, bool* truncated) const {
  if (truncated) *truncated = false;
  std::vector<float> out;
  if (!(radius > 0) || !(cell > 0)) return out;
  // The grid: cells [origin + i cell, origin + (i + 1) cell), covering the sphere's bounding box.
  Eigen::Vector3d origin;
  int n[3];
  for (int a = 0; a < 3; ++a) {
    origin[a] = std::floor((center[a] - radius) / cell) * cell;
    n[a] = static_cast<int>(std::ceil((center[a] + radius - origin[a]) / cell));
  }
  const std::size_t total = static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(n[1]) * static_cast<std::size_t>(n[2]);
  if (total == 0 || total > 64u * 1024u * 1024u) return out;
  constexpr std::uint8_t kSeen = 1, kFree = 2;
  std::vector<std::uint8_t> grid(total, 0);
  auto index = [&](int i, int j, int k) {
    return (static_cast<std::size_t>(k) * static_cast<std::size_t>(n[1]) + static_cast<std::size_t>(j)) * static_cast<std::size_t>(n[0]) +
           static_cast<std::size_t>(i);
  };
  const octomap::point3d lo(static_cast<float>(origin.x()), static_cast<float>(origin.y()), static_cast<float>(origin.z()));
  const octomap::point3d hi(static_cast<float>(origin.x() + n[0] * cell), static_cast<float>(origin.y() + n[1] * cell),
                            static_cast<float>(origin.z() + n[2] * cell));
  // Walk the tree no deeper than the cells when a cell is an octree node (cell = resolution x 2^k): a
  // node at that depth is one cell, seen when it exists and free when a child of it is free.
  unsigned depth = tree_->getTreeDepth();
  for (double size = tree_->getResolution(); depth > 1 && size * 2 <= cell * (1 + 1e-9); size *= 2) --depth;
  const bool coarse = std::abs(tree_->getNodeSize(depth) - cell) < 1e-9 * cell;
  if (!coarse) depth = tree_->getTreeDepth();
  for (auto it = tree_->begin_leafs_bbx(lo, hi, depth), end = tree_->end_leafs_bbx(); it != end; ++it) {
    const double half = 0.5 * it.getSize();
    const octomap::point3d c = it.getCoordinate();
    std::uint8_t mark;
    if (tree_->nodeHasChildren(&*it)) {
      mark = kSeen;
      for (unsigned ch = 0; ch < 8; ++ch)
        if (tree_->nodeChildExists(&*it, ch) && !tree_->isNodeOccupied(tree_->getNodeChild(&*it, ch))) {
          mark |= kFree;
          break;
        }
    } else {
      mark = tree_->isNodeOccupied(*it) ? kSeen : static_cast<std::uint8_t>(kSeen | kFree);
    }
    int from[3], to[3];
    const double cc[3] = {c.x(), c.y(), c.z()};
    for (int a = 0; a < 3; ++a) {
      // Cells the node overlaps (shrunk by a hair so a node on a cell face does not spill over).
      from[a] = std::max(0, static_cast<int>(std::floor((cc[a] - half + 1e-6 - origin[a]) / cell)));
      to[a] = std::min(n[a] - 1, static_cast<int>(std::floor((cc[a] + half - 1e-6 - origin[a]) / cell)));
    }
    for (int k = from[2]; k <= to[2]; ++k)
      for (int j = from[1]; j <= to[1]; ++j)
        for (int i = from[0]; i <= to[0]; ++i) grid[index(i, j, k)] |= mark;
  }
  struct Found {
    float d2;
    float x, y, z;
  };
  std::vector<Found> found;
  const double r2 = radius * radius;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        if (grid[index(i, j, k)] & kSeen) continue;
        const bool border = (i > 0 && (grid[index(i - 1, j, k)] & kFree)) || (i + 1 < n[0] && (grid[index(i + 1, j, k)] & kFree)) ||
                            (j > 0 && (grid[index(i, j - 1, k)] & kFree)) || (j + 1 < n[1] && (grid[index(i, j + 1, k)] & kFree)) ||
                            (k > 0 && (grid[index(i, j, k - 1)] & kFree)) || (k + 1 < n[2] && (grid[index(i, j, k + 1)] & kFree));
        if (!border) continue;
        const Eigen::Vector3d p = origin + Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5) * cell;
        const double d2 = (p - center).squaredNorm();
        if (d2 > r2) continue;
        found.push_back({static_cast<float>(d2), static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
      }
  if (found.size() > max_cells) {
    std::nth_element(found.begin(), found.begin() + static_cast<std::ptrdiff_t>(max_cells), found.end(),
                     [](const Found& a, const Found& b) { return a.d2 < b.d2; });
    found.resize(max_cells);
    if (truncated) *truncated = true;
  }
  out.reserve(found.size() * 3);
  for (const Found& f : found) out.insert(out.end(), {f.x, f.y, f.z});
  return out;
}

std::size_t FusedMap::assume_free(const Eigen::Vector3d& center, double radius, double ground_z) {
  if (!(radius > 0)) return 0;
  const float miss_lo = logodds(params_.robot.prob_miss);
  const double res = params_.resolution_m;
  const int steps = static_cast<int>(std::ceil(radius / res));
  std::size_t set = 0;
  octomap::OcTreeKey c;
  if (!tree_->coordToKeyChecked(octomap::point3d(static_cast<float>(center.x()), static_cast<float>(center.y()),
                                                 static_cast<float>(center.z())),
                                c))
    return 0;
  for (int k = -steps; k <= steps; ++k)
    for (int j = -steps; j <= steps; ++j)
      for (int i = -steps; i <= steps; ++i) {
        const int kx = c[0] + i, ky = c[1] + j, kz = c[2] + k;
        if (kx < 0 || ky < 0 || kz < 0 || kx > 65535 || ky > 65535 || kz > 65535) continue;
        // The voxel's centre within the radius of the (voxel-snapped) centre, its bottom a voxel or more
        // above the ground.
        if (Eigen::Vector3d(i * res, j * res, k * res).norm() > radius) continue;
        if (tree_->keyToCoord(static_cast<octomap::key_type>(kz)) - 0.5 * res < ground_z + res - 1e-9) continue;
        const octomap::OcTreeKey key(static_cast<octomap::key_type>(kx), static_cast<octomap::key_type>(ky),
                                     static_cast<octomap::key_type>(kz));
        if (tree_->search(key)) continue;  // observed: left as it is
        tree_->updateNode(key, miss_lo, true);
        ++set;
      }
  if (set) {
    inner_dirty_ = true;
    ++revision_;
  }
  return set;
}

std::size_t FusedMap::occupied_count(std::uint8_t mask) const {
  std::size_t n = 0;
  for (const auto& [k, v] : voxels_)
    if ((v & kOccupied) && (v & mask)) ++n;
  return n;
}

bool FusedMap::is_occupied(const Eigen::Vector3d& p) const {
  octomap::OcTreeKey key;
  if (!tree_->coordToKeyChecked(octomap::point3d(float(p.x()), float(p.y()), float(p.z())), key)) return false;
  auto it = voxels_.find(pack(key));
  return it != voxels_.end() && (it->second & kOccupied);
}

std::uint8_t FusedMap::sources_at(const Eigen::Vector3d& p) const {
  octomap::OcTreeKey key;
  if (!tree_->coordToKeyChecked(octomap::point3d(float(p.x()), float(p.y()), float(p.z())), key)) return 0;
  auto it = voxels_.find(pack(key));
  return it == voxels_.end() ? 0 : static_cast<std::uint8_t>(it->second & (kRobot | kDevice));
}

int FusedMap::occupancy_at(const Eigen::Vector3d& p) const {
  const octomap::OcTreeNode* n = tree_->search(p.x(), p.y(), p.z());
  if (!n) return -1;
  return tree_->isNodeOccupied(n) ? 1 : 0;
}

void FusedMap::prepare_tree() const {
  if (!inner_dirty_) return;
  tree_->updateInnerOccupancy();
  inner_dirty_ = false;
}

std::string FusedMap::binary_octree() const {
  prepare_tree();
  std::ostringstream out;
  tree_->writeBinaryData(out);  // the node data alone, as octomap_msgs carries it
  return out.str();
}

bool FusedMap::write_bt(const std::string& path) const {
  prepare_tree();
  return tree_->writeBinaryConst(path);
}

bool FusedMap::write_ot(const std::string& path) const {
  prepare_tree();
  return tree_->write(path);
}

bool FusedMap::save(std::ostream& out) const {
  prepare_tree();
  out.write(kMagic, sizeof kMagic);
  const double res = params_.resolution_m;
  out.write(reinterpret_cast<const char*>(&res), sizeof res);
  std::ostringstream full;  // full log-odds (.ot), not the lossy binary (.bt)
  tree_->write(full);
  const std::string data = full.str();
  const std::uint64_t len = data.size();
  out.write(reinterpret_cast<const char*>(&len), sizeof len);
  out.write(data.data(), static_cast<std::streamsize>(len));
  const std::uint64_t count = voxels_.size();
  out.write(reinterpret_cast<const char*>(&count), sizeof count);
  for (const auto& [k, v] : voxels_) {
    out.write(reinterpret_cast<const char*>(&k), sizeof k);
    out.write(reinterpret_cast<const char*>(&v), sizeof v);
  }
  return static_cast<bool>(out);
}

bool FusedMap::load(std::istream& in) {
  char magic[8];
  if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0) return false;
  double res = 0;
  std::uint64_t len = 0;
  if (!in.read(reinterpret_cast<char*>(&res), sizeof res) || std::abs(res - params_.resolution_m) > 1e-9) return false;
  if (!in.read(reinterpret_cast<char*>(&len), sizeof len) || len > (1ull << 34)) return false;
  std::string data(len, '\0');
  if (!in.read(data.data(), static_cast<std::streamsize>(len))) return false;
  std::istringstream tree_in(data);
  std::unique_ptr<octomap::AbstractOcTree> abstract(octomap::AbstractOcTree::read(tree_in));
  auto* tree = dynamic_cast<octomap::OcTree*>(abstract.get());
  if (!tree) return false;
  std::uint64_t count = 0;
  if (!in.read(reinterpret_cast<char*>(&count), sizeof count) || count > (1ull << 32)) return false;
  std::unordered_map<std::uint64_t, std::uint8_t> voxels;
  voxels.reserve(static_cast<std::size_t>(count));
  for (std::uint64_t i = 0; i < count; ++i) {
    std::uint64_t k;
    std::uint8_t v;
    if (!in.read(reinterpret_cast<char*>(&k), sizeof k) || !in.read(reinterpret_cast<char*>(&v), sizeof v)) return false;
    voxels[k] = v;
  }
  abstract.release();
  tree_.reset(tree);
  tree_->setClampingThresMin(params_.clamp_min);
  tree_->setClampingThresMax(params_.clamp_max);
  tree_->setOccupancyThres(params_.occupancy_threshold);
  voxels_ = std::move(voxels);
  inner_dirty_ = false;
  ++revision_;
  return true;
}

}  // namespace mri::mapping
