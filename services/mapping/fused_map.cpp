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

// Cell flags of the border grid.
constexpr std::uint8_t kSeenCell = 1, kFreeCell = 2, kBorderCell = 4;
// Voxel flags beside the tree.
constexpr std::uint8_t kClampedFree = 1, kHitOnce = 2;
constexpr int kCellBits = 21;
constexpr int kCellOffset = 1 << 20;
constexpr int kKeyOrigin = 32768;  // the voxel key of W's origin in a 16-level octree

// The slot of a packed key in an open-addressing table of mask + 1 slots: murmur3's 64-bit finaliser,
// which spreads the small steps between neighbouring voxel keys over the whole table.
std::size_t slot_hash(std::uint64_t key, std::size_t mask) {
  key ^= key >> 33;
  key *= 0xff51afd7ed558ccdull;
  key ^= key >> 33;
  key *= 0xc4ceb9fe1a85ec53ull;
  key ^= key >> 33;
  return static_cast<std::size_t>(key) & mask;
}

int floor_div(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

std::uint64_t pack_cell(int i, int j, int k) {
  return static_cast<std::uint64_t>(i + kCellOffset) | (static_cast<std::uint64_t>(j + kCellOffset) << kCellBits) |
         (static_cast<std::uint64_t>(k + kCellOffset) << (2 * kCellBits));
}

Eigen::Vector3d cell_centre(std::uint64_t c, double cell) {
  const std::uint64_t mask = (1ull << kCellBits) - 1;
  return Eigen::Vector3d(static_cast<double>(static_cast<int>(c & mask) - kCellOffset) + 0.5,
                         static_cast<double>(static_cast<int>((c >> kCellBits) & mask) - kCellOffset) + 0.5,
                         static_cast<double>(static_cast<int>((c >> (2 * kCellBits)) & mask) - kCellOffset) + 0.5) *
         cell;
}
}  // namespace

// The cells of the border grid (edge `cell` m) that the tree's leaves overlap, counted up to `cap`
// (cap + 1 beyond it).
static std::uint64_t leaf_cells(const octomap::OcTree& tree, double cell, std::uint64_t cap) {
  std::uint64_t total = 0;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const double half = 0.5 * it.getSize();
    const octomap::point3d c = it.getCoordinate();
    const double cc[3] = {c.x(), c.y(), c.z()};
    std::uint64_t n = 1;
    for (int a = 0; a < 3; ++a)
      n *= static_cast<std::uint64_t>(std::floor((cc[a] + half - 1e-6) / cell) - std::floor((cc[a] - half + 1e-6) / cell) + 1);
    total += n;
    if (total > cap) return cap + 1;
  }
  return total;
}

BlockFlags::BlockFlags(int field_bits)
    : bits_(field_bits), low_mask_(7ull | (7ull << field_bits) | (7ull << (2 * field_bits))) {
  clear();
}

void BlockFlags::clear() {
  slots_.assign(64, Slot{0, kNone});
  blocks_.clear();
  last_block_ = last_read_block_ = ~0ull;
  last_ = nullptr;
  last_read_ = nullptr;
}

std::size_t BlockFlags::find(std::uint64_t block) const {
  const std::size_t mask = slots_.size() - 1;
  std::size_t i = slot_hash(block, mask);
  while (slots_[i].index != kNone && slots_[i].block != block) i = (i + 1) & mask;
  return i;
}

std::uint8_t BlockFlags::get(std::uint64_t key) const {
  const std::uint64_t b = block_of(key);
  if (b == last_block_) return (*last_)[offset_of(key)];
  if (b != last_read_block_) {
    const Slot& s = slots_[find(b)];
    if (s.index == kNone) return 0;  // absent blocks are not cached: at() may add them
    last_read_block_ = b;
    last_read_ = blocks_[s.index].get();
  }
  return (*last_read_)[offset_of(key)];
}

std::uint8_t& BlockFlags::at(std::uint64_t key) {
  const std::uint64_t b = block_of(key);
  if (b != last_block_) {
    std::size_t i = find(b);
    if (slots_[i].index == kNone) {
      if ((blocks_.size() + 1) * 2 > slots_.size()) {  // the slot table only: the blocks stay where they are
        std::vector<Slot> old = std::move(slots_);
        slots_.assign(old.size() * 2, Slot{0, kNone});
        for (const Slot& o : old)
          if (o.index != kNone) slots_[find(o.block)] = o;
        i = find(b);
      }
      slots_[i] = Slot{b, static_cast<std::uint32_t>(blocks_.size())};
      blocks_.push_back(std::make_unique<Block>());
      blocks_.back()->fill(0);
    }
    last_block_ = b;
    last_ = blocks_[slots_[i].index].get();
  }
  return (*last_)[offset_of(key)];
}

std::size_t BlockFlags::memory_bytes() const {
  return slots_.capacity() * sizeof(Slot) + blocks_.capacity() * sizeof(blocks_[0]) + blocks_.size() * sizeof(Block);
}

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
  std::size_t i = slot_hash(key, mask);
  while (slots_[i] != kEmpty) {
    if (slots_[i] == key) return;
    i = (i + 1) & mask;
  }
  slots_[i] = key;
  keys_.push_back(key);
}

