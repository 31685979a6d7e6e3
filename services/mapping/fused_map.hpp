// One occupancy map from several sources, with provenance: V^W = {V_robot, V_dev}.
//
// An OctoMap holds the occupancy (log-odds, clamped); beside it a hash map keeps, for every voxel ever
// hit, which sources hit it and whether it is occupied now, so extraction of occupied voxels never
// walks the tree.
#pragma once

#include <octomap/OcTree.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

namespace mri::mapping {

enum SourceBit : std::uint8_t { kRobot = 1, kDevice = 2 };

struct SourceParams {
  double prob_hit = 0.7;
  double prob_miss = 0.4;
  bool clear_free_space = true;  // ray-cast from the sensor to clear what it sees through
  // A ray clears a voxel that no sensor has hit only when it passes within this distance of the
  // voxel's centre. A ray proves free only the line it travelled: a voxel it merely clips may hold a
  // surface it grazed (a wall seen edge-on, the corner of a box) that no ray has hit yet, and taking
  // that voxel as observed free hides the surface from the border of unobserved space. A voxel that a
  // sensor hit is cleared by any ray through it (its log-odds decide: a door that opens, a person who
  // walks away). At or above half the voxel's diagonal every voxel a ray passes through is cleared
  // (OctoMap's own rule).
  double clear_core_m = 0.02;
};

struct MapParams {
  double resolution_m = 0.05;
  double clamp_min = 0.12;
  double clamp_max = 0.97;
  double occupancy_threshold = 0.5;
  // The border of unobserved space is kept on a grid of cells of this edge, aligned to multiples of
  // it in W: a whole number of voxels (resolution_m x n).
  double unknown_cell_m = 0.1;
  SourceParams robot, device;
};

struct InsertStats {
  std::size_t hits = 0;        // occupied updates
  std::size_t free_cells = 0;  // free updates
  std::size_t newly_occupied = 0;
  std::size_t newly_free = 0;
};

struct VoxelList {
  std::vector<float> xyz;             // centres in W: x0, y0, z0, ...
  std::vector<std::uint8_t> sources;  // SourceBit mask per voxel
};

// A set of packed voxel keys with open addressing: the free cells of one insertion, deduplicated.
class FlatKeySet {
 public:
  void reset(std::size_t expected);
  void insert(std::uint64_t key);
  const std::vector<std::uint64_t>& keys() const { return keys_; }  // in insertion order

 private:
  static constexpr std::uint64_t kEmpty = ~0ull;  // no packed key has all 64 bits set
  std::vector<std::uint64_t> slots_;
  std::vector<std::uint64_t> keys_;
};

// Flags (one byte) per packed key, in blocks of 8 x 8 x 8 keys. A key packs three unsigned fields
// of field_bits each (x in the lowest bits, then y, then z); a block holds the keys that share all
// but the lowest 3 bits of each field. Memory follows the volume touched, a block (512 B) at a time,
// never in doublings of one table: a dense 8 m x 6 m x 3 m room of 5 cm voxels is 2 250 blocks,
// 1.2 MB. Entries are never removed; a reference from at() stays valid until clear(). Not for
// concurrent use, get() included.
class BlockFlags {
 public:
  explicit BlockFlags(int field_bits);
  void clear();
  std::uint8_t get(std::uint64_t key) const;
  std::uint8_t& at(std::uint64_t key);  // a zero entry when absent
  std::size_t blocks() const { return blocks_.size(); }
  std::size_t memory_bytes() const;

 private:
  static constexpr std::uint32_t kNone = ~0u;
  struct Slot {
    std::uint64_t block;
    std::uint32_t index;  // into blocks_; kNone: empty
  };
  using Block = std::array<std::uint8_t, 512>;
  std::uint64_t block_of(std::uint64_t key) const { return key & ~low_mask_; }
  unsigned offset_of(std::uint64_t key) const {
    return static_cast<unsigned>((key & 7) | (((key >> bits_) & 7) << 3) | (((key >> (2 * bits_)) & 7) << 6));
  }
  std::size_t find(std::uint64_t block) const;  // its slot, or the empty slot where it goes
  int bits_;
  std::uint64_t low_mask_;
  std::vector<Slot> slots_;
  std::vector<std::unique_ptr<Block>> blocks_;
  // The newest block of at() and of get(): neighbouring keys hit it without a lookup. get() keeps its
  // own (mutable), so a const table must not be read from two threads at once.
  std::uint64_t last_block_ = ~0ull;
  Block* last_ = nullptr;
  mutable std::uint64_t last_read_block_ = ~0ull;
  mutable const Block* last_read_ = nullptr;
};

class FusedMap {
 public:
  // The most cells of the unobserved-space grid a loaded map may span (16.8 M: at 0.1 m cells, a
  // 60 m x 60 m x 4.6 m building); a file beyond it is refused.
  static constexpr std::uint64_t kMaxBorderCells = 1ull << 24;

  explicit FusedMap(MapParams params = {});

