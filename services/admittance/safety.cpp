#include "safety.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mri::admittance {

namespace {
Eigen::Vector3d clamp_norm(const Eigen::Vector3d& v, double max) {
  const double n = v.norm();
  return n > max && n > 0 ? Eigen::Vector3d(v * (max / n)) : v;
}
}  // namespace

double nearest_voxel(const Eigen::Vector3d& p, const std::vector<float>& xyz, Eigen::Vector3d* nearest) {
  double best = std::numeric_limits<double>::infinity();
  const std::size_t n = xyz.size() / 3;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = p.x() - xyz[3 * i], dy = p.y() - xyz[3 * i + 1], dz = p.z() - xyz[3 * i + 2];
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (d2 < best) {
      best = d2;
      if (nearest) *nearest = Eigen::Vector3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    }
  }
  return std::sqrt(best);
}

void SafetyFilter::reset(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity) {
  p_ = position;
  v_ = velocity;
}

SafetyOutput SafetyFilter::step(const Eigen::Vector3d& p_des, const Eigen::Vector3d& v_des,
                                const std::vector<float>& voxels, double dt, bool hold) {
  SafetyOutput out;
  // Speed and acceleration limits on a tracker of the desired motion.
  const Eigen::Vector3d v_wanted = hold ? Eigen::Vector3d::Zero() : Eigen::Vector3d(v_des + params_.tracking_gain_per_s * (p_des - p_));
  Eigen::Vector3d v_target = clamp_norm(v_wanted, params_.max_speed_m_s);
  // Braking distance: toward the nearest obstacle, no faster than what can still stop at the inflated
  // boundary with a quarter of the acceleration limit (the rest is left to the vehicle that tracks us).
  const double boundary = boundary_m();
  if (!voxels.empty()) {
    Eigen::Vector3d near;
    const double c = nearest_voxel(p_, voxels, &near);
    const Eigen::Vector3d to = near - p_;
    if (c < boundary + 3.0 && to.norm() > 1e-9) {
      const Eigen::Vector3d n_in = to.normalized();
      const double allowed = std::sqrt(std::max(0.0, 0.5 * params_.max_acceleration_m_s2 * (c - boundary)));
      const double v_in = v_target.dot(n_in);
      if (v_in > allowed) {
        v_target -= (v_in - allowed) * n_in;
        out.limited = !hold;
      }
    }
  }
  const Eigen::Vector3d dv = clamp_norm(v_target - v_, params_.max_acceleration_m_s2 * dt);
  Eigen::Vector3d v_new = v_ + dv;
  Eigen::Vector3d p_new = p_ + 0.5 * (v_ + v_new) * dt;  // exact for constant acceleration over the step
  out.limited = out.limited || (!hold && ((v_target - v_wanted).norm() > 1e-9 || (dv - (v_target - v_)).norm() > 1e-9));

  // Geofence: never further out than the box, or than where the output already is.
  for (int i = 0; i < 3; ++i) {
    const double hi = std::max(params_.geofence_max_m[i], p_[i]);
    const double lo = std::min(params_.geofence_min_m[i], p_[i]);
    if (p_new[i] > hi || p_new[i] < lo) {
      p_new[i] = std::clamp(p_new[i], lo, hi);
      v_new[i] = 0;
      out.geofenced = true;
    }
  }

  // Obstacles inflated by the robot radius: no motion deeper into them. The motion is walked in
  // sub-steps of at most half the inflation, so a long step cannot tunnel through a thin wall.
  const Eigen::Vector3d total = p_new - p_;
  const double len = total.norm();
  double c_start = voxels.empty() ? std::numeric_limits<double>::infinity() : nearest_voxel(p_, voxels, nullptr);
  // Nothing can be reached this step: skip the walk.
  if (c_start > boundary + len) c_start = std::numeric_limits<double>::infinity();
  if (std::isfinite(c_start)) {
    const int subs = std::max(1, static_cast<int>(std::ceil(len / std::max(1e-3, 0.5 * boundary))));
    Eigen::Vector3d at = p_;
    double c_at = c_start;
    // A move is allowed when it ends outside the inflated obstacles (within a small tolerance for the
    // discreteness of the voxels) or does not get closer to them.
    const double floor = boundary - params_.clearance_tolerance_m;
    auto allowed = [&](double c_new) { return c_new >= floor || c_new >= c_at; };
    for (int k = 0; k < subs; ++k) {
      Eigen::Vector3d step = total / subs;
      Eigen::Vector3d near;
      const double c_next = nearest_voxel(at + step, voxels, &near);
      if (!allowed(c_next)) {
        // Remove the part of the step that goes toward the obstacle; keep the part along it.
        Eigen::Vector3d n = at + step - near;
        if (n.norm() < 1e-9) n = at - near;
        if (n.norm() < 1e-9) break;
        n.normalize();
        if (step.dot(n) < 0) step -= step.dot(n) * n;
        if (v_new.dot(n) < 0) v_new -= v_new.dot(n) * n;
        out.obstacle_blocked = true;
        const double c_slide = nearest_voxel(at + step, voxels, nullptr);
        if (!allowed(c_slide)) {
          v_new.setZero();
          break;
        }
        at += step;
        c_at = c_slide;
      } else {
        at += step;
        c_at = c_next;
      }
    }
    p_new = at;
  }
  out.limited = out.limited || out.geofenced || out.obstacle_blocked;
  out.acceleration = dt > 0 ? Eigen::Vector3d((v_new - v_) / dt) : Eigen::Vector3d::Zero();
  p_ = p_new;
  v_ = v_new;
  out.position = p_;
  out.velocity = v_;
  return out;
}

}  // namespace mri::admittance
