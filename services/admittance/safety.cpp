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
constexpr double kInf = std::numeric_limits<double>::infinity();
// How much deeper than the tolerance, and than the vehicle already is, its own stop must lie to
// count as an emergency (a vehicle creeping at the tolerance, or resting inside it, is not one).
constexpr double kEmergencyDepth_m = 0.001;
// Motion along a surface that the rounding of its normal shows as motion toward it.
constexpr double kAlongSurface_m = 1e-7;
// The blend of two velocities is found to within this.
constexpr double kBlendResolution_m_s = 0.002;
}  // namespace

double nearest_voxel(const Eigen::Vector3d& p, const std::vector<float>& xyz, Eigen::Vector3d* nearest) {
  double best = kInf;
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

double SafetyFilter::clearance(const Eigen::Vector3d& p, const std::vector<Point>& points, Eigen::Vector3d* nearest) {
  double best = kInf;
  for (const Point& q : points) {
    const double c = (p - q.at).norm() - q.boundary;
    if (c < best) {
      best = c;
      if (nearest) *nearest = q.at;
    }
  }
  return best;
}

SafetyFilter::Shortfall SafetyFilter::shortfall(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double depth_m,
                                                Eigen::Vector3d* first, const Eigen::Vector3d* from,
                                                double* record, const double* allowed) const {
  if (record) *record = 0;
  const Eigen::Vector3d& ref = from ? *from : a;
  const Eigen::Vector3d d = b - a;
  const double length = d.norm();
  if (!(length > 0) && (a - ref).squaredNorm() == 0) return {};
  const Eigen::Vector3d u = length > 0 ? Eigen::Vector3d(d / length) : Eigen::Vector3d::Zero();
  double free = length;
  bool inside = false;
  for (std::size_t i = 0; i < near_.size(); ++i) {
    const Point& q = near_[i];
    const double r = q.boundary - depth_m;
    if (!(r > 0)) continue;  // a boundary at or below the point's centre keeps nothing out
    const Eigen::Vector3d w = q.at - a;
    const double w2 = w.squaredNorm();
    const double along = w.dot(u);
    const double ref_distance = (q.at - ref).norm();
    if (ref_distance <= r) {
      inside = true;  // judged below, against the surface as a whole
      continue;
    }
    if (w2 > (free + r) * (free + r)) continue;  // out of reach of what is left of the segment
    const double c = w2 - r * r;
    double t;
    if (c <= 0) {
      if (along <= 0) continue;  // the segment starts inside, moving out
      t = 0;
    } else {
      const double disc = along * along - c;
      if (along <= 0 || disc <= 0) continue;  // moving away, or passing by
      t = along - std::sqrt(disc);
    }
    if (t < free) {
      free = t;
      if (first) *first = q.at;
    }
  }
  double deeper = 0;
  if (inside) {
    // Inside a boundary already: what counts is how far the segment moves toward the surface, along
    // its normal where the reference is, beyond what is allowed (braking's own). Judged point by
    // point instead, motion along a surface of voxel centres comes nearer to the centres ahead, and
    // a command at rest could then never slide. The segment is straight, so its ends bound it.
    const Eigen::Vector3d n = toward_surface(ref);
    const double toward = std::max({0.0, (a - ref).dot(n), (b - ref).dot(n)});
    if (record) *record = toward;
    deeper = std::max(0.0, toward - (allowed ? *allowed : 0.0) - kAlongSurface_m);
    if (deeper > 0 && first && free == length) *first = ref + n;
  }
  return {length - free, deeper};
}

Eigen::Vector3d SafetyFilter::path_end(const Eigen::Vector3d& p, const Eigen::Vector3d& v) const {
  const double speed = v.norm();
  if (!(speed > 0)) return p;
  // The run-on is the faster one's: a vehicle measured faster along the path than its command (it is
  // catching up on a lag) runs on further when the command stops.
  const double run_on = std::max(speed, vehicle_v_.dot(v) / speed);
  return p + v * ((run_on * params_.vehicle_lag_s + speed * speed / (2.0 * params_.max_acceleration_m_s2)) / speed);
}

double SafetyFilter::outside_fence(const Eigen::Vector3d& p) const {
  double out = 0;
  for (int i = 0; i < 3; ++i)
    out += std::max(0.0, p[i] - params_.geofence_max_m[i]) + std::max(0.0, params_.geofence_min_m[i] - p[i]);
  return out;
}

Eigen::Vector3d SafetyFilter::toward_surface(const Eigen::Vector3d& p) const {
  const double c_min = clearance(p, near_, nullptr);
  constexpr double band_m = 0.05;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Point& pt : near_) {
    const Eigen::Vector3d d = pt.at - p;
    const double dist = d.norm();
    const double w = 1.0 - (dist - pt.boundary - c_min) / band_m;
    if (w > 0 && dist > 1e-9) sum += w * d / dist;
  }
  const double n = sum.norm();
  return n > 1e-9 ? Eigen::Vector3d(sum / n) : Eigen::Vector3d::Zero();
}

