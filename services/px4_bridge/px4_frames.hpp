// PX4's frames and the pipeline's, and the rules of PX4's offboard interface. No DDS, no clock:
// times come in as arguments.
//
// Frames. The pipeline is ROS's: world W is ENU (x east, y north, z up), body B is FLU (x forward,
// y left, z up). PX4 is aviation's: local NED (x north, y east, z down) and body FRD (x forward,
// y right, z down).
//   vector ENU <-> NED: (x, y, z) -> (y, x, -z)            (the same map both ways)
//   vector FLU <-> FRD: (x, y, z) -> (x, -y, -z)           (the same map both ways)
//   yaw    ENU <-> NED: psi -> pi/2 - psi, wrapped to (-pi, pi]
//   attitude: R_ned_frd = M_ned_enu * R_enu_flu * M_flu_frd, with M the two maps above (both proper
//   rotations: pi about (1, 1, 0)/sqrt(2), and pi about x).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include "clock/clock.hpp"  // Nanoseconds

namespace mri::px4 {

Eigen::Vector3d enu_to_ned(const Eigen::Vector3d& v);
Eigen::Vector3d ned_to_enu(const Eigen::Vector3d& v);
Eigen::Vector3d flu_to_frd(const Eigen::Vector3d& v);
Eigen::Vector3d frd_to_flu(const Eigen::Vector3d& v);
// Wraps an angle to (-pi, pi].
double wrap_pi(double angle_rad);
double yaw_enu_to_ned(double yaw_enu_rad);
double yaw_ned_to_enu(double yaw_ned_rad);
// Body-to-world attitudes.
Eigen::Quaterniond attitude_enu_flu_to_ned_frd(const Eigen::Quaterniond& q_enu_flu);
Eigen::Quaterniond attitude_ned_frd_to_enu_flu(const Eigen::Quaterniond& q_ned_frd);

// A setpoint of the pipeline (control/setpoint): ENU world.
struct EnuSetpoint {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration_m_s2 = Eigen::Vector3d::Zero();
  double yaw_rad = 0;
  double yaw_rate_rad_s = 0;
};
// The same in PX4's TrajectorySetpoint terms: NED, yaw from north, yawspeed about NED's z (down).
struct NedSetpoint {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration_m_s2 = Eigen::Vector3d::Zero();
  double yaw_rad = 0;
  double yawspeed_rad_s = 0;
};
NedSetpoint to_ned(const EnuSetpoint& s);
EnuSetpoint to_enu(const NedSetpoint& s);

// PX4's VehicleOdometry, as numbers (frame codes as in px4_msgs).
struct Px4Odometry {
  enum PoseFrame : std::uint8_t { pose_unknown = 0, pose_ned = 1, pose_frd = 2 };
  enum VelocityFrame : std::uint8_t { velocity_unknown = 0, velocity_ned = 1, velocity_frd = 2, velocity_body_frd = 3 };
  std::uint8_t pose_frame = pose_ned;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector4d q_wxyz{1, 0, 0, 0};  // FRD body to the pose frame
  std::uint8_t velocity_frame = velocity_ned;
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity_frd_rad_s = Eigen::Vector3d::Zero();
};
// The pipeline's robot/odometry: pose in W (ENU), twist in B (FLU), as nav_msgs has them.
struct EnuOdometry {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // FLU body to ENU world
  Eigen::Vector3d velocity_body_m_s = Eigen::Vector3d::Zero();   // FLU
  Eigen::Vector3d angular_velocity_body_rad_s = Eigen::Vector3d::Zero();  // FLU
};
// Converts PX4 odometry. A world FRD pose frame (arbitrary heading) is taken as NED: the pipeline's
// world is whatever frame the autopilot estimates in. Returns nothing, with the reason in `error`, when
// the position or the attitude is unknown (NaN), the attitude is not a rotation, or a frame code is
// unknown. Unknown velocity (NaN) becomes zero and sets `velocity_unknown`.
std::optional<EnuOdometry> to_enu(const Px4Odometry& o, std::string* error, bool* velocity_unknown = nullptr);
Px4Odometry to_px4(const EnuOdometry& o);

// Maps PX4's clock (microseconds since its boot) to the pipeline's (nanoseconds of the shared epoch).
// Each sample pairs a PX4 timestamp with the local time it arrived; the offset is the smallest
// arrival-minus-stamp of the window, because transport only ever adds delay. A PX4 clock that jumps
// back by more than a second (a reboot) starts the window again.
class TimeSync {
 public:
  explicit TimeSync(std::size_t window = 200) : window_(window) {}
  void update(std::uint64_t px4_us, Nanoseconds local_ns);
  bool valid() const { return !samples_.empty(); }
  Nanoseconds offset_ns() const { return offset_ns_; }  // local - px4
  Nanoseconds to_local_ns(std::uint64_t px4_us) const;
  // PX4 time for a local time; 0 (PX4's "not set") before the first sample.
  std::uint64_t to_px4_us(Nanoseconds local_ns) const;
  int resets() const { return resets_; }