FusedMap::FusedMap(MapParams params) : params_(params) {
  cell_voxels_ = std::max(1, static_cast<int>(std::lround(params_.unknown_cell_m / params_.resolution_m)));
  params_.unknown_cell_m = cell_voxels_ * params_.resolution_m;
  clear();
}

void FusedMap::clear() {
  tree_ = std::make_unique<octomap::OcTree>(params_.resolution_m);
  tree_->setClampingThresMin(params_.clamp_min);
  tree_->setClampingThresMax(params_.clamp_max);
  tree_->setOccupancyThres(params_.occupancy_threshold);
  voxels_.clear();
  voxel_flags_.clear();
  inner_dirty_ = false;
  rebuild_cells();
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
    // A voxel no sensor has hit is cleared only by a ray that passes near its centre (the ray may have
    // grazed a surface inside a voxel it clips); one that a sensor hit, by any ray through it.
    const double core2 = sp.clear_core_m * sp.clear_core_m;
    const bool every_voxel = sp.clear_core_m >= 0.5 * std::sqrt(3.0) * params_.resolution_m;
    auto cast = [&](const Eigen::Vector3f& end) {
      if (!tree_->computeRayKeys(o, octomap::point3d(end.x(), end.y(), end.z()), ray)) return;
      const Eigen::Vector3d seg = end.cast<double>() - origin;
      const double len2 = seg.squaredNorm();
      for (const auto& k : ray) {
        const std::uint64_t packed = pack(k);
        if (!every_voxel) {
          const octomap::point3d c = tree_->keyToCoord(k);
          const Eigen::Vector3d w = Eigen::Vector3d(c.x(), c.y(), c.z()) - origin;
          const double t = len2 > 0 ? std::clamp(w.dot(seg) / len2, 0.0, 1.0) : 0.0;
          if ((w - t * seg).squaredNorm() > core2 && !(voxel_flags_.get(packed) & kHitOnce)) continue;
        }
        scratch_.insert(packed);
      }
    };
    for (const auto& h : clear.empty() ? hits : clear) cast(h);
    for (const auto& f : far) cast(f);
    const float clamp_lo = tree_->getClampingThresMinLog();
    for (const std::uint64_t k : scratch_.keys()) {
      if (std::binary_search(hit_keys.begin(), hit_keys.end(), k)) continue;
      ++st.free_cells;
      // Clamped free: marked seen free and not occupied when it reached the clamp, and no hit since.
      if (voxel_flags_.get(k) & kClampedFree) continue;
      const octomap::OcTreeKey key = unpack(k);
      octomap::OcTreeNode* n = tree_->updateNode(key, miss_lo, true);
      if (n->getLogOdds() <= clamp_lo) voxel_flags_.at(k) |= kClampedFree;
      const bool free_now = !tree_->isNodeOccupied(n);
      mark_voxel(key, free_now ? kSeenCell | kFreeCell : kSeenCell);
      auto it = voxels_.find(k);
      if (it != voxels_.end() && (it->second & kOccupied) && free_now) {
        it->second &= static_cast<std::uint8_t>(~kOccupied);
        ++st.newly_free;
      }
    }
  }
  for (const std::uint64_t k : hit_keys) {
    voxel_flags_.at(k) = kHitOnce;  // and no longer clamped free
    const octomap::OcTreeKey key = unpack(k);
    octomap::OcTreeNode* n = tree_->updateNode(key, hit_lo, true);
    mark_voxel(key, tree_->isNodeOccupied(n) ? kSeenCell : kSeenCell | kFreeCell);
    ++st.hits;
    std::uint8_t& v = voxels_[k];
    v |= source;
    if (tree_->isNodeOccupied(n) && !(v & kOccupied)) {
      v |= kOccupied;
      ++st.newly_occupied;
    }
  }
  inner_dirty_ = true;
  compact_border();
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