Eigen::Vector3d SafetyFilter::correction_direction(const Eigen::Vector3d& n) const {
  if (!params_.hold_altitude) return n;
  const Eigen::Vector3d h(n.x(), n.y(), 0.0);
  // Scaled so that moving by e along it changes the motion along n by e.
  return h.squaredNorm() > 0.05 ? Eigen::Vector3d(h / h.squaredNorm()) : n;
}

SafetyOutput SafetyFilter::step(const Eigen::Vector3d& p_des, const Eigen::Vector3d& v_des, const Eigen::Vector3d& a_des,
                                const Eigen::Vector3d& vehicle, const Eigen::Vector3d& vehicle_v, const KeepOut& keep,
                                double dt, bool hold) {
  SafetyOutput out;
  if (!(dt > 0)) {
    out.position = p_;
    out.velocity = v_;
    return out;
  }
  if (!keep.mapped) {
    out.unmapped = true;
    hold = true;
  }

  // The keep-out points that can matter this step: within the command's longest braking path from
  // where it may be at the end of the step, and within the vehicle's own braking distance.
  const double vmax = params_.max_speed_m_s;
  const double A = params_.max_acceleration_m_s2;
  const double run_on_m = std::max(vmax, vehicle_v.norm()) * params_.vehicle_lag_s;
  const double reach = std::max(run_on_m + vmax * vmax / (2.0 * A) + (p_ - vehicle).norm() + (v_.norm() + vmax) * dt,
                                vehicle_v.squaredNorm() / (2.0 * params_.braking_m_s2)) +
                       params_.tracking_error_m + 0.1;
  near_.clear();
  auto gather = [&](const std::shared_ptr<const std::vector<float>>& list, double boundary) {
    if (!list) return;
    const double r = reach + boundary;
    const double r2 = r * r;
    const std::vector<float>& xyz = *list;
    const std::size_t n = xyz.size() / 3;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d q(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
      if ((q - vehicle).squaredNorm() < r2) near_.push_back({q, boundary});
    }
  };
  gather(keep.occupied, boundary_m(keep.occupied_edge_m));
  gather(keep.unknown, unobserved_boundary_m(keep.unknown_edge_m));
  out.vehicle_clearance_m = clearance(vehicle, near_, nullptr);
  vehicle_v_ = vehicle_v;

  // The check of the model: the vehicle itself, braking at a_b at once, stops outside the keep-out set
  // (or its motion does not take it deeper than it is).
  const double tol = params_.clearance_tolerance_m;
  {
    const double speed = vehicle_v.norm();
    const Eigen::Vector3d stop = speed > 0 ? Eigen::Vector3d(vehicle + vehicle_v * (speed / (2.0 * params_.braking_m_s2))) : vehicle;
    out.emergency = !near_.empty() && shortfall(vehicle, stop, tol + kEmergencyDepth_m, nullptr).any();
  }

  // Braking at A from the last output: the step that is always taken to be feasible (it keeps a
  // clear braking path clear), so no other step needs a shortfall or a fence excess worse than its.
  auto braked = [&](double a) {
    const double speed = v_.norm();
    return speed > a * dt ? Eigen::Vector3d(v_ * (1.0 - a * dt / speed)) : Eigen::Vector3d::Zero();
  };
  auto next_position = [&](const Eigen::Vector3d& v) { return Eigen::Vector3d(p_ + 0.5 * (v_ + v) * dt); };
  // How much of a command's braking path lies beyond its first contact with the keep-out set, its
  // boundary widened by the vehicle's tracking error and less the tolerance: 0 when the path is
  // clear. It keeps growing as the path runs deeper, so braking, which shortens the path, lowers it.
  auto path_shortfall = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& v, Eigen::Vector3d* first) {
    return near_.empty() ? Shortfall{} : shortfall(p, path_end(p, v), tol - params_.tracking_error_m, first, &p_, nullptr, &brake_toward_);
  };
  // Braking's path sets what every other step may do: no more of its length past an entry, and, when
  // the command is inside a boundary, no more motion toward the surface than braking's own (along
  // the surface's normal: motion along the surface is free, motion into it is not).
  const Eigen::Vector3d v_brake = braked(A);
  Shortfall floor_shortfall;
  if (!near_.empty())
    floor_shortfall = shortfall(next_position(v_brake), path_end(next_position(v_brake), v_brake), tol - params_.tracking_error_m,
                                nullptr, &p_, &brake_toward_, nullptr);
  floor_shortfall.beyond += 1e-9;
  floor_shortfall.deeper = 1e-9;
  const double floor_fence = outside_fence(path_end(next_position(v_brake), v_brake)) + 1e-12;
  // The step itself, from the last output to p, must not enter the widened boundary either (a long
  // step would otherwise pass nearer than where it starts its braking path).
  auto feasible_at = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& v) {
    return outside_fence(path_end(p, v)) <= floor_fence && path_shortfall(p, v, nullptr).within(floor_shortfall) &&
           (near_.empty() || shortfall(p_, p, tol - params_.tracking_error_m, nullptr).beyond <= floor_shortfall.beyond);
  };
  auto feasible = [&](const Eigen::Vector3d& v) { return feasible_at(next_position(v), v); };

  // Pass-through: the desired state continues from the last output, within every limit.
  if (!hold && !out.emergency) {
    const double tol_p = 1e-3, eps = 1e-9;
    const bool continuous = (p_des - (p_ + 0.5 * (v_ + v_des) * dt)).norm() <= tol_p;
    const bool within = v_des.norm() <= vmax + eps && (v_des - v_).norm() <= A * dt * (1 + 1e-6) + eps;
    bool inside = true;
    for (int i = 0; i < 3; ++i)
      inside = inside && p_des[i] <= std::max(params_.geofence_max_m[i], p_[i]) && p_des[i] >= std::min(params_.geofence_min_m[i], p_[i]);
    if (continuous && within && inside && feasible_at(p_des, v_des)) {
      const double c_from = clearance(p_, near_, nullptr), c_to = clearance(p_des, near_, nullptr);
      if (c_to >= -tol || c_to >= c_from) {
        p_ = p_des;
        v_ = v_des;
        out.position = p_des;
        out.velocity = v_des;
        out.acceleration = a_des;
        return out;
      }
    }
  }

  // A rule binds: the saturated tracker, from the last output toward the desired state.
  const Eigen::Vector3d v_wanted = hold ? Eigen::Vector3d::Zero() : Eigen::Vector3d(v_des + params_.tracking_gain_per_s * (p_des - p_));
  Eigen::Vector3d v_target = clamp_norm(v_wanted, vmax);
  auto toward = [&](const Eigen::Vector3d& target) { return Eigen::Vector3d(v_ + clamp_norm(target - v_, A * dt)); };
  Eigen::Vector3d v_new = toward(v_target);
  out.limited = !hold && ((v_target - v_wanted).norm() > 1e-9 || (v_new - v_target).norm() > 1e-9);
  if (out.emergency) {
    v_new = braked(std::max(A, params_.braking_m_s2));
  } else if (!feasible(v_new)) {
    // A slide: the target's motion toward the keep-out point nearest the command is removed, then (a
    // corner) toward the points that still cut the braking path, and the target's motion out of the
    // box along an axis whose path ends outside it.
    const Eigen::Vector3d first = v_new;
    Eigen::Vector3d candidate = v_new;
    bool ok = false;
    for (int k = 0; k < 3 && !ok; ++k) {
      const Eigen::Vector3d p_next = next_position(candidate);
      Eigen::Vector3d q = Eigen::Vector3d::Zero();
      bool have = false;
      if (k == 0) {
        const Eigen::Vector3d n = toward_surface(p_);
        have = n.squaredNorm() > 0;
        q = p_ + n;
      } else {
        // The point the braking path meets first, seen from where the command is.
        have = !path_shortfall(p_next, candidate, &q).within(floor_shortfall);
      }
      if (have && (q - p_).norm() > 1e-9) {
        const Eigen::Vector3d n = (q - p_).normalized();
        const double in = v_target.dot(n);
        if (in > 0) v_target -= in * correction_direction(n);
      }
      const Eigen::Vector3d end = path_end(p_next, candidate);
      for (int i = 0; i < 3; ++i)
        if ((end[i] > params_.geofence_max_m[i] && v_target[i] > 0) || (end[i] < params_.geofence_min_m[i] && v_target[i] < 0)) v_target[i] = 0;
      candidate = toward(v_target);
      ok = feasible(candidate);
    }
    // The largest blend that keeps the braking path clear: from the slide back toward the first step
    // when the slide is clear (it keeps the most of what was asked), else from braking at A (always
    // clear) toward the slide.
    const Eigen::Vector3d from = ok ? candidate : v_brake, to = ok ? first : candidate;
    double lo = 0, hi = 1;
    const int halvings = std::clamp(static_cast<int>(std::ceil(std::log2((to - from).norm() / kBlendResolution_m_s))), 1, 40);
    for (int k = 0; k < halvings; ++k) {
      const double mid = 0.5 * (lo + hi);
      (feasible(from + mid * (to - from)) ? lo : hi) = mid;
    }
    v_new = from + lo * (to - from);
  }
  out.governed = !hold && (out.emergency || (v_new - toward(clamp_norm(v_wanted, vmax))).norm() > 1e-12);
  Eigen::Vector3d p_new = next_position(v_new);  // exact for constant acceleration over the step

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

  // The command's position: no motion deeper into the inflated keep-out set beyond the tolerance,
  // unless braking. The governor keeps the braking path e clear of it, so this acts only where a map
  // put the command inside (space revealed nearer than the braking path). There the command's
  // approach to the surface falls by A dt per step, its motion along the surface is kept, and the
  // acceleration limit holds: a command cannot stop at once, and one that tried would ask the vehicle
  // for what it cannot do. The motion is walked in sub-steps short enough that a long step cannot
  // tunnel through a thin wall.
  if (!near_.empty()) {
    const Eigen::Vector3d total = p_new - p_;
    const double len = total.norm();
    const double c_start = clearance(p_, near_, nullptr);
    if (c_start <= len + params_.inflation_m) {
      const int subs = std::max(1, static_cast<int>(std::ceil(len / std::max(1e-3, 0.5 * params_.inflation_m))));
      Eigen::Vector3d at = p_;
      double c_at = c_start;
      for (int k = 0; k < subs; ++k) {
        const Eigen::Vector3d step = total / subs;
        const double c_next = clearance(at + step, near_, nullptr);
        if (c_next >= -tol - kEmergencyDepth_m || c_next >= c_at) {
          at += step;
          c_at = c_next;
          continue;
        }
        // Inside and going deeper. The surface's outward normal where the command is (the weighted
        // directions to the points near the nearest, so that motion along a wall of voxel centres is
        // not taken for motion into one of them).
        Eigen::Vector3d n = -toward_surface(at);
        if (n.squaredNorm() == 0) break;
        const Eigen::Vector3d d = correction_direction(n);
        const double u0 = std::max(0.0, -v_.dot(n));  // the approach at the start of the step
        const double cap = std::max(0.0, u0 - A * dt);  // and the most it may be at its end
        // The velocity nearest to the governor's with its approach at most cap and its change within
        // A dt: from the braked one (always within both but in hold-altitude flight) toward it.
        const Eigen::Vector3d braked_normal = v_ + std::min(u0, A * dt / d.norm()) * d;
        Eigen::Vector3d wanted = v_new;
        if (-wanted.dot(n) > cap) wanted += (-wanted.dot(n) - cap) * d;
        auto ok = [&](const Eigen::Vector3d& v) { return -v.dot(n) <= cap + 1e-12 && (v - v_).norm() <= A * dt * (1 + 1e-9); };
        if (!ok(wanted)) {
          double lo = 0, hi = 1;
          for (int it = 0; it < 30; ++it) {
            const double mid = 0.5 * (lo + hi);
            (ok(braked_normal + mid * (wanted - braked_normal)) ? lo : hi) = mid;
          }
          wanted = braked_normal + lo * (wanted - braked_normal);
        }
        v_new = wanted;
        // The rest of the step, with its approach no more than the mean over the step.
        Eigen::Vector3d rest = p_ + 0.5 * (v_ + v_new) * dt - at;
        const double in_allowed = 0.5 * (u0 + std::max(0.0, -v_new.dot(n))) * dt * (subs - k) / subs;
        if (-rest.dot(n) > in_allowed) rest += (-rest.dot(n) - in_allowed) * d;
        at += rest;
        out.obstacle_blocked = true;
        break;
      }
      p_new = at;
    }
  }
  out.limited = out.limited || out.geofenced || out.obstacle_blocked || out.governed || out.unmapped || out.emergency;
  out.acceleration = (v_new - v_) / dt;
  p_ = p_new;
  v_ = v_new;
  out.position = p_;
  out.velocity = v_;
  return out;
}

}  // namespace mri::admittance