  // hits_w: endpoints in W; max_range_w: rays that ended at max range (free space only); origin_w:
  // the sensor origin in W. clear_w: where free-space rays end, when not at every hit (a coarser
  // subsample of the hits); empty means every hit.
  InsertStats insert(const std::vector<Eigen::Vector3f>& hits_w, const std::vector<Eigen::Vector3f>& max_range_w,
                     const Eigen::Vector3d& origin_w, SourceBit source,
                     const std::vector<Eigen::Vector3f>& clear_w = {});

  // Occupied voxels whose sources intersect `mask` (kRobot | kDevice: the merged map).
  VoxelList occupied(std::uint8_t mask = kRobot | kDevice) const;
  // Occupied voxels within radius of center.
  VoxelList local(const Eigen::Vector3d& center, double radius_m) const;
  // Unobserved space next to observed free space, on the grid of params().unknown_cell_m: the centres
  // (x0, y0, z0, ...) of the cells within radius of center that hold no observed voxel and have a
  // 6-neighbour in which a sensor has seen free space. A vehicle that starts in observed free space
  // reaches unobserved space only through these cells. A cell seen free once counts as free for good:
  // an obstacle that appears later only adds border cells next to itself, it never removes one. At
  // most max_cells, the nearest to center; truncated is set when some were left out. The border is
  // kept up to date by every update, so the cost is that of the border cells, not of the volume.
  std::vector<float> unknown_border(const Eigen::Vector3d& center, double radius_m, std::size_t max_cells,
                                    bool* truncated = nullptr) const;
  // Takes every unobserved voxel within radius of center whose bottom is at least one voxel above
  // ground_z_m as observed free (the take-off volume, which the operator checks before flight; the
  // ground layer itself and what is under it stay unobserved until a sensor sees them). Returns how
  // many voxels it set.
  std::size_t assume_free(const Eigen::Vector3d& center, double radius_m, double ground_z_m);
  std::size_t occupied_count(std::uint8_t mask = kRobot | kDevice) const;
  bool is_occupied(const Eigen::Vector3d& p) const;
  // Sources that hit the voxel containing p (0 when none).
  std::uint8_t sources_at(const Eigen::Vector3d& p) const;
  // Occupancy of the voxel at p as the tree knows it: -1 unknown, 0 free, 1 occupied.
  int occupancy_at(const Eigen::Vector3d& p) const;

  std::uint64_t revision() const { return revision_; }
  void clear();
  const MapParams& params() const { return params_; }

  // The octree's binary node data (octomap's writeBinaryData, no file header), as
  // octomap_msgs/Octomap carries it with binary = true.
  std::string binary_octree() const;
  bool write_bt(const std::string& path) const;
  bool write_ot(const std::string& path) const;  // full probabilities
  const octomap::OcTree& tree() const { return *tree_; }

  // The whole map with provenance; false on a stream error or a foreign/corrupt file.
  bool save(std::ostream& out) const;
  bool load(std::istream& in);

 private:
  static std::uint64_t pack(const octomap::OcTreeKey& k) {
    return (static_cast<std::uint64_t>(k[0]) << 32) | (static_cast<std::uint64_t>(k[1]) << 16) | k[2];
  }
  static octomap::OcTreeKey unpack(std::uint64_t v) {
    return octomap::OcTreeKey(static_cast<octomap::key_type>(v >> 32), static_cast<octomap::key_type>((v >> 16) & 0xffff),
                              static_cast<octomap::key_type>(v & 0xffff));
  }
  void prepare_tree() const;
  // The cell of the border grid that holds a voxel, packed (21 bits per axis).
  std::uint64_t cell_of(const octomap::OcTreeKey& voxel) const;
  // Marks a cell seen (and seen free): its unobserved neighbours join the border.
  void mark_cell(std::uint64_t cell, std::uint8_t flags);
  void mark_voxel(const octomap::OcTreeKey& voxel, std::uint8_t flags);
  // The cell flags from the whole tree (after a load).
  void rebuild_cells();
  // Drops the listed border cells seen since, once the list has doubled since the last compaction.
  void compact_border();

  MapParams params_;
  std::unique_ptr<octomap::OcTree> tree_;
  mutable bool inner_dirty_ = false;  // lazy updates: inner nodes are recomputed before export
  // Bits 0-1: sources that hit the voxel; bit 7: occupied now.
  std::unordered_map<std::uint64_t, std::uint8_t> voxels_;
  std::uint64_t revision_ = 0;
  FlatKeySet scratch_;  // free keys of one insertion
  // Per voxel: kClampedFree, its log-odds sit at the lower clamp (OctoMap leaves such a leaf as it is
  // on a further miss, so a ray skips it without walking the tree; a hit takes the voxel out again),
  // and kHitOnce, some sensor hit it (every key of voxels_, found without hashing).
  BlockFlags voxel_flags_{16};
  int cell_voxels_ = 2;   // voxels per cell edge
  BlockFlags cells_{21};  // per cell: seen, seen free, on the border list
  std::vector<std::uint64_t> border_;  // cells that became border cells; those seen since are skipped
  std::size_t border_live_ = 0;        // the list's length after the last compaction
  std::uint64_t last_cell_ = ~0ull;    // the cell of the previous mark, with all its flags set
  std::uint8_t last_flags_ = 0;
};

}  // namespace mri::mapping
