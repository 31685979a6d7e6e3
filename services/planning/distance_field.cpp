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

double DistanceField::clearance(const Eigen::Vector3d& p) const {
  Eigen::Vector3i c;
  if (!any_obstacle_ || !cell_of(p, c)) return far_m;
  const float d2 = dist2_[index(c)];
  if (d2 >= kInf) return far_m;
  return std::sqrt(static_cast<double>(d2)) * res_ - res_;
}

bool DistanceField::occupied(const Eigen::Vector3d& p) const {
  Eigen::Vector3i c;
  return cell_of(p, c) && occ_[index(c)];
}

bool DistanceField::free_cell(const Eigen::Vector3i& c, double need) const {
  const float d2 = dist2_[index(c)];
  return !any_obstacle_ || d2 >= kInf || std::sqrt(static_cast<double>(d2)) * res_ - res_ >= need;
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
  double best_cost = std::numeric_limits<double>::infinity();
  best = centre(a);
  flood(a, need, allowed, [&](const Eigen::Vector3i& c) {
    const Eigen::Vector3d p = centre(c);
    const double k = cost(p);
    if (k < best_cost) {
      best_cost = k;
      best = p;
    }
    return false;
  });
  return true;
}

}  // namespace mri::planning
