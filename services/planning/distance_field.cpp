#include "distance_field.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <queue>
#include <unordered_map>

namespace mri::planning {

namespace {
constexpr float kInf = 1e20f;
// The 26 neighbours: the planner's edge check samples a segment every quarter voxel, so consecutive
// samples lie in cells that share a face, an edge or a corner. A flood over the same free cells with
// these steps therefore reaches every cell a valid path reaches: it never refuses what the planner
// would accept (6 neighbours refused a 0.68 m gap at 20 and 45 degrees to the grid).
const std::array<std::array<int, 3>, 26> kSteps = [] {
  std::array<std::array<int, 3>, 26> s{};
  int n = 0;
  for (int z = -1; z <= 1; ++z)
    for (int y = -1; y <= 1; ++y)
      for (int x = -1; x <= 1; ++x)
        if (x || y || z) s[static_cast<std::size_t>(n++)] = {x, y, z};
  return s;
}();
// Their lengths in cells: 1, sqrt 2, sqrt 3.
const std::array<float, 26> kStepLength = [] {
  std::array<float, 26> l{};
  for (std::size_t i = 0; i < 26; ++i)
    l[i] = std::sqrt(static_cast<float>(kSteps[i][0] * kSteps[i][0] + kSteps[i][1] * kSteps[i][1] + kSteps[i][2] * kSteps[i][2]));
  return l;
}();

// 1-D squared distance transform of f (Felzenszwalb & Huttenlocher): d[q] = min_p (q - p)^2 + f[p].
void edt_1d(const float* f, float* d, int n, std::vector<int>& v, std::vector<float>& z) {
  v.resize(static_cast<std::size_t>(n));
  z.resize(static_cast<std::size_t>(n) + 1);
  auto meet = [&](int q, int p) {
    return ((f[q] + float(q) * float(q)) - (f[p] + float(p) * float(p))) / (2.0f * float(q - p));
  };
  std::size_t k = 0;
  v[0] = 0;
  z[0] = -kInf;
  z[1] = kInf;
  for (int q = 1; q < n; ++q) {
    float s = meet(q, v[k]);
    while (s <= z[k]) {  // z[0] = -kInf ends the loop: s is always finite
      --k;
      s = meet(q, v[k]);
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kInf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < float(q)) ++k;
    const int p = v[k];
    d[q] = float(q - p) * float(q - p) + f[p];
  }
}
}  // namespace

void DistanceField::build(const std::vector<float>& xyz, double res, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  res_ = res;
  // Align the grid with the map's voxels (their boundaries are multiples of the resolution).
  origin_ = (lo / res).array().floor().matrix() * res;
  const Eigen::Vector3d top = (hi / res).array().ceil().matrix() * res;
  dims_ = ((top - origin_) / res).array().round().cast<int>().max(1);
  const std::size_t n = static_cast<std::size_t>(dims_.prod());
  dist2_.assign(n, kInf);
  occ_.assign(n, 0);
  any_obstacle_ = false;
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
    Eigen::Vector3i c;
    if (!cell_of(Eigen::Vector3d(xyz[i], xyz[i + 1], xyz[i + 2]), c)) continue;
    dist2_[index(c)] = 0;
    occ_[index(c)] = 1;
    any_obstacle_ = true;
  }
  if (!any_obstacle_) return;
  std::vector<float> f, d;
  std::vector<int> v;
  std::vector<float> z;
  const int nx = dims_.x(), ny = dims_.y(), nz = dims_.z();
  auto pass = [&](int len, auto at) {
    f.resize(static_cast<std::size_t>(len));
    d.resize(static_cast<std::size_t>(len));
    for (int i = 0; i < len; ++i) f[static_cast<std::size_t>(i)] = dist2_[at(i)];
    edt_1d(f.data(), d.data(), len, v, z);
    for (int i = 0; i < len; ++i) dist2_[at(i)] = d[static_cast<std::size_t>(i)];
  };
  for (int zz = 0; zz < nz; ++zz)
    for (int yy = 0; yy < ny; ++yy) pass(nx, [&](int i) { return index({i, yy, zz}); });
  for (int zz = 0; zz < nz; ++zz)
    for (int xx = 0; xx < nx; ++xx) pass(ny, [&](int i) { return index({xx, i, zz}); });
  for (int yy = 0; yy < ny; ++yy)
    for (int xx = 0; xx < nx; ++xx) pass(nz, [&](int i) { return index({xx, yy, i}); });
}

