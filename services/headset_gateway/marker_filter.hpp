// A linear Kalman filter with a constant-acceleration model per axis, for the interaction marker.
//
// State per axis [p, v, a]; the acceleration is driven by white jerk of spectral density q
// (m^2/s^5), the measurement is the marker position with standard deviation sigma (m).
#pragma once

#include <Eigen/Core>

namespace mri::gateway {

struct MarkerFilterParams {
  double jerk_density = 50.0;          // q, m^2/s^5
  double measurement_sigma_m = 0.005;  // headset hand tracking noise
  double max_dt_s = 0.5;               // a longer gap restarts the filter at the measurement
};

class MarkerFilter {
 public:
  explicit MarkerFilter(MarkerFilterParams params = {}) : params_(params) {}

  // A measurement z (m, in W) at time t (s). The first one, or one after a long gap, initialises.
  void update(const Eigen::Vector3d& z, double t_s);
  // The estimate predicted to time t (no change to the filter).
  Eigen::Vector3d position(double t_s) const;
  Eigen::Vector3d velocity(double t_s) const;
  bool initialised() const { return initialised_; }
  void reset() { initialised_ = false; }
  // Position variance of one axis (m^2), for tests and diagnostics.
  double position_variance() const { return P_(0, 0); }

 private:
  MarkerFilterParams params_;
  bool initialised_ = false;
  double t_ = 0;
  Eigen::Matrix<double, 3, 3> x_ = Eigen::Matrix<double, 3, 3>::Zero();  // columns: axes; rows: p, v, a
  Eigen::Matrix3d P_ = Eigen::Matrix3d::Zero();  // the same covariance for every axis (same model, same noise)
};

struct UserForceParams {
  Eigen::Vector3d stiffness_n_m{30, 30, 30};   // K_p
  Eigen::Vector3d damping_n_s_m{8, 8, 8};      // K_d
  double max_force_n = 40;
};

// F_usr = K_p (p_u - p) + K_d (v_u - v): a spring-damper that pulls the drone toward the marker, scaled
// down to max_force_n.
Eigen::Vector3d user_force(const Eigen::Vector3d& marker_p, const Eigen::Vector3d& marker_v, const Eigen::Vector3d& drone_p,
                           const Eigen::Vector3d& drone_v, const UserForceParams& params);

}  // namespace mri::gateway