 private:
  std::size_t window_;
  std::deque<Nanoseconds> samples_;  // arrival - stamp, ns
  std::uint64_t last_px4_us_ = 0;
  Nanoseconds offset_ns_ = 0;
  int resets_ = 0;
};

// PX4 stays in offboard only while OffboardControlMode keeps coming (at least 2 Hz, COM_OF_LOSS_T).
// The bridge sends it only while the pipeline's setpoints are fresh, so when they stop, PX4's own
// fail-safe acts instead of PX4 flying the last setpoint for ever.
class ProofOfLife {
 public:
  ProofOfLife(double setpoint_timeout_s, double period_s);
  void on_setpoint(Nanoseconds now);
  // Setpoints arrived within the timeout.
  bool fresh(Nanoseconds now) const;
  // True when a proof of life should go out now (fresh, and a period since the last one); it then
  // counts as sent.
  bool due(Nanoseconds now);
  // Since when setpoints have been fresh without a gap (for "stream first, then switch to offboard").
  std::optional<Nanoseconds> fresh_since(Nanoseconds now) const;

 private:
  Nanoseconds timeout_ns_, period_ns_;
  Nanoseconds last_setpoint_ = 0, last_sent_ = 0, stream_start_ = 0;
  bool any_ = false, sent_any_ = false;
};

// When to ask PX4 for a state (offboard, armed) that the pilot has not set: PX4 accepts offboard
// only once setpoints stream, so the first request waits `after_s` into a stream of fresh
// setpoints, then repeats every `period_s` while the state is still missing, at most `max_requests`
// times per stream. A new stream (after the setpoints stopped) gets new attempts.
class CommandScheduler {
 public:
  CommandScheduler(double after_s, double period_s, int max_requests);
  // missing: the state is wanted and PX4 does not report it; stream_since: start of the current
  // stream of fresh setpoints, nothing when they are not fresh. True: send the command now.
  bool due(bool missing, std::optional<Nanoseconds> stream_since, Nanoseconds now);
  int sent() const { return sent_; }

 private:
  Nanoseconds after_ns_, period_ns_;
  int max_;
  int sent_ = 0;
  Nanoseconds last_ = 0;
  std::optional<Nanoseconds> stream_;
};

// PX4 v1.16's numbers, which its uXRCE-DDS client puts on the wire (px4_wire.hpp checks them against
// the IDL). DO_SET_MODE takes param1 1 (custom mode), the main mode as param2 and AUTO's sub mode as
// param3.
inline constexpr float kPx4MainModeAuto = 4;
inline constexpr float kPx4MainModeOffboard = 6;
inline constexpr float kPx4AutoSubModeLoiter = 3;
inline constexpr std::uint32_t kCmdDoSetMode = 176;
inline constexpr std::uint32_t kCmdNavLand = 21;
inline constexpr std::uint32_t kCmdArmDisarm = 400;
inline constexpr std::uint8_t kNavStateAutoLoiter = 4;
inline constexpr std::uint8_t kNavStateOffboard = 14;
inline constexpr std::uint8_t kNavStateAutoLand = 18;
inline constexpr std::uint8_t kArmingStateDisarmed = 1;
inline constexpr std::uint8_t kArmingStateArmed = 2;

// PX4 navigation state name, for logs and diagnostics.
const char* nav_state_name(std::uint8_t nav_state);

}  // namespace mri::px4