bool DistanceField::cell_of(const Eigen::Vector3d& p, Eigen::Vector3i& c) const {
  const Eigen::Vector3d q = (p - origin_) / res_;
  for (int a = 0; a < 3; ++a) {
    if (!(q[a] >= 0) || q[a] >= dims_[a]) return false;
    c[a] = static_cast<int>(q[a]);
  }
  return true;
}

namespace {
// Half the diagonal of a cell, in cells: the farthest a point of a cell lies from its centre, and the
// radius of the sphere around a voxel's cube.
const double kHalfDiag = 0.5 * std::sqrt(3.0);
}  // namespace

double DistanceField::cube_distance(const Eigen::Vector3d& p, const Eigen::Vector3i& v) const {
  const Eigen::Vector3d d = ((p - centre(v)).cwiseAbs().array() - 0.5 * res_).max(0.0).matrix();
  return d.norm();
}

double DistanceField::nearest_cube(const Eigen::Vector3d& p, const Eigen::Vector3i& c, double within_m, double stop_below_m) const {
  // Every voxel whose cube lies within `within_m` of p has its centre within within_m + half a
  // diagonal of p: scan that box.
  const int r = static_cast<int>(std::ceil((within_m + kHalfDiag * res_) / res_)) + 1;
  const Eigen::Vector3i lo = (c.array() - r).max(0).matrix(), hi = (c.array() + r).min(dims_.array() - 1).matrix();
  double best = within_m;
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y) {
      const std::uint8_t* row = &occ_[index({0, y, z})];
      for (int x = lo.x(); x <= hi.x(); ++x) {
        if (!row[x]) continue;
        best = std::min(best, cube_distance(p, {x, y, z}));
        if (best < stop_below_m) return best;
      }
    }
  return best;
}

double DistanceField::clearance(const Eigen::Vector3d& p) const {
  Eigen::Vector3i c;
  if (!any_obstacle_ || !cell_of(p, c)) return far_m;
  const float d2 = dist2_[index(c)];
  if (d2 >= kInf) return far_m;
  const double dc = std::sqrt(static_cast<double>(d2)) * res_, dp = (p - centre(c)).norm();
  const double lower = dc - dp - kHalfDiag * res_;  // every cube is at least this far
  if (lower >= exact_within_m) return lower;
  // The cube of the voxel nearest to p's cell centre is at most this far: the exact distance is the
  // least over the cubes up to it.
  const double upper = std::max(0.0, dc + dp - 0.5 * res_);
  return nearest_cube(p, c, upper, -1.0);
}

bool DistanceField::clear(const Eigen::Vector3d& p, double need_m) const {
  Eigen::Vector3i c;
  if (!any_obstacle_ || !cell_of(p, c)) return true;
  const float d2 = dist2_[index(c)];
  if (d2 >= kInf) return true;
  const double dc = std::sqrt(static_cast<double>(d2)) * res_, dp = (p - centre(c)).norm();
  if (dc - dp - kHalfDiag * res_ >= need_m) return true;  // no cube can be nearer
  if (dc + dp - 0.5 * res_ < need_m) return false;        // the cell's nearest voxel's cube is nearer
  return nearest_cube(p, c, need_m, need_m) >= need_m;
}

bool DistanceField::occupied(const Eigen::Vector3d& p) const {
  Eigen::Vector3i c;
  return cell_of(p, c) && occ_[index(c)];
}

float DistanceField::free_cell_d2(double need) const {
  // free_cell's test as a bound on the squared centre distance in cells (no root per cell).
  const double need_cells = need / res_ - (kHalfDiag - 0.5);
  return need_cells <= 0 ? -1.0f : static_cast<float>(need_cells * need_cells);
}

bool DistanceField::free_cell(const Eigen::Vector3i& c, double need) const {
  // Some point of the cell may be clear: the nearest voxel's cube is no nearer to any point of the
  // cell than its centre distance less half a voxel, plus half the cell's diagonal.
  const float d2 = dist2_[index(c)];
  return !any_obstacle_ || d2 >= kInf || d2 >= free_cell_d2(need);
}

