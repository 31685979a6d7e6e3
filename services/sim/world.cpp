#include "world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace mri::sim {

namespace {
// Ray against an axis-aligned box in its own frame (slabs).
std::optional<double> ray_aabb(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& half) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < -half[a] || o[a] > half[a]) return std::nullopt;
      continue;
    }
    double ta = (-half[a] - o[a]) / d[a], tb = (half[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return std::nullopt;
  }
  return t0;
}

Eigen::Vector3d to_box_frame(const Box& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = p - b.center;
  const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
  return {c * q.x() + s * q.y(), -s * q.x() + c * q.y(), q.z()};
}

Eigen::Vector3d rotate_into(const Box& b, const Eigen::Vector3d& v) {
  const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
  return {c * v.x() + s * v.y(), -s * v.x() + c * v.y(), v.z()};
}
}  // namespace

void World::add_wall(const Eigen::Vector2d& from, const Eigen::Vector2d& to, double thickness, double height,
                     const std::vector<std::pair<double, double>>& gaps, const std::string& name) {
  const Eigen::Vector2d d = to - from;
  const double len = d.norm();
  if (len < 1e-9) return;
  const Eigen::Vector2d u = d / len;
  const double yaw = std::atan2(u.y(), u.x());
  // Solid pieces between the gaps.
  std::vector<std::pair<double, double>> cuts;
  for (const auto& [c, w] : gaps) cuts.emplace_back(std::max(0.0, c - w / 2), std::min(len, c + w / 2));
  std::sort(cuts.begin(), cuts.end());
  double start = 0;
  auto piece = [&](double a, double b) {
    if (b - a < 1e-6) return;
    const Eigen::Vector2d mid = from + u * (0.5 * (a + b));
    Box box;
    box.center = Eigen::Vector3d(mid.x(), mid.y(), height / 2);
    box.size = Eigen::Vector3d(b - a, thickness, height);
    box.yaw_rad = yaw;
    box.name = name;
    boxes_.push_back(box);
  };
  for (const auto& [a, b] : cuts) {
    piece(start, a);
    start = std::max(start, b);
  }
  piece(start, len);
}

std::optional<double> World::raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_m) const {
  double best = max_m;
  bool hit = false;
  for (const auto& b : boxes_) {
    const auto t = ray_aabb(to_box_frame(b, o), rotate_into(b, d), b.size / 2);
    if (t && *t < best) {
      best = *t;
      hit = true;
    }
  }
  for (const auto& c : cylinders_) {
    // Infinite cylinder in x-y, then the z range; caps included.
    const Eigen::Vector2d oc(o.x() - c.center.x(), o.y() - c.center.y());
    const Eigen::Vector2d dd(d.x(), d.y());
    const double a = dd.squaredNorm(), bq = 2 * oc.dot(dd), cq = oc.squaredNorm() - c.radius_m * c.radius_m;
    if (a > 1e-12) {
      const double disc = bq * bq - 4 * a * cq;
      if (disc >= 0) {
        const double sq = std::sqrt(disc);
        for (double t : {(-bq - sq) / (2 * a), (-bq + sq) / (2 * a)}) {
          if (t < 0) continue;
          const double z = o.z() + t * d.z();
          if (z >= c.z_min_m && z <= c.z_max_m && t < best) {
            best = t;
            hit = true;
          }
          break;
        }
      }
    }
    if (std::abs(d.z()) > 1e-12) {
      for (double zc : {c.z_min_m, c.z_max_m}) {
        const double t = (zc - o.z()) / d.z();
        if (t < 0 || t >= best) continue;
        const Eigen::Vector2d p(o.x() + t * d.x() - c.center.x(), o.y() + t * d.y() - c.center.y());
        if (p.squaredNorm() <= c.radius_m * c.radius_m) {
          best = t;
          hit = true;
        }
      }
    }
  }
  // The floor (below, looking down) and the ceiling (above, looking up).
  if (floor_ && o.z() >= 0 && d.z() < -1e-12) {
    const double t = -o.z() / d.z();
    if (t < best) {
      best = t;
      hit = true;
    }
  }
  if (ceiling_m_ && o.z() <= *ceiling_m_ && d.z() > 1e-12) {
    const double t = (*ceiling_m_ - o.z()) / d.z();
    if (t < best) {
      best = t;
      hit = true;
    }
  }
  if (!hit) return std::nullopt;
  return best;
}

namespace {
double box_distance(const Box& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = to_box_frame(b, p).cwiseAbs() - b.size / 2;
  const double outside = q.cwiseMax(0.0).norm();
  const double inside = std::min(q.maxCoeff(), 0.0);
  return std::max(outside + inside, 0.0);
}
double cylinder_distance(const Cylinder& c, const Eigen::Vector3d& p) {
  const double radial = std::hypot(p.x() - c.center.x(), p.y() - c.center.y()) - c.radius_m;
  const double vertical = std::max(c.z_min_m - p.z(), p.z() - c.z_max_m);
  const double outside = std::hypot(std::max(radial, 0.0), std::max(vertical, 0.0));
  return std::max(outside + std::min(std::max(radial, vertical), 0.0), 0.0);
}
}  // namespace

double World::distance_to(const std::string& name, const Eigen::Vector3d& p) const {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& b : boxes_)
    if (b.name == name) best = std::min(best, box_distance(b, p));
  for (const auto& c : cylinders_)
    if (c.name == name) best = std::min(best, cylinder_distance(c, p));
  return best;
}

bool World::remove_last(const std::string& name) {
  for (auto it = cylinders_.rbegin(); it != cylinders_.rend(); ++it)
    if (it->name == name) {
      cylinders_.erase(std::next(it).base());
      return true;
    }
  for (auto it = boxes_.rbegin(); it != boxes_.rend(); ++it)
    if (it->name == name) {
      boxes_.erase(std::next(it).base());
      return true;
    }
  return false;
}

double World::distance(const Eigen::Vector3d& p) const {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& b : boxes_) best = std::min(best, box_distance(b, p));
  for (const auto& c : cylinders_) best = std::min(best, cylinder_distance(c, p));
  if (floor_) best = std::min(best, std::max(p.z(), 0.0));
  if (ceiling_m_) best = std::min(best, std::max(*ceiling_m_ - p.z(), 0.0));
  return best;
}

std::vector<Eigen::Vector3f> render_depth(const World& world, const Eigen::Isometry3d& T, const DepthCameraParams& p,
                                          unsigned seed) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(static_cast<std::size_t>(p.width * p.height));
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double f = (p.width / 2.0) / std::tan(p.horizontal_fov_rad / 2);
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d o = T.translation();
  for (int v = 0; v < p.height; ++v) {
    for (int u = 0; u < p.width; ++u) {
      // Camera frame: x forward, y left, z up.
      const Eigen::Vector3d ray_c = Eigen::Vector3d(f, (p.width / 2.0 - u - 0.5), (p.height / 2.0 - v - 0.5)).normalized();
      const auto t = world.raycast(o, R * ray_c, p.max_range_m);
      if (!t || *t < p.min_range_m) continue;
      if (p.dropout > 0 && uni(rng) < p.dropout) continue;
      double depth = *t;
      if (p.noise_at_1m_m > 0) depth += noise(rng) * p.noise_at_1m_m * depth * depth;
      out.push_back((ray_c * depth).cast<float>());
    }
  }
  return out;
}

}  // namespace mri::sim
