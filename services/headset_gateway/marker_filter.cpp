#include "marker_filter.hpp"

#include <Eigen/Dense>

namespace mri::gateway {

namespace {
Eigen::Matrix3d transition(double dt) {
  Eigen::Matrix3d F;
  F << 1, dt, 0.5 * dt * dt, 0, 1, dt, 0, 0, 1;
  return F;
}
Eigen::Matrix3d process_noise(double dt, double q) {
  const double d2 = dt * dt, d3 = d2 * dt, d4 = d3 * dt, d5 = d4 * dt;
  Eigen::Matrix3d Q;
  Q << d5 / 20, d4 / 8, d3 / 6, d4 / 8, d3 / 3, d2 / 2, d3 / 6, d2 / 2, dt;
  return Q * q;
}
}  // namespace

void MarkerFilter::update(const Eigen::Vector3d& z, double t) {
  if (!initialised_ || t - t_ > params_.max_dt_s || t < t_) {
    x_.setZero();
    x_.row(0) = z.transpose();
    const double s2 = params_.measurement_sigma_m * params_.measurement_sigma_m;
    P_ = Eigen::Vector3d(s2, 1.0, 10.0).asDiagonal();
    t_ = t;
    initialised_ = true;
    return;
  }
  const double dt = t - t_;
  const Eigen::Matrix3d F = transition(dt);
  x_ = F * x_;
  P_ = F * P_ * F.transpose() + process_noise(dt, params_.jerk_density);
  // H = [1 0 0]: scalar innovation per axis, gain shared by the axes.
  const double S = P_(0, 0) + params_.measurement_sigma_m * params_.measurement_sigma_m;
  const Eigen::Vector3d K = P_.col(0) / S;
  const Eigen::RowVector3d innovation = z.transpose() - x_.row(0);
  x_ += K * innovation;
  P_ = (Eigen::Matrix3d::Identity() - K * Eigen::RowVector3d(1, 0, 0)) * P_;
  t_ = t;
}

Eigen::Vector3d MarkerFilter::position(double t) const {
  const double dt = std::max(0.0, t - t_);
  return (x_.row(0) + dt * x_.row(1) + 0.5 * dt * dt * x_.row(2)).transpose();
}

Eigen::Vector3d MarkerFilter::velocity(double t) const {
  const double dt = std::max(0.0, t - t_);
  return (x_.row(1) + dt * x_.row(2)).transpose();
}

Eigen::Vector3d user_force(const Eigen::Vector3d& pu, const Eigen::Vector3d& vu, const Eigen::Vector3d& p,
                           const Eigen::Vector3d& v, const UserForceParams& k) {
  Eigen::Vector3d f = k.stiffness_n_m.cwiseProduct(pu - p) + k.damping_n_s_m.cwiseProduct(vu - v);
  const double n = f.norm();
  if (n > k.max_force_n) f *= k.max_force_n / n;
  return f;
}

}  // namespace mri::gateway