std::vector<float> FusedMap::unknown_border(const Eigen::Vector3d& center, double radius, std::size_t max_cells,
                                            bool* truncated) const {
  if (truncated) *truncated = false;
  std::vector<float> out;
  if (!(radius > 0)) return out;
  struct Found {
    float d2;
    float x, y, z;
  };
  std::vector<Found> found;
  const double cell = params_.unknown_cell_m, r2 = radius * radius;
  for (const std::uint64_t c : border_) {
    const Eigen::Vector3d p = cell_centre(c, cell);
    const double d2 = (p - center).squaredNorm();
    if (d2 > r2 || (cells_.get(c) & kSeenCell)) continue;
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

std::uint64_t FusedMap::cell_of(const octomap::OcTreeKey& voxel) const {
  int idx[3];
  for (int a = 0; a < 3; ++a) idx[a] = floor_div(static_cast<int>(voxel[a]) - kKeyOrigin, cell_voxels_);
  return pack_cell(idx[0], idx[1], idx[2]);
}

void FusedMap::mark_cell(std::uint64_t cell, std::uint8_t flags) {
  if (cell == last_cell_ && (last_flags_ & flags) == flags) return;
  std::uint8_t& entry = cells_.at(cell);
  const std::uint8_t old = entry;
  entry = static_cast<std::uint8_t>(old | flags);
  last_cell_ = cell;
  last_flags_ = static_cast<std::uint8_t>(old | flags);
  if (!(flags & kFreeCell) || (old & kFreeCell)) return;
  // Newly seen free: every unobserved 6-neighbour is now on the border (entries never leave the
  // table, so the flag says it is listed already).
  for (int a = 0; a < 3; ++a)
    for (const int step : {-1, 1}) {
      const std::uint64_t n = step > 0 ? cell + (1ull << (kCellBits * a)) : cell - (1ull << (kCellBits * a));
      std::uint8_t& f = cells_.at(n);
      if (f & (kSeenCell | kBorderCell)) continue;
      f |= kBorderCell;
      border_.push_back(n);
    }
}

void FusedMap::mark_voxel(const octomap::OcTreeKey& voxel, std::uint8_t flags) { mark_cell(cell_of(voxel), flags); }

void FusedMap::compact_border() {
  if (border_.size() < 2 * border_live_ + 4096) return;
  border_.erase(std::remove_if(border_.begin(), border_.end(), [&](std::uint64_t c) { return cells_.get(c) & kSeenCell; }),
                border_.end());
  border_live_ = border_.size();
}

void FusedMap::rebuild_cells() {
  cells_.clear();
  border_.clear();
  border_live_ = 0;
  last_cell_ = ~0ull;
  const double cell = params_.unknown_cell_m;
  for (auto it = tree_->begin_leafs(), end = tree_->end_leafs(); it != end; ++it) {
    const double half = 0.5 * it.getSize();
    const octomap::point3d c = it.getCoordinate();
    const double cc[3] = {c.x(), c.y(), c.z()};
    int from[3], to[3];
    for (int a = 0; a < 3; ++a) {  // the cells the leaf overlaps (shrunk by a hair: faces do not spill over)
      from[a] = static_cast<int>(std::floor((cc[a] - half + 1e-6) / cell));
      to[a] = static_cast<int>(std::floor((cc[a] + half - 1e-6) / cell));
    }
    const std::uint8_t flags = tree_->isNodeOccupied(*it) ? kSeenCell : static_cast<std::uint8_t>(kSeenCell | kFreeCell);
    for (int k = from[2]; k <= to[2]; ++k)
      for (int j = from[1]; j <= to[1]; ++j)
        for (int i = from[0]; i <= to[0]; ++i) mark_cell(pack_cell(i, j, k), flags);
  }
  compact_border();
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
        mark_voxel(key, kSeenCell | kFreeCell);
        ++set;
      }
  compact_border();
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
  // What the stream still holds bounds every count in it: nothing is allocated for data that is not there.
  const std::streampos here = in.tellg();
  in.seekg(0, std::ios::end);
  const std::streamoff left = in.tellg() - here;
  in.seekg(here);
  if (!in || left < 0) return false;
  const auto remaining = static_cast<std::uint64_t>(left);
  char magic[8];
  if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0) return false;
  double res = 0;
  std::uint64_t len = 0;
  if (!in.read(reinterpret_cast<char*>(&res), sizeof res) || std::abs(res - params_.resolution_m) > 1e-9) return false;
  if (!in.read(reinterpret_cast<char*>(&len), sizeof len) || len > remaining) return false;
  std::string data(len, '\0');
  if (!in.read(data.data(), static_cast<std::streamsize>(len))) return false;
  std::istringstream tree_in(data);
  std::unique_ptr<octomap::AbstractOcTree> abstract(octomap::AbstractOcTree::read(tree_in));
  auto* tree = dynamic_cast<octomap::OcTree*>(abstract.get());
  if (!tree) return false;
  std::uint64_t count = 0;
  if (!in.read(reinterpret_cast<char*>(&count), sizeof count) || count > (remaining - len) / 9) return false;
  std::unordered_map<std::uint64_t, std::uint8_t> voxels;
  voxels.reserve(static_cast<std::size_t>(count));
  for (std::uint64_t i = 0; i < count; ++i) {
    std::uint64_t k;
    std::uint8_t v;
    if (!in.read(reinterpret_cast<char*>(&k), sizeof k) || !in.read(reinterpret_cast<char*>(&v), sizeof v)) return false;
    voxels[k] = v;
  }
  // A map file from this service spans a building at most; a leaf the size of a city (a crafted or
  // damaged file) would take the unobserved-space bookkeeping hours and gigabytes.
  if (leaf_cells(*tree, params_.unknown_cell_m, kMaxBorderCells) > kMaxBorderCells) return false;
  abstract.release();
  tree_.reset(tree);
  tree_->setClampingThresMin(params_.clamp_min);
  tree_->setClampingThresMax(params_.clamp_max);
  tree_->setOccupancyThres(params_.occupancy_threshold);
  voxels_ = std::move(voxels);
  voxel_flags_.clear();
  for (const auto& entry : voxels_) voxel_flags_.at(entry.first) = kHitOnce;
  inner_dirty_ = false;
  rebuild_cells();
  ++revision_;
  return true;
}

}  // namespace mri::mapping
