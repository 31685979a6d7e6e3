#include "quadrotor.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace mri::sim {

namespace {
Eigen::Vector3d vee(const Eigen::Matrix3d& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

struct Derivative {
  Eigen::Vector3d dp, dv, dw;
  Eigen::Vector4d dq;  // w, x, y, z
};
}  // namespace

Quadrotor::Quadrotor(QuadrotorParams params, QuadrotorState initial) : params_(params), state_(initial) {}

double Quadrotor::yaw() const {
  const Eigen::Vector3d x = state_.attitude * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

// X layout, rotors at (+-l/sqrt2, +-l/sqrt2): front-left and rear-right spin one way, the others the other.
void Quadrotor::wrench(const RotorThrusts& t, double& f, Eigen::Vector3d& tau) const {
  const double d = params_.arm_m / std::sqrt(2.0), c = params_.yaw_torque_per_thrust_m;
  f = t[0] + t[1] + t[2] + t[3];
  tau.x() = d * (t[0] + t[3] - t[1] - t[2]);   // left rotors up: roll right side down (+x)
  tau.y() = d * (t[2] + t[3] - t[0] - t[1]);   // rear rotors up: pitch nose down (+y)
  tau.z() = c * (t[0] + t[2] - t[1] - t[3]);
}

RotorThrusts Quadrotor::control(const TrackingSetpoint& sp, const TrackingGains& k) const {
  const double m = params_.mass_kg, g = params_.gravity_m_s2;
  const Eigen::Matrix3d R = state_.attitude.toRotationMatrix();
  const Eigen::Vector3d ep = state_.position - sp.position, ev = state_.velocity - sp.velocity;
  Eigen::Vector3d F = m * (-k.position.cwiseProduct(ep) - k.velocity.cwiseProduct(ev) + sp.acceleration) +
                      m * g * Eigen::Vector3d::UnitZ();
  // Tilt limit: keep the horizontal part within tan(max_tilt) of the vertical part.
  F.z() = std::max(F.z(), 0.1 * m * g);
  const double h = F.head<2>().norm(), hmax = F.z() * std::tan(k.max_tilt_rad);
  if (h > hmax) F.head<2>() *= hmax / h;
  const Eigen::Vector3d b3 = F.normalized();
  const Eigen::Vector3d b1c(std::cos(sp.yaw_rad), std::sin(sp.yaw_rad), 0);
  const Eigen::Vector3d b2 = b3.cross(b1c).normalized();
  const Eigen::Vector3d b1 = b2.cross(b3);
  Eigen::Matrix3d Rd;
  Rd << b1, b2, b3;
  const Eigen::Vector3d eR = 0.5 * vee(Rd.transpose() * R - R.transpose() * Rd);
  const Eigen::Vector3d ew = state_.angular_velocity;
  const Eigen::Vector3d J = params_.inertia_kg_m2;
  const Eigen::Vector3d w = state_.angular_velocity;
  const double f = F.dot(R.col(2));
  const Eigen::Vector3d tau = -k.attitude.cwiseProduct(eR) - k.angular_rate.cwiseProduct(ew) + w.cross(J.cwiseProduct(w));
  // Invert the mixer, then clamp each rotor to its range.
  const double dd = params_.arm_m / std::sqrt(2.0), c = params_.yaw_torque_per_thrust_m;
  Eigen::Matrix4d A;
  A << 1, 1, 1, 1, dd, -dd, -dd, dd, -dd, -dd, dd, dd, c, -c, c, -c;
  const Eigen::Vector4d t = A.inverse() * Eigen::Vector4d(f, tau.x(), tau.y(), tau.z());
  RotorThrusts out;
  for (int i = 0; i < 4; ++i) out[static_cast<std::size_t>(i)] = std::clamp(t[i], 0.0, params_.max_rotor_thrust_n);
  return out;
}

void Quadrotor::step(const RotorThrusts& in, double dt) {
  RotorThrusts t = in;
  for (auto& x : t) x = std::clamp(x, 0.0, params_.max_rotor_thrust_n);
  double f;
  Eigen::Vector3d tau;
  wrench(t, f, tau);
  const QuadrotorParams& P = params_;
  auto deriv = [&](const QuadrotorState& s) {
    Derivative d;
    const Eigen::Matrix3d R = s.attitude.toRotationMatrix();
    d.dp = s.velocity;
    d.dv = (f * R.col(2) - P.linear_drag_n_s_m * s.velocity) / P.mass_kg - P.gravity_m_s2 * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d w = s.angular_velocity;
    d.dw = (tau - w.cross(P.inertia_kg_m2.cwiseProduct(w))).cwiseQuotient(P.inertia_kg_m2);
    const Eigen::Quaterniond q = s.attitude;
    const Eigen::Quaterniond wq(0, w.x(), w.y(), w.z());
    const Eigen::Quaterniond qd = q * wq;  // q' = 1/2 q (0, w)
    d.dq = 0.5 * Eigen::Vector4d(qd.w(), qd.x(), qd.y(), qd.z());
    return d;
  };
  auto add = [](const QuadrotorState& s, const Derivative& d, double h) {
    QuadrotorState o;
    o.position = s.position + h * d.dp;
    o.velocity = s.velocity + h * d.dv;
    o.angular_velocity = s.angular_velocity + h * d.dw;
    o.attitude = Eigen::Quaterniond(s.attitude.w() + h * d.dq[0], s.attitude.x() + h * d.dq[1],
                                    s.attitude.y() + h * d.dq[2], s.attitude.z() + h * d.dq[3]);
    return o;
  };
  const QuadrotorState s0 = state_;
  const Derivative k1 = deriv(s0), k2 = deriv(add(s0, k1, dt / 2)), k3 = deriv(add(s0, k2, dt / 2)), k4 = deriv(add(s0, k3, dt));
  Derivative sum;
  sum.dp = (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp) / 6;
  sum.dv = (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv) / 6;
  sum.dw = (k1.dw + 2 * k2.dw + 2 * k3.dw + k4.dw) / 6;
  sum.dq = (k1.dq + 2 * k2.dq + 2 * k3.dq + k4.dq) / 6;
  state_ = add(s0, sum, dt);
  state_.attitude.normalize();
  if (state_.position.z() < 0) {  // the floor
    state_.position.z() = 0;
    if (state_.velocity.z() < 0) state_.velocity.z() = 0;
  }
}

}  // namespace mri::sim
