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

double stopping_speed(double s, double lag, double a) {
  if (!(s > 0) || !(a > 0)) return 0.0;
  return a * (std::sqrt(lag * lag + 2.0 * s / a) - lag);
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

void SafetyFilter::build_constraints(const Eigen::Vector3d& vehicle, const Eigen::Vector3d& vehicle_v, double dt,
                                     double speed_bound) {
  // Constraint i: v . n_i <= b_i, with the command's lead over the vehicle counted as extra approach
  // speed (M1). One per keep-out point within reach: the nearest point per direction is not enough,
  // since its constraint does not bound the approach to the points beside it (a box's corner seen past
  // its face, a second wall).
  const double tau = params_.vehicle_lag_s;
  const double gain = 1.0 + 0.5 * dt / tau;  // the lead grows by v dt / 2 within this step
  const Eigen::Vector3d lead_base = p_ + 0.5 * v_ * dt - vehicle;
  rows_.clear();
  nearest_row_ = -1;
  speed_bound_ = speed_bound;
  bound_exceeded_ = false;
  // A point whose clearance s is at least far_s has allow(s) >= A, so its b >= speed_bound: the lead
  // takes at most |lead| / tau from allow, the gain divides the rest, and no vehicle speed is past
  // allow. allow(s) >= A holds from s = A^2 / (2 a_b) + A tau (stopping_speed's inverse), with a
  // margin for rounding.
  double far_s = kInf;
  if (speed_bound > 0 && params_.braking_m_s2 > 0) {
    const double A = std::max(gain * speed_bound + lead_base.norm() / tau, vehicle_v.norm());
    far_s = (A * A / (2.0 * params_.braking_m_s2) + A * tau) * (1 + 1e-6) + 1e-6;
  }
  double nearest = kInf;
  for (const Point& q : near_) {
    const Eigen::Vector3d to = q.at - vehicle;
    const double d = to.norm();
    if (d < 1e-9) continue;
    const bool far = d - q.boundary > far_s;
    if (d - q.boundary < nearest) {
      nearest = d - q.boundary;
      nearest_row_ = far ? -1 : static_cast<int>(rows_.size());
    }
    if (far) continue;
    const Eigen::Vector3d n = to / d;
    const double allow = stopping_speed(d - q.boundary, tau, params_.braking_m_s2);
    // Outside the boundary the lead only stops the approach; it never makes the command retreat. A
    // command that backs away from a lead it cannot shorten at once chases the vehicle's own lag: the
    // vehicle follows it back, the lead reverses, and the two cycle against the boundary.
    // (Inside it, the lead still pushes the command back out.)
    const double lead_bound = (allow - std::max(0.0, lead_base.dot(n)) / tau) / gain;
    const double s = d - q.boundary;
    double b = s > 0 ? std::max(0.0, lead_bound) : lead_bound;
    // Inside the boundary (a map that revealed a surface nearer than it held): back out at -s / tau,
    // the speed at which the vehicle itself is out again within its lag.
    if (s < 0) b = std::min(b, s / tau);
    // A vehicle already past its stopping curve (a gust, a late map): the command approaches no further.
    if (vehicle_v.dot(n) > allow) b = std::min(b, 0.0);
    rows_.push_back({n, b});
  }
}

Eigen::Vector3d SafetyFilter::correction_direction(const Eigen::Vector3d& n) const {
  if (!params_.hold_altitude) return n;
  const Eigen::Vector3d h(n.x(), n.y(), 0.0);
  // Scaled so that moving by e along it changes the motion along n by e.
  return h.squaredNorm() > 0.05 ? Eigen::Vector3d(h / h.squaredNorm()) : n;
}

bool SafetyFilter::govern(Eigen::Vector3d& v) const {
  bool changed = false;
  auto watch = [&] {
    if (speed_bound_ > 0 && v.squaredNorm() > speed_bound_ * speed_bound_) bound_exceeded_ = true;
  };
  watch();
  auto project = [&](const Row& r) {
    const double excess = v.dot(r.n) - r.b;
    if (excess <= 1e-12) return;
    v -= excess * correction_direction(r.n);
    changed = true;
    watch();
  };
  // The nearest point: its normal part is removed, the motion along the nearest surface kept (a slide).
  if (nearest_row_ >= 0) project(rows_[static_cast<std::size_t>(nearest_row_)]);
  // A constraint that asks to move away, or to approach no further (the lead is too long, the vehicle
  // past its curve), is met by removing the motion toward its point: scaling the whole motion down
  // for it would also stop the motion away from it, and the command would stop and go by turns.
  // Projected in turn until all of them hold (cyclic projection onto half-spaces that all hold at
  // v = 0 when none asks to move away), a few passes at most.
  for (int pass = 0; pass < 8; ++pass) {
    bool again = false;
    for (const Row& r : rows_)
      if (r.b <= 0 && v.dot(r.n) - r.b > 1e-9) {
        project(r);
        again = true;
      }
    if (!again) break;
  }
  // Every other point only slows the motion down, never turns it (a projection onto the voxels ahead
  // along a wall would push the vehicle back along it).
  double scale = 1.0;
  for (const Row& r : rows_) {
    const double toward = v.dot(r.n);
    if (toward > r.b && r.b > 0) scale = std::min(scale, r.b / toward);
  }
  if (scale < 1.0) {
    v *= scale;
    changed = true;
  }
  return changed;
}

SafetyOutput SafetyFilter::step(const Eigen::Vector3d& p_des, const Eigen::Vector3d& v_des, const Eigen::Vector3d& a_des,
                                const Eigen::Vector3d& vehicle, const Eigen::Vector3d& vehicle_v, const KeepOut& keep,
                                double dt, bool hold) {
  // With the far points' constraints left out, unless a motion outgrew the bound they were left out
  // at (the step then runs again with all of them, from the same state): the output is the same
  // either way.
  const Eigen::Vector3d p0 = p_, v0 = v_;
  SafetyOutput out = step_once(p_des, v_des, a_des, vehicle, vehicle_v, keep, dt, hold, params_.skip_far_constraints);
  if (!bound_exceeded_) return out;
  p_ = p0;
  v_ = v0;
  return step_once(p_des, v_des, a_des, vehicle, vehicle_v, keep, dt, hold, false);
}

SafetyOutput SafetyFilter::step_once(const Eigen::Vector3d& p_des, const Eigen::Vector3d& v_des, const Eigen::Vector3d& a_des,
                                     const Eigen::Vector3d& vehicle, const Eigen::Vector3d& vehicle_v, const KeepOut& keep,
                                     double dt, bool hold, bool prune) {
  SafetyOutput out;
  bound_exceeded_ = false;
  if (!(dt > 0)) {
    out.position = p_;
    out.velocity = v_;
    return out;
  }
  if (!keep.mapped) {
    out.unmapped = true;
    hold = true;
  }

  // The keep-out points that can matter this step: within the stopping reach of the vehicle, plus the
  // command's lead and the longest move of one step.
  const double vmax = params_.max_speed_m_s;
  const double reach = vmax * params_.vehicle_lag_s + vmax * vmax / (2.0 * params_.braking_m_s2) + (p_ - vehicle).norm() +
                       (v_.norm() + vmax) * dt + 0.1;
  near_.clear();
  auto gather = [&](const std::shared_ptr<const std::vector<float>>& list, double edge) {
    if (!list) return;
    const double boundary = boundary_m(edge);
    const double r = reach + boundary;
    const double r2 = r * r;
    const std::vector<float>& xyz = *list;
    const std::size_t n = xyz.size() / 3;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d q(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
      if ((q - vehicle).squaredNorm() < r2) near_.push_back({q, boundary});
    }
  };
  gather(keep.occupied, keep.occupied_edge_m);
  gather(keep.unknown, keep.unknown_edge_m);
  out.vehicle_clearance_m = clearance(vehicle, near_, nullptr);
  // The saturated tracker's target, used when a rule binds (below). Its error is measured at the end
  // of the step: p_des is where the desired state is then, and p_ + (v_ + v_des) dt / 2 where the
  // output gets to by following v_des. Measured from where the output is now, the step's own motion
  // would come back as an error (k dt of the velocity a step) and cancel the admittance's damping.
  const Eigen::Vector3d error = p_des - (p_ + 0.5 * (v_ + v_des) * dt);
  const Eigen::Vector3d v_wanted = hold ? Eigen::Vector3d::Zero() : Eigen::Vector3d(v_des + params_.tracking_gain_per_s * error);
  Eigen::Vector3d v_target = clamp_norm(v_wanted, vmax);
  // The fastest motion the governor is given this step: the desired velocity, that target and the
  // output's next velocity, which is within an acceleration step of v_.
  const double speed_bound =
      prune ? std::max({hold ? 0.0 : v_des.norm(), v_target.norm(), v_.norm() + params_.max_acceleration_m_s2 * dt}) * (1 + 1e-9) + 1e-9
            : 0.0;
  build_constraints(vehicle, vehicle_v, dt, speed_bound);

  // Pass-through: the desired state continues from the last output, within every limit.
  if (!hold) {
    const double tol_p = 1e-3, eps = 1e-9;
    const bool continuous = (p_des - (p_ + 0.5 * (v_ + v_des) * dt)).norm() <= tol_p;
    const bool within = v_des.norm() <= vmax + eps && (v_des - v_).norm() <= params_.max_acceleration_m_s2 * dt * (1 + 1e-6) + eps;
    bool inside = true;
    for (int i = 0; i < 3; ++i)
      inside = inside && p_des[i] <= std::max(params_.geofence_max_m[i], p_[i]) && p_des[i] >= std::min(params_.geofence_min_m[i], p_[i]);
    if (continuous && within && inside) {
      Eigen::Vector3d v_check = v_des;
      const bool slowed = govern(v_check);
      const double c_from = clearance(p_, near_, nullptr), c_to = clearance(p_des, near_, nullptr);
      const bool clear = c_to >= -params_.clearance_tolerance_m || c_to >= c_from;
      if (!slowed && clear) {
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
  if (govern(v_target)) out.governed = !hold;
  const Eigen::Vector3d dv = clamp_norm(v_target - v_, params_.max_acceleration_m_s2 * dt);
  Eigen::Vector3d v_new = v_ + dv;
  // The governor's rows may ask for a sharper slow-down than the acceleration limit (the vehicle's own
  // lag shortened its clearance, a map revealed a nearer point). While the command itself can still
  // stop short of every boundary braking at the limit, it slows down at the limit; only when it
  // cannot does braking win over the limit.
  Eigen::Vector3d v_gov = v_new;
  if (govern(v_gov)) {
    out.governed = !hold;
    const Eigen::Vector3d v_lim = v_ + clamp_norm(v_gov - v_, params_.max_acceleration_m_s2 * dt);
    bool can_stop = true;
    for (const Point& q : near_) {
      const Eigen::Vector3d to = q.at - p_;
      const double d = to.norm();
      if (d < 1e-9) continue;
      const double u = v_lim.dot(to / d);
      const double s = d - q.boundary - u * dt;  // the command's clearance after this step
      if (u > 0 && (s <= 0 || u * u > 2.0 * params_.max_acceleration_m_s2 * s)) {
        can_stop = false;
        break;
      }
    }
    v_new = can_stop ? v_lim : v_gov;
  }
  Eigen::Vector3d p_new = p_ + 0.5 * (v_ + v_new) * dt;  // exact for constant acceleration over the step
  out.limited = !hold && ((v_target - v_wanted).norm() > 1e-9 || (dv - (v_target - v_)).norm() > 1e-9);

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

  // The command's position: no motion deeper into the inflated keep-out set. The motion is walked in
  // sub-steps short enough that a long step cannot tunnel through a thin wall.
  if (!near_.empty()) {
    const Eigen::Vector3d total = p_new - p_;
    const double len = total.norm();
    const double c_start = clearance(p_, near_, nullptr);
    if (c_start <= len + params_.inflation_m) {
      const int subs = std::max(1, static_cast<int>(std::ceil(len / std::max(1e-3, 0.5 * params_.inflation_m))));
      Eigen::Vector3d at = p_;
      double c_at = c_start;
      auto allowed = [&](double c_new) { return c_new >= -params_.clearance_tolerance_m || c_new >= c_at; };
      for (int k = 0; k < subs; ++k) {
        Eigen::Vector3d step = total / subs;
        Eigen::Vector3d near;
        const double c_next = clearance(at + step, near_, &near);
        if (!allowed(c_next)) {
          // Remove the part of the step that goes toward the keep-out point; keep the part along it.
          Eigen::Vector3d n = at + step - near;
          if (n.norm() < 1e-9) n = at - near;
          if (n.norm() < 1e-9) break;
          n.normalize();
          const Eigen::Vector3d d = correction_direction(n);
          if (step.dot(n) < 0) step -= step.dot(n) * d;
          if (v_new.dot(n) < 0) v_new -= v_new.dot(n) * d;
          out.obstacle_blocked = true;
          const double c_slide = clearance(at + step, near_, nullptr);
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
  }
  out.limited = out.limited || out.geofenced || out.obstacle_blocked || out.governed || out.unmapped;
  out.acceleration = (v_new - v_) / dt;
  p_ = p_new;
  v_ = v_new;
  out.position = p_;
  out.velocity = v_;
  return out;
}

}  // namespace mri::admittance
