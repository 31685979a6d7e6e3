#include "px4_frames.hpp"

#include <algorithm>
#include <cmath>

namespace mri::px4 {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {
// ENU <-> NED and FLU <-> FRD as matrices (each its own inverse).
const Matrix3d& m_ned_enu() {
  static const Matrix3d m = (Matrix3d() << 0, 1, 0, 1, 0, 0, 0, 0, -1).finished();
  return m;
}
const Matrix3d& m_flu_frd() {
  static const Matrix3d m = Eigen::Vector3d(1, -1, -1).asDiagonal();
  return m;
}
Vector3d finite_or_zero(const Vector3d& v, bool* was_unknown) {
  if (v.allFinite()) return v;
  if (was_unknown) *was_unknown = true;
  return Vector3d::Zero();
}
}  // namespace

Vector3d enu_to_ned(const Vector3d& v) { return {v.y(), v.x(), -v.z()}; }
Vector3d ned_to_enu(const Vector3d& v) { return {v.y(), v.x(), -v.z()}; }
Vector3d flu_to_frd(const Vector3d& v) { return {v.x(), -v.y(), -v.z()}; }
Vector3d frd_to_flu(const Vector3d& v) { return {v.x(), -v.y(), -v.z()}; }

double wrap_pi(double a) {
  if (!std::isfinite(a)) return a;
  a = std::fmod(a + M_PI, 2 * M_PI);
  if (a < 0) a += 2 * M_PI;
  a -= M_PI;
  return a == -M_PI ? M_PI : a;  // (-pi, pi]
}
double yaw_enu_to_ned(double yaw) { return wrap_pi(M_PI / 2 - yaw); }
double yaw_ned_to_enu(double yaw) { return wrap_pi(M_PI / 2 - yaw); }

Quaterniond attitude_enu_flu_to_ned_frd(const Quaterniond& q) {
  return Quaterniond(m_ned_enu() * q.normalized().toRotationMatrix() * m_flu_frd()).normalized();
}
Quaterniond attitude_ned_frd_to_enu_flu(const Quaterniond& q) {
  return Quaterniond(m_ned_enu() * q.normalized().toRotationMatrix() * m_flu_frd()).normalized();
}

NedSetpoint to_ned(const EnuSetpoint& s) {
  NedSetpoint n;
  n.position_m = enu_to_ned(s.position_m);
  n.velocity_m_s = enu_to_ned(s.velocity_m_s);
  n.acceleration_m_s2 = enu_to_ned(s.acceleration_m_s2);
  n.yaw_rad = yaw_enu_to_ned(s.yaw_rad);
  n.yawspeed_rad_s = -s.yaw_rate_rad_s;  // about z down instead of z up
  return n;
}
EnuSetpoint to_enu(const NedSetpoint& n) {
  EnuSetpoint s;
  s.position_m = ned_to_enu(n.position_m);
  s.velocity_m_s = ned_to_enu(n.velocity_m_s);
  s.acceleration_m_s2 = ned_to_enu(n.acceleration_m_s2);
  s.yaw_rad = yaw_ned_to_enu(n.yaw_rad);
  s.yaw_rate_rad_s = -n.yawspeed_rad_s;
  return s;
}

std::optional<EnuOdometry> to_enu(const Px4Odometry& o, std::string* error, bool* velocity_unknown) {
  auto fail = [&](const std::string& why) -> std::optional<EnuOdometry> {
    if (error) *error = why;
    return std::nullopt;
  };
  if (o.pose_frame != Px4Odometry::pose_ned && o.pose_frame != Px4Odometry::pose_frd)
    return fail("pose_frame " + std::to_string(o.pose_frame) + " is neither NED (1) nor FRD (2)");
  if (!o.position_m.allFinite()) return fail("position unknown (NaN)");
  if (!o.q_wxyz.allFinite()) return fail("attitude unknown (NaN)");
  const double norm = o.q_wxyz.norm();
  if (norm < 0.9 || norm > 1.1) return fail("attitude quaternion of norm " + std::to_string(norm) + " is not a rotation");
  const Quaterniond q_ned_frd(o.q_wxyz[0], o.q_wxyz[1], o.q_wxyz[2], o.q_wxyz[3]);
  EnuOdometry e;
  e.position_m = ned_to_enu(o.position_m);
  e.attitude = attitude_ned_frd_to_enu_flu(q_ned_frd);
  switch (o.velocity_frame) {
    case Px4Odometry::velocity_ned:
    case Px4Odometry::velocity_frd:
      e.velocity_body_m_s = e.attitude.conjugate() * ned_to_enu(finite_or_zero(o.velocity_m_s, velocity_unknown));
      break;
    case Px4Odometry::velocity_body_frd:
      e.velocity_body_m_s = frd_to_flu(finite_or_zero(o.velocity_m_s, velocity_unknown));
      break;
    default:
      if (velocity_unknown) *velocity_unknown = true;
      e.velocity_body_m_s = Vector3d::Zero();
  }
  e.angular_velocity_body_rad_s = frd_to_flu(finite_or_zero(o.angular_velocity_frd_rad_s, nullptr));
  return e;
}

Px4Odometry to_px4(const EnuOdometry& e) {
  Px4Odometry o;
  o.pose_frame = Px4Odometry::pose_ned;
  o.position_m = enu_to_ned(e.position_m);
  const Quaterniond q = attitude_enu_flu_to_ned_frd(e.attitude);
  o.q_wxyz = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
  o.velocity_frame = Px4Odometry::velocity_ned;
  o.velocity_m_s = enu_to_ned(e.attitude * e.velocity_body_m_s);
  o.angular_velocity_frd_rad_s = flu_to_frd(e.angular_velocity_body_rad_s);
  return o;
}

void TimeSync::update(std::uint64_t px4_us, Nanoseconds local_ns) {
  if (!samples_.empty() && px4_us + 1000000 < last_px4_us_) {  // PX4's clock went back: it rebooted
    samples_.clear();
    ++resets_;
  }
  last_px4_us_ = px4_us;
  samples_.push_back(local_ns - static_cast<Nanoseconds>(px4_us) * 1000);
  while (samples_.size() > window_) samples_.pop_front();
  offset_ns_ = *std::min_element(samples_.begin(), samples_.end());
}

Nanoseconds TimeSync::to_local_ns(std::uint64_t px4_us) const { return static_cast<Nanoseconds>(px4_us) * 1000 + offset_ns_; }

std::uint64_t TimeSync::to_px4_us(Nanoseconds local_ns) const {
  if (!valid()) return 0;
  const Nanoseconds px4_ns = local_ns - offset_ns_;
  return px4_ns > 0 ? static_cast<std::uint64_t>(px4_ns / 1000) : 0;
}

ProofOfLife::ProofOfLife(double setpoint_timeout_s, double period_s)
    : timeout_ns_(static_cast<Nanoseconds>(setpoint_timeout_s * 1e9)), period_ns_(static_cast<Nanoseconds>(period_s * 1e9)) {}

void ProofOfLife::on_setpoint(Nanoseconds now) {
  if (!fresh(now)) stream_start_ = now;
  last_setpoint_ = now;
  any_ = true;
}

bool ProofOfLife::fresh(Nanoseconds now) const { return any_ && now - last_setpoint_ <= timeout_ns_; }

bool ProofOfLife::due(Nanoseconds now) {
  if (!fresh(now)) return false;
  if (sent_any_ && now - last_sent_ < period_ns_) return false;
  last_sent_ = now;
  sent_any_ = true;
  return true;
}

std::optional<Nanoseconds> ProofOfLife::fresh_since(Nanoseconds now) const {
  if (!fresh(now)) return std::nullopt;
  return stream_start_;
}

CommandScheduler::CommandScheduler(double after_s, double period_s, int max_requests)
    : after_ns_(static_cast<Nanoseconds>(after_s * 1e9)), period_ns_(static_cast<Nanoseconds>(period_s * 1e9)), max_(max_requests) {}

bool CommandScheduler::due(bool missing, std::optional<Nanoseconds> stream_since, Nanoseconds now) {
  if (stream_since != stream_) {  // a new stream, or none: start counting again
    stream_ = stream_since;
    sent_ = 0;
  }
  if (!missing || !stream_since || now - *stream_since < after_ns_ || sent_ >= max_) return false;
  if (sent_ > 0 && now - last_ < period_ns_) return false;
  last_ = now;
  ++sent_;
  return true;
}

const char* nav_state_name(std::uint8_t s) {
  switch (s) {
    case 0: return "MANUAL";
    case 1: return "ALTCTL";
    case 2: return "POSCTL";
    case 3: return "AUTO_MISSION";
    case 4: return "AUTO_LOITER";
    case 5: return "AUTO_RTL";
    case 6: return "POSITION_SLOW";
    case 10: return "ACRO";
    case 12: return "DESCEND";
    case 13: return "TERMINATION";
    case 14: return "OFFBOARD";
    case 15: return "STAB";
    case 17: return "AUTO_TAKEOFF";
    case 18: return "AUTO_LAND";
    case 19: return "AUTO_FOLLOW_TARGET";
    case 20: return "AUTO_PRECLAND";
    case 21: return "ORBIT";
    case 22: return "AUTO_VTOL_TAKEOFF";
    default: return s >= 23 && s <= 30 ? "EXTERNAL" : "UNKNOWN";
  }
}

}  // namespace mri::px4
