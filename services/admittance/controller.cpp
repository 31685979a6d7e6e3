#include "controller.hpp"

#include <algorithm>
#include <cmath>

namespace mri::admittance {

const char* to_string(HoldReason r) {
  switch (r) {
    case HoldReason::none: return "none";
    case HoldReason::odometry_stale: return "odometry stale";
    case HoldReason::force_liveliness_lost: return "user force liveliness lost";
    case HoldReason::force_deadline_missed: return "user force deadline missed";
    case HoldReason::no_odometry: return "no odometry yet";
    case HoldReason::no_force: return "no user force yet";
  }
  return "?";
}

Controller::Controller(ControllerParams params)
    : params_(std::move(params)),
      configured_damping_(params_.damping_function),
      safety_([this] {
        SafetyParams s = params_.safety;
        s.hold_altitude = s.hold_altitude || params_.fixed_altitude;  // the mode holds the height, so does the filter
        return s;
      }()),
      field_(params_.repulsion) {
  keep_.occupied = std::make_shared<std::vector<float>>();
  keep_.unknown = keep_.occupied;
}

void Controller::on_odometry(const OdometryInput& o) { odometry_ = o; }

void Controller::on_force(const ForceInput& f) {
  ForceInput g = f;
  const double n = g.force_n.norm();
  if (n > params_.max_user_force_n) g.force_n *= params_.max_user_force_n / n;
  force_ = g;
}

void Controller::on_force_liveliness(bool alive) { force_alive_ = alive; }

void Controller::on_local_map(std::shared_ptr<const std::vector<float>> voxels, double voxel_edge_m,
                              std::shared_ptr<const std::vector<float>> unknown, double unknown_edge_m) {
  keep_.occupied = voxels ? std::move(voxels) : std::make_shared<std::vector<float>>();
  keep_.occupied_edge_m = voxel_edge_m;
  keep_.unknown = unknown ? std::move(unknown) : std::make_shared<std::vector<float>>();
  keep_.unknown_edge_m = unknown_edge_m;
  keep_.mapped = true;
}

void Controller::on_path(std::vector<Eigen::Vector3d> points, Nanoseconds stamp_ns) {
  const Eigen::Vector3d drone = odometry_ ? odometry_->position : safety_.position();
  path_.set_path(std::move(points), drone);
  path_stamp_ns_ = stamp_ns;
  if (!path_.active()) path_.clear();
  blend_requested_ = true;
}

void Controller::on_mode(Mode requested, std::optional<DampingFunction> fn) {
  requested_ = requested;
  params_.damping_function = fn.value_or(configured_damping_);
}

void Controller::on_goal_finished(Nanoseconds stamp_ns) { finished_stamp_ns_ = std::max(finished_stamp_ns_, stamp_ns); }

HoldReason Controller::hold_reason(Nanoseconds now) const {
  if (!odometry_) return HoldReason::no_odometry;
  if (now - odometry_->received_ns > static_cast<Nanoseconds>(params_.odometry_timeout_s * 1e9))
    return HoldReason::odometry_stale;
  if (!force_) return HoldReason::no_force;
  if (!force_alive_) return HoldReason::force_liveliness_lost;
  if (now - force_->received_ns > static_cast<Nanoseconds>(params_.force_timeout_s * 1e9))
    return HoldReason::force_deadline_missed;
  // Resume only on a force sample that arrived after the hold began.
  if (hold_ != HoldReason::none && hold_ != HoldReason::no_odometry && force_->received_ns <= hold_since_ns_)
    return hold_;
  return HoldReason::none;
}

void Controller::blend(Nanoseconds now, Eigen::Vector3d& p_r, Eigen::Vector3d& v_r) {
  if (blend_requested_) {
    blend_offset_ = last_reference_ - p_r;
    blend_start_ns_ = now;
    blend_requested_ = false;
  }
  const double T = params_.handover_s;
  const double u = T > 0 ? static_cast<double>(now - blend_start_ns_) * 1e-9 / T : 1.0;
  if (u >= 1.0 || blend_offset_.isZero()) return;
  // Smoothstep from 1 to 0: w = 1 - (3u^2 - 2u^3), dw/dt = -6u(1 - u) / T.
  const double w = 1.0 - u * u * (3.0 - 2.0 * u);
  const double dw = -6.0 * u * (1.0 - u) / T;
  p_r += w * blend_offset_;
  v_r += dw * blend_offset_;
}

void Controller::rebase(const Eigen::Vector3d& p_r, const Eigen::Vector3d& v_r) {
  for (int i = 0; i < 3; ++i) {
    axes_[i].x = safety_.position()[i] - p_r[i];
    axes_[i].v = safety_.velocity()[i] - v_r[i];
  }
}

ControllerOutput Controller::step(Nanoseconds now, double dt) {
  ControllerOutput out;
  if (!odometry_) {
    out.hold = HoldReason::no_odometry;
    return out;
  }
  if (!initialised_) {
    safety_.reset(odometry_->position);
    last_reference_ = odometry_->position;
    marker_ = odometry_->position;
    yaw_rad_ = odometry_->yaw_rad;
    initialised_ = true;
  }
  const HoldReason hold = hold_reason(now);
  if (hold != hold_) {
    if (hold != HoldReason::none && hold_ == HoldReason::none) hold_since_ns_ = now;
    if (hold == HoldReason::none) {
      // Resume from where the hold stopped: no perturbation, the reference blends from here.
      for (auto& a : axes_) a = AxisState{};
      last_reference_ = safety_.position();
      blend_requested_ = true;
    }
    hold_ = hold;
  }
  out.hold = hold_;
  out.yaw_rad = yaw_rad_;
  out.publish_setpoint = true;
  const Eigen::Vector3d drone = odometry_->position;

  if (hold_ != HoldReason::none) {
    const SafetyOutput s = safety_.step(safety_.position(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                        odometry_->position, odometry_->velocity, keep_, dt, true);
    out.unmapped = s.unmapped;
    out.vehicle_clearance_m = s.vehicle_clearance_m;
    out.position = s.position;
    out.velocity = s.velocity;
    out.acceleration = s.acceleration;
    out.reference = last_reference_;
    out.mode = mode_;
    out.segment_index = path_.active() ? path_.segment_index() : 0;
    out.safety_limited = s.limited;
    return out;
  }

  // Mode: APVI only with a usable path; any change re-bases the perturbation so p_c does not step.
  const Mode mode = (requested_ == Mode::apvi && path_usable()) ? Mode::apvi : Mode::fpvi;
  if (mode != mode_) {
    mode_ = mode;
    blend_requested_ = true;
  }
  marker_ = force_->marker_position;
  out.force_stamp_ns = force_->stamp_ns;
  const Eigen::Vector3d f_usr = force_->active ? force_->force_n : Eigen::Vector3d::Zero();
  if (params_.yaw_follows_pull && f_usr.head<2>().norm() > params_.yaw_min_force_n) {
    double error = std::atan2(f_usr.y(), f_usr.x()) - yaw_rad_;
    error = std::remainder(error, 2.0 * M_PI);  // the short way round, in [-pi, pi]
    const double turn = std::clamp(error, -params_.yaw_rate_rad_s * dt, params_.yaw_rate_rad_s * dt);
    yaw_rad_ = std::remainder(yaw_rad_ + turn, 2.0 * M_PI);
    out.yaw_rad = yaw_rad_;
    out.yaw_rate_rad_s = turn / dt;
  }

  Eigen::Vector3d p_r, v_r, l = Eigen::Vector3d::Zero();
  if (mode_ == Mode::apvi) {
    const std::size_t before = path_.segment_index();
    path_.advance(drone, params_.segment_advance_radius_m, params_.segment_advance_max_offset_m);
    if (path_.segment_index() != before) blend_requested_ = true;
    p_r = path_.reference(marker_).point;
    v_r = path_.reference_velocity(marker_, force_->marker_velocity);
    l = path_.direction();
  } else {
    p_r = marker_;
    v_r = force_->marker_velocity;
  }
  if (params_.fixed_altitude) {
    p_r.z() = params_.altitude_m;
    v_r.z() = 0;
  }
  blend(now, p_r, v_r);

  RepulsionResult rep;
  if (mode_ == Mode::fpvi || params_.repulsion_in_apvi) rep = field_.compute(drone, *keep_.occupied);
  Eigen::Vector3d f_v = f_usr + rep.force_n;
  if (params_.fixed_altitude) f_v.z() = 0;

  Eigen::Vector3d damping;
  double theta = 0;
  if (mode_ == Mode::apvi) {
    theta = force_angle(l, f_v);
    for (int i = 0; i < 3; ++i)
      damping[i] = mri::admittance::damping(params_.damping_function, theta, params_.apvi_damping_min_kg_s[i],
                                            params_.apvi_damping_max_kg_s[i]);
  } else {
    damping = params_.fpvi_damping_kg_s;
  }

  Eigen::Vector3d p_des, v_des, a_des;
  for (int i = 0; i < 3; ++i) {
    const AxisParams ap{params_.mass_kg[i], damping[i], params_.stiffness_kg_s2[i]};
    axes_[i] = step_exact(axes_[i], ap, f_v[i], dt);
    p_des[i] = p_r[i] + axes_[i].x;
    v_des[i] = v_r[i] + axes_[i].v;
    // M x'' = F - D x' - K x at the end of the step (the reference is taken as unaccelerated).
    a_des[i] = (f_v[i] - damping[i] * axes_[i].v - params_.stiffness_kg_s2[i] * axes_[i].x) / params_.mass_kg[i];
  }
  const SafetyOutput s = safety_.step(p_des, v_des, a_des, drone, odometry_->velocity, keep_, dt, false);
  // Anti-windup where the command was held back by a position constraint (geofence, obstacle): the
  // admittance continues from what was commanded. Speed and acceleration limits only delay the
  // output; re-basing on them would feed the lag into the perturbation, which rings at low damping.
  if (s.geofenced || s.obstacle_blocked || s.governed || s.unmapped) rebase(p_r, v_r);

  last_reference_ = p_r;
  out.position = s.position;
  out.velocity = s.velocity;
  out.acceleration = s.acceleration;
  out.reference = p_r;
  out.user_force = f_usr;
  out.repulsive_force = rep.force_n;
  out.virtual_force = f_v;
  out.damping = damping;
  out.theta_rad = theta;
  out.mode = mode_;
  out.segment_index = path_.active() ? path_.segment_index() : 0;
  out.safety_limited = s.limited;
  out.safety_governed = s.governed;
  out.unmapped = s.unmapped;
  out.vehicle_clearance_m = s.vehicle_clearance_m;
  return out;
}

}  // namespace mri::admittance