std::vector<std::int32_t> DistanceField::flood(const Eigen::Vector3i& a, double need,
                                                const std::function<bool(const Eigen::Vector3d&)>& allowed,
                                                const std::function<bool(const Eigen::Vector3i&)>& visit) const {
  // free_cell's test on the squared centre distance (free_cell_d2). Each cell is judged
  // once: a refused one is marked so (kRefused) and not asked again from its other neighbours.
  constexpr std::int32_t kUnseen = -1, kRefused = -2;
  const float free_d2 = free_cell_d2(need);
  auto is_free = [&](std::size_t i) { return !any_obstacle_ || dist2_[i] >= kInf || dist2_[i] >= free_d2; };
  const int nx = dims_.x(), ny = dims_.y(), nz = dims_.z();
  const std::ptrdiff_t sy = nx, sz = static_cast<std::ptrdiff_t>(nx) * ny;
  std::vector<std::int32_t> steps(dist2_.size(), kUnseen);
  std::vector<std::uint32_t> queue;  // cell indices, breadth first
  queue.reserve(4096);
  queue.push_back(static_cast<std::uint32_t>(index(a)));
  steps[index(a)] = 0;
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const std::size_t ci = queue[head];
    const Eigen::Vector3i c = cell_at(ci);
    const int cx = c.x(), cy = c.y(), cz = c.z();
    if (visit && visit(c)) break;
    const std::int32_t next = steps[ci] + 1;
    for (const auto& s : kSteps) {
      const int x = cx + s[0], y = cy + s[1], z = cz + s[2];
      if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) continue;
      const std::size_t i = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(ci) + s[0] + s[1] * sy + s[2] * sz);
      if (steps[i] != kUnseen) continue;
      if (!is_free(i) || (allowed && !allowed(centre({x, y, z})))) {
        steps[i] = kRefused;
        continue;
      }
      steps[i] = next;
      queue.push_back(static_cast<std::uint32_t>(i));
    }
  }
  for (auto& s : steps)
    if (s == kRefused) s = kUnseen;
  return steps;
}

std::vector<std::int32_t> DistanceField::steps_from(const Eigen::Vector3d& to, double need,
                                                    const std::function<bool(const Eigen::Vector3d&)>& allowed) const {
  Eigen::Vector3i b;
  if (!cell_of(to, b) || !free_cell(b, need)) return {};
  return flood(b, need, allowed, nullptr);
}

std::int32_t DistanceField::steps_at(const std::vector<std::int32_t>& steps, const Eigen::Vector3d& p) const {
  Eigen::Vector3i c;
  if (steps.size() != dist2_.size() || !cell_of(p, c)) return -1;
  return steps[index(c)];
}

bool DistanceField::connected(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double need,
                              const std::function<bool(const Eigen::Vector3d&)>& allowed) const {
  Eigen::Vector3i a, b;
  if (!cell_of(from, a) || !cell_of(to, b)) return true;  // outside the field: cannot prove otherwise
  if (!free_cell(a, need) || !free_cell(b, need)) return false;
  return !chain(a, b, need, allowed, nullptr).empty();
}

std::vector<Eigen::Vector3d> DistanceField::chain(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double need,
                                                  const std::function<bool(const Eigen::Vector3d&)>& allowed,
                                                  double prefer_m) const {
  Eigen::Vector3i a, b;
  if (!cell_of(from, a) || !cell_of(to, b) || !free_cell(a, need) || !free_cell(b, need)) return {};
  std::vector<Eigen::Vector3d> out;
  chain(a, b, need, allowed, &out, prefer_m);
  return out;
}

