// A quadrotor: rigid-body 6-DoF dynamics with four rotors whose thrusts are limited, and a geometric
// tracking controller on SO(3) (Lee, Leok and McClamroch, 2010) that follows a setpoint (position,
// velocity, acceleration, yaw). Time steps are passed in; nothing reads a clock.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

namespace mri::sim {

struct QuadrotorParams {
  double mass_kg = 1.0;
  Eigen::Vector3d inertia_kg_m2{0.01, 0.01, 0.018};  // diagonal of J in B
  double arm_m = 0.17;                               // rotor distance from the centre (X layout)
  double max_rotor_thrust_n = 6.0;                   // per rotor: 2.4 x the hover thrust in all
  double yaw_torque_per_thrust_m = 0.016;            // rotor drag torque / thrust
  double linear_drag_n_s_m = 0.05;
  double gravity_m_s2 = 9.81;
};

struct QuadrotorState {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m, W
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s, W
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // B -> W
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();    // rad/s, B
};

struct TrackingGains {
  Eigen::Vector3d position{6.0, 6.0, 8.0};      // k_p, N/m per kg
  Eigen::Vector3d velocity{4.0, 4.0, 5.0};      // k_v, N s/m per kg
  Eigen::Vector3d attitude{0.8, 0.8, 0.3};      // k_R, N m / rad
  Eigen::Vector3d angular_rate{0.12, 0.12, 0.08};  // k_w, N m s / rad
  double max_tilt_rad = 0.6;
};

struct TrackingSetpoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
  double yaw_rad = 0;
};

using RotorThrusts = std::array<double, 4>;  // N: front-left, front-right, rear-right, rear-left

class Quadrotor {
 public:
  explicit Quadrotor(QuadrotorParams params = {}, QuadrotorState initial = {});

  // The rotor thrusts the controller asks for (already within the limits).
  RotorThrusts control(const TrackingSetpoint& setpoint, const TrackingGains& gains) const;
  // Advances the body by dt under the given thrusts (clamped to the limits), RK4. A body on the
  // ground (z = 0, moving down) is held there.
  void step(const RotorThrusts& thrusts, double dt_s);

  const QuadrotorState& state() const { return state_; }
  void set_state(const QuadrotorState& s) { state_ = s; }
  const QuadrotorParams& params() const { return params_; }
  double yaw() const;
  // Collective thrust and body torques of a set of rotor thrusts.
  void wrench(const RotorThrusts& thrusts, double& thrust_n, Eigen::Vector3d& torque_n_m) const;

 private:
  QuadrotorParams params_;
  QuadrotorState state_;
};

}  // namespace mri::sim
