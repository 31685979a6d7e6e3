#include "distance_field.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <limits>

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

bool DistanceField::free_cell(const Eigen::Vector3i& c, double need) const {
  // Some point of the cell may be clear: the nearest voxel's cube is no nearer to any point of the
  // cell than its centre distance less half a voxel, plus half the cell's diagonal.
  const float d2 = dist2_[index(c)];
  return !any_obstacle_ || d2 >= kInf || std::sqrt(static_cast<double>(d2)) * res_ + (kHalfDiag - 0.5) * res_ >= need;
}

std::vector<std::int32_t> DistanceField::flood(const Eigen::Vector3i& a, double need,
                                                const std::function<bool(const Eigen::Vector3d&)>& allowed,
                                                const std::function<bool(const Eigen::Vector3i&)>& visit) const {
  std::vector<std::int32_t> steps(dist2_.size(), -1);
  std::deque<Eigen::Vector3i> queue{a};
  steps[index(a)] = 0;
  while (!queue.empty()) {
    const Eigen::Vector3i c = queue.front();
    queue.pop_front();
    if (visit && visit(c)) return steps;
    const std::int32_t next = steps[index(c)] + 1;
    for (const auto& s : kSteps) {
      const Eigen::Vector3i n = c + Eigen::Vector3i(s[0], s[1], s[2]);
      if ((n.array() < 0).any() || (n.array() >= dims_.array()).any()) continue;
      const std::size_t i = index(n);
      if (steps[i] >= 0 || !free_cell(n, need)) continue;
      if (allowed && !allowed(centre(n))) continue;
      steps[i] = next;
      queue.push_back(n);
    }
  }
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
  bool found = false;
  flood(a, need, allowed, [&](const Eigen::Vector3i& c) { return found = (c == b); });
  return found;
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