std::vector<std::uint32_t> DistanceField::chain(const Eigen::Vector3i& a, const Eigen::Vector3i& b, double need,
                                                const std::function<bool(const Eigen::Vector3d&)>& allowed,
                                                std::vector<Eigen::Vector3d>* centres, double prefer_m) const {
  // Over the same free, allowed cells as the flood (26 neighbours). Without a preference: best first
  // toward b, which enters every cell the flood enters unless it reaches b before, so it answers as
  // the flood does, and on open ground and through one gap it reaches b after a small share of the
  // cells. With one: A* on step lengths weighted up in cells nearer than prefer_m to an obstacle,
  // which also enters every reachable cell before it gives up, so it answers the same.
  const float free_d2 = free_cell_d2(need);
  auto is_free = [&](std::size_t i) { return !any_obstacle_ || dist2_[i] >= kInf || dist2_[i] >= free_d2; };
  const int nx = dims_.x(), ny = dims_.y(), nz = dims_.z();
  const std::ptrdiff_t sy = nx, sz = static_cast<std::ptrdiff_t>(nx) * ny;
  const bool roomy = prefer_m > 0 && any_obstacle_;
  const float prefer_cells = static_cast<float>(prefer_m / res_);
  // A step's cost: its length in cells, up to 1 + kRoomWeight times that where the cell it enters has
  // no clearance (centre distance in cells, so a cell's cost is one root).
  constexpr float kRoomWeight = 4.0f;
  auto step_cost = [&](std::size_t i, float length) {
    if (!roomy || dist2_[i] >= kInf) return length;
    const float short_by = prefer_cells - std::sqrt(dist2_[i]);
    return short_by > 0 ? length * (1.0f + kRoomWeight * short_by / prefer_cells) : length;
  };
  // The cells seen, with the cell each was entered from (kRefused: not free or not allowed) and the
  // cost so far. A map, not an array over the field: the search usually sees a few hundred of its
  // 10^5 cells, and a fresh array of the field's size costs more than the search (its pages are
  // faulted in on every call).
  constexpr std::uint32_t kRefused = 0xffffffffu;
  struct Seen {
    std::uint32_t parent;
    float cost;
  };
  std::unordered_map<std::uint32_t, Seen> seen;
  seen.reserve(1024);
  auto to_b = [&](int x, int y, int z) {  // cell distance to b (squared without a preference: the same order)
    const float dx = static_cast<float>(x - b.x()), dy = static_cast<float>(y - b.y()), dz = static_cast<float>(z - b.z());
    const float d2 = dx * dx + dy * dy + dz * dz;
    return roomy ? std::sqrt(d2) : d2;
  };
  using Entry = std::pair<float, std::uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  const std::uint32_t ia = static_cast<std::uint32_t>(index(a)), ib = static_cast<std::uint32_t>(index(b));
  seen.emplace(ia, Seen{ia, 0.0f});
  open.emplace(to_b(a.x(), a.y(), a.z()), ia);
  bool found = false;
  while (!open.empty()) {
    const auto [key, ci] = open.top();
    open.pop();
    if (ci == ib) {
      found = true;
      break;
    }
    const Eigen::Vector3i c = cell_at(ci);
    const int cx = c.x(), cy = c.y(), cz = c.z();
    const float g = seen.at(ci).cost;
    if (roomy && key > g + to_b(cx, cy, cz) + 1e-4f) continue;  // entered since at less cost
    for (const auto& s : kSteps) {
      const int x = cx + s[0], y = cy + s[1], z = cz + s[2];
      if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) continue;
      const std::size_t i = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(ci) + s[0] + s[1] * sy + s[2] * sz);
      const auto [it, fresh] = seen.emplace(static_cast<std::uint32_t>(i), Seen{ci, 0.0f});
      if (fresh && (!is_free(i) || (allowed && !allowed(centre({x, y, z}))))) {
        it->second.parent = kRefused;
        continue;
      }
      if (!roomy) {
        if (fresh) open.emplace(to_b(x, y, z), static_cast<std::uint32_t>(i));
        continue;
      }
      if (it->second.parent == kRefused) continue;
      const float cost = g + step_cost(i, kStepLength[static_cast<std::size_t>(&s - kSteps.data())]);
      if (!fresh && cost >= it->second.cost) continue;
      it->second = Seen{ci, cost};
      open.emplace(cost + to_b(x, y, z), static_cast<std::uint32_t>(i));
    }
  }
  if (!found) return {};
  std::vector<std::uint32_t> cells;
  for (std::uint32_t i = ib;; i = seen.at(i).parent) {
    cells.push_back(i);
    if (i == ia) break;
  }
  std::reverse(cells.begin(), cells.end());
  if (centres) {
    centres->clear();
    for (const std::uint32_t i : cells)
      centres->push_back(centre(cell_at(i)));
  }
  return cells;
}

bool DistanceField::best_reachable(const Eigen::Vector3d& from, double need,
                                   const std::function<bool(const Eigen::Vector3d&)>& allowed,
                                   const std::function<double(const Eigen::Vector3d&)>& cost, Eigen::Vector3d& best) const {
  Eigen::Vector3i a;
  if (!cell_of(from, a) || !free_cell(a, need)) return false;
  // The flood goes through every cell that may hold a clear point; a candidate is a cell whose
  // centre is clear, so the target is a valid state.
  double best_cost = std::numeric_limits<double>::infinity();
  bool any = false;
  flood(a, need, allowed, [&](const Eigen::Vector3i& c) {
    const Eigen::Vector3d p = centre(c);
    const double k = cost(p);
    if (k < best_cost && clear(p, need)) {
      best_cost = k;
      best = p;
      any = true;
    }
    return false;
  });
  return any;
}

}  // namespace mri::planning
