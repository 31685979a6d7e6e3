// PX4's frames, clock mapping and offboard rules. Every expected number is worked out by hand from
// the definitions in px4_frames.hpp (ENU/FLU against NED/FRD).
#include <gtest/gtest.h>

#include <cmath>

#include "bridge_config.hpp"
#include "px4_frames.hpp"

using namespace mri::px4;
using mri::Nanoseconds;
using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {
constexpr double kPi = M_PI;
constexpr double kS = 0.70710678118654752;  // sin(pi/4)

Quaterniond yaw_pitch_roll(double yaw, double pitch, double roll) {
  return Quaterniond(AngleAxisd(yaw, Vector3d::UnitZ()) * AngleAxisd(pitch, Vector3d::UnitY()) * AngleAxisd(roll, Vector3d::UnitX()));
}
// Same rotation (q and -q are one rotation).
void expect_same_rotation(const Quaterniond& a, const Quaterniond& b) {
  EXPECT_NEAR(std::abs(a.dot(b)), 1.0, 1e-9) << "a = " << a.coeffs().transpose() << ", b = " << b.coeffs().transpose();
}
void expect_vec(const Vector3d& v, double x, double y, double z) {
  EXPECT_NEAR(v.x(), x, 1e-9);
  EXPECT_NEAR(v.y(), y, 1e-9);
  EXPECT_NEAR(v.z(), z, 1e-9);
}
Nanoseconds s(double seconds) { return static_cast<Nanoseconds>(seconds * 1e9); }
}  // namespace

TEST(Px4Frames, VectorsSwapHorizontalAxesAndFlipVertical) {
  expect_vec(enu_to_ned({1, 2, 3}), 2, 1, -3);    // 1 m east, 2 m north, 3 m up = 2 north, 1 east, -3 down
  expect_vec(ned_to_enu({2, 1, -3}), 1, 2, 3);
  expect_vec(flu_to_frd({1, 2, 3}), 1, -2, -3);   // left is minus right, up is minus down
  expect_vec(frd_to_flu({1, -2, -3}), 1, 2, 3);
}

TEST(Px4Frames, WrapPiIsHalfOpen) {
  EXPECT_DOUBLE_EQ(wrap_pi(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_pi(-kPi), kPi);
  EXPECT_NEAR(wrap_pi(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_pi(-1.5 * kPi), 0.5 * kPi, 1e-12);
  EXPECT_NEAR(wrap_pi(0.25), 0.25, 1e-15);
}

TEST(Px4Frames, YawIsMeasuredFromNorthClockwiseInNed) {
  EXPECT_NEAR(yaw_enu_to_ned(0), kPi / 2, 1e-12);          // facing east
  EXPECT_NEAR(yaw_enu_to_ned(kPi / 2), 0, 1e-12);          // facing north
  EXPECT_NEAR(yaw_enu_to_ned(kPi), -kPi / 2, 1e-12);       // facing west
  EXPECT_NEAR(yaw_enu_to_ned(-kPi / 2), kPi, 1e-12);       // facing south: pi/2 + pi/2 = pi
  // Near +-pi in ENU (facing almost west): pi/2 - (pi - 0.01) = -1.5607963; pi/2 + pi - 0.01 wraps to -1.5807963.
  EXPECT_NEAR(yaw_enu_to_ned(kPi - 0.01), -1.5607963267948966, 1e-12);
  EXPECT_NEAR(yaw_enu_to_ned(-kPi + 0.01), -1.5807963267948966, 1e-12);
  // Near +-pi in NED (facing almost south): the same arithmetic the other way.
  EXPECT_NEAR(yaw_ned_to_enu(kPi - 0.01), -1.5607963267948966, 1e-12);
  EXPECT_NEAR(yaw_ned_to_enu(-kPi + 0.01), -1.5807963267948966, 1e-12);
  // 3.1 rad ENU: pi/2 - 3.1 = -1.5292037; -3.1 rad: pi/2 + 3.1 = 4.6707963 -> -1.6123890.
  EXPECT_NEAR(yaw_enu_to_ned(3.1), -1.5292036732051034, 1e-12);
  EXPECT_NEAR(yaw_enu_to_ned(-3.1), -1.6123889803846897, 1e-12);
  for (double y = -3.14; y <= 3.14; y += 0.01) EXPECT_NEAR(yaw_ned_to_enu(yaw_enu_to_ned(y)), y, 1e-12);
}

TEST(Px4Frames, AttitudeOfLevelHeadings) {
  // Level, facing east (ENU identity) = NED yaw +pi/2: (cos pi/4, 0, 0, sin pi/4).
  expect_same_rotation(attitude_enu_flu_to_ned_frd(Quaterniond::Identity()), Quaterniond(kS, 0, 0, kS));
  // Facing north = NED identity.
  expect_same_rotation(attitude_enu_flu_to_ned_frd(yaw_pitch_roll(kPi / 2, 0, 0)), Quaterniond::Identity());
  // Facing west = NED yaw -pi/2.
  expect_same_rotation(attitude_enu_flu_to_ned_frd(yaw_pitch_roll(kPi, 0, 0)), Quaterniond(kS, 0, 0, -kS));
  // Facing south = NED yaw pi: (0, 0, 0, 1).
  expect_same_rotation(attitude_enu_flu_to_ned_frd(yaw_pitch_roll(-kPi / 2, 0, 0)), Quaterniond(0, 0, 0, 1));
  // Near +-pi: ENU yaw pi - 0.01 and -pi + 0.01 are 0.02 rad apart, and so are their NED images.
  const Quaterniond a = attitude_enu_flu_to_ned_frd(yaw_pitch_roll(kPi - 0.01, 0, 0));
  const Quaterniond b = attitude_enu_flu_to_ned_frd(yaw_pitch_roll(-kPi + 0.01, 0, 0));
  expect_same_rotation(a, Quaterniond(AngleAxisd(-1.5607963267948966, Vector3d::UnitZ())));
  expect_same_rotation(b, Quaterniond(AngleAxisd(-1.5807963267948966, Vector3d::UnitZ())));
  EXPECT_NEAR(a.angularDistance(b), 0.02, 1e-9);
}

TEST(Px4Frames, RollKeepsItsSignAndPitchFlipsIt) {
  // FLU roll +phi lifts the left wing; FRD roll +phi drops the right wing: the same motion.
  // FLU pitch +theta (about the left axis) drops the nose; FRD pitch +theta (about the right axis)
  // lifts it: FLU +theta is FRD -theta.
  const double phi = 0.2, theta = 0.3;
  expect_same_rotation(attitude_enu_flu_to_ned_frd(yaw_pitch_roll(0, 0, phi)), yaw_pitch_roll(kPi / 2, 0, phi));
  expect_same_rotation(attitude_enu_flu_to_ned_frd(yaw_pitch_roll(0, theta, 0)), yaw_pitch_roll(kPi / 2, -theta, 0));
  // Facing north, pitched and rolled: yaw 0 in NED, roll +phi, pitch -theta.
  expect_same_rotation(attitude_enu_flu_to_ned_frd(yaw_pitch_roll(kPi / 2, theta, phi)), yaw_pitch_roll(0, -theta, phi));
  // The nose vector: FLU pitch +0.3 facing east puts the nose at (cos 0.3, 0, -sin 0.3) ENU, which is
  // (0, cos 0.3, sin 0.3) NED (down is positive).
  const Vector3d nose_ned = attitude_enu_flu_to_ned_frd(yaw_pitch_roll(0, theta, 0)) * Vector3d::UnitX();
  expect_vec(nose_ned, 0, std::cos(theta), std::sin(theta));
}

TEST(Px4Frames, AttitudeRoundTrip) {
  for (double yaw : {-3.1, -1.0, 0.0, 0.7, 3.1})
    for (double pitch : {-0.5, 0.0, 0.4})
      for (double roll : {-0.6, 0.0, 0.3}) {
        const Quaterniond q = yaw_pitch_roll(yaw, pitch, roll);
        expect_same_rotation(attitude_ned_frd_to_enu_flu(attitude_enu_flu_to_ned_frd(q)), q);
      }
}

TEST(Px4Frames, SetpointToNed) {
  EnuSetpoint e;
  e.position_m = {1, 2, 3};
  e.velocity_m_s = {0.5, -0.5, 0.2};
  e.acceleration_m_s2 = {0.1, 0.2, -0.3};
  e.yaw_rad = 0.3;
  e.yaw_rate_rad_s = 0.4;  // counter-clockwise seen from above
  const NedSetpoint n = to_ned(e);
  expect_vec(n.position_m, 2, 1, -3);
  expect_vec(n.velocity_m_s, -0.5, 0.5, -0.2);
  expect_vec(n.acceleration_m_s2, 0.2, 0.1, 0.3);
  EXPECT_NEAR(n.yaw_rad, kPi / 2 - 0.3, 1e-12);
  EXPECT_NEAR(n.yawspeed_rad_s, -0.4, 1e-12);  // about z down: the same turn is negative
  const EnuSetpoint back = to_enu(n);
  expect_vec(back.position_m, 1, 2, 3);
  EXPECT_NEAR(back.yaw_rad, 0.3, 1e-12);
  EXPECT_NEAR(back.yaw_rate_rad_s, 0.4, 1e-12);
}

TEST(Px4Frames, OdometryFacingNorthFlyingNorth) {
  Px4Odometry o;
  o.position_m = {2, 1, -3};
  o.q_wxyz = {1, 0, 0, 0};  // facing north, level
  o.velocity_frame = Px4Odometry::velocity_ned;
  o.velocity_m_s = {1, 0, 0.5};  // 1 m/s north, sinking 0.5 m/s
  o.angular_velocity_frd_rad_s = {0.1, 0.2, 0.3};
  std::string why;
  const auto e = to_enu(o, &why);
  ASSERT_TRUE(e) << why;
  expect_vec(e->position_m, 1, 2, 3);
  expect_same_rotation(e->attitude, Quaterniond(kS, 0, 0, kS));  // ENU yaw pi/2
  expect_vec(e->velocity_body_m_s, 1, 0, -0.5);                  // forward, and down is -z in FLU
  expect_vec(e->angular_velocity_body_rad_s, 0.1, -0.2, -0.3);
}

TEST(Px4Frames, OdometryFacingEastFlyingNorthInBodyFrame) {
  Px4Odometry o;
  o.q_wxyz = {kS, 0, 0, kS};  // NED yaw pi/2: facing east
  o.velocity_m_s = {0, -1, 0};  // world NED: east is -1, so 1 m/s west
  std::string why;
  auto e = to_enu(o, &why);
  ASSERT_TRUE(e) << why;
  expect_same_rotation(e->attitude, Quaterniond::Identity());  // facing east in ENU
  expect_vec(e->velocity_body_m_s, -1, 0, 0);                  // west while facing east: backwards
  o.velocity_frame = Px4Odometry::velocity_body_frd;
  o.velocity_m_s = {1, 0.5, -0.2};  // forward, right, up
  e = to_enu(o, &why);
  ASSERT_TRUE(e);
  expect_vec(e->velocity_body_m_s, 1, -0.5, 0.2);
  // And back to PX4.
  const Px4Odometry p = to_px4(*e);
  // Facing east, FLU (1, -0.5, 0.2) is ENU
  // (1, -0.5, 0.2): 1 east, 0.5 south, 0.2 up, which is NED (-0.5, 1, -0.2).
  expect_vec(p.velocity_m_s, -0.5, 1, -0.2);
}

TEST(Px4Frames, OdometryRejectsUnknownPoseAndAttitude) {
  std::string why;
  Px4Odometry o;
  o.position_m.x() = NAN;
  EXPECT_FALSE(to_enu(o, &why));
  EXPECT_EQ(why, "position unknown (NaN)");
  o = Px4Odometry{};
  o.q_wxyz[0] = NAN;
  EXPECT_FALSE(to_enu(o, &why));
  EXPECT_EQ(why, "attitude unknown (NaN)");
  o.q_wxyz = {0, 0, 0, 0};
  EXPECT_FALSE(to_enu(o, &why));
  EXPECT_NE(why.find("is not a rotation"), std::string::npos);
  o = Px4Odometry{};
  o.pose_frame = 7;
  EXPECT_FALSE(to_enu(o, &why));
  EXPECT_EQ(why, "pose_frame 7 is neither NED (1) nor FRD (2)");
  // Unknown velocity is zero, and said so.
  o = Px4Odometry{};
  o.velocity_m_s = {NAN, NAN, NAN};
  bool unknown = false;
  const auto e = to_enu(o, &why, &unknown);
  ASSERT_TRUE(e);
  EXPECT_TRUE(unknown);
  expect_vec(e->velocity_body_m_s, 0, 0, 0);
}

TEST(Px4TimeSync, OffsetIsTheSmallestDelayOfTheWindow) {
  TimeSync sync(3);
  EXPECT_FALSE(sync.valid());
  EXPECT_EQ(sync.to_px4_us(s(5)), 0u);  // PX4's "not set" before any sample
  // arrival = 5 s + stamp + transport delay
  sync.update(1000, 5'001'001'000);  // delay 1000 ns
  sync.update(2000, 5'002'000'500);  // delay 500 ns: the least delayed so far
  sync.update(3000, 5'003'001'000);  // delay 1000 ns
  EXPECT_EQ(sync.offset_ns(), 5'000'000'500);
  EXPECT_EQ(sync.to_local_ns(10'000), 10'000'000 + 5'000'000'500);
  EXPECT_EQ(sync.to_px4_us(5'000'000'500 + 7'000'000), 7000u);
  sync.update(4000, 5'004'001'000);  // the 500 ns sample is still in the window of 3
  EXPECT_EQ(sync.offset_ns(), 5'000'000'500);
  sync.update(5000, 5'005'001'000);  // now it has left: min(1000, 1000, 1000)
  EXPECT_EQ(sync.offset_ns(), 5'000'001'000);
}

TEST(Px4TimeSync, RebootStartsAgain) {
  TimeSync sync(10);
  sync.update(5'000'000, 10'000'000'000);  // offset 5e9
  sync.update(100, 10'100'000'000);        // PX4 went back 5 s: rebooted 0.1 s ago
  EXPECT_EQ(sync.resets(), 1);
  EXPECT_EQ(sync.offset_ns(), 10'100'000'000 - 100'000);
  sync.update(50, 10'100'100'000);  // 50 us back: jitter, not a reboot
  EXPECT_EQ(sync.resets(), 1);
}

TEST(Px4ProofOfLife, OnlyWhileSetpointsAreFresh) {
  ProofOfLife pol(0.3, 0.1);
  EXPECT_FALSE(pol.due(s(0)));  // nothing to vouch for yet
  pol.on_setpoint(s(0));
  EXPECT_TRUE(pol.due(s(0)));
  EXPECT_FALSE(pol.due(s(0.05)));  // within the period
  EXPECT_TRUE(pol.due(s(0.1)));
  EXPECT_TRUE(pol.fresh(s(0.3)));
  EXPECT_FALSE(pol.fresh(s(0.31)));  // setpoints stopped: no more proof of life
  EXPECT_FALSE(pol.due(s(0.31)));
  EXPECT_FALSE(pol.due(s(5)));
  // The 2 Hz floor PX4 needs holds at any setpoint rate above it: 3 Hz setpoints, 0.1 s period.
  ProofOfLife slow(0.4, 0.1);
  int sent = 0;
  for (int k = 0; k < 300; ++k) {  // 3 s in steps of 10 ms
    const Nanoseconds t = s(0.01 * k);
    if (k % 33 == 0) slow.on_setpoint(t);
    sent += slow.due(t);
  }
  EXPECT_GE(sent, 29);  // 10 Hz for 3 s
}

TEST(Px4ProofOfLife, StreamStartsAfterAGap) {
  ProofOfLife pol(0.3, 0.1);
  pol.on_setpoint(s(0));
  pol.on_setpoint(s(0.2));
  pol.on_setpoint(s(0.4));
  EXPECT_EQ(pol.fresh_since(s(0.5)), s(0));
  EXPECT_FALSE(pol.fresh_since(s(0.8)));
  pol.on_setpoint(s(1.0));
  EXPECT_EQ(pol.fresh_since(s(1.1)), s(1.0));
}

TEST(Px4CommandScheduler, WaitsForTheStreamThenRepeatsAFewTimes) {
  CommandScheduler c(1.0, 1.0, 3);
  EXPECT_FALSE(c.due(true, std::nullopt, s(0)));  // no stream
  EXPECT_FALSE(c.due(true, s(0), s(0.5)));        // stream too young
  EXPECT_TRUE(c.due(true, s(0), s(1.0)));
  EXPECT_FALSE(c.due(true, s(0), s(1.5)));
  EXPECT_TRUE(c.due(true, s(0), s(2.0)));
  EXPECT_TRUE(c.due(true, s(0), s(3.0)));
  EXPECT_FALSE(c.due(true, s(0), s(4.0)));  // three times per stream
  EXPECT_FALSE(c.due(false, s(0), s(5.0)));
  EXPECT_FALSE(c.due(true, std::nullopt, s(6.0)));
  EXPECT_TRUE(c.due(true, s(10), s(11.0)));  // a new stream gets new attempts
  EXPECT_FALSE(c.due(false, s(10), s(12.0)));  // PX4 now reports the state
}

TEST(Px4BridgeConfig, DefaultsAndBadValues) {
  auto error = [](const std::string& text) -> std::string {
    try {
      BridgeConfig cfg;
      auto root = mri::config::Node::load_string(text, "b.yaml");
      cfg.load(root.child("px4_bridge"));
      root.finish();
      return "";
    } catch (const mri::config::Error& e) {
      return e.what();
    }
  };
  EXPECT_EQ(error("px4_bridge: {}"), "");
  EXPECT_EQ(error("px4_bridge: {px4_namespace: /px4_1}"), "");
  EXPECT_EQ(error("px4_bridge: {px4_namespace: px4_1}"),
            "b.yaml: px4_bridge.px4_namespace: must be empty or a namespace such as /px4_1, got 'px4_1'");
  EXPECT_EQ(error("px4_bridge: {vehicle_status_topic: /fmu/out/vehicle_status}"),
            "b.yaml: px4_bridge.vehicle_status_topic: must be a relative topic name such as fmu/out/vehicle_status_v1, got "
            "'/fmu/out/vehicle_status'");
  EXPECT_EQ(error("px4_bridge: {proof_of_life_period_s: 0.6}"),
            "b.yaml: px4_bridge.proof_of_life_period_s: must be in [0.005, 0.5], got 0.6");
  EXPECT_EQ(error("px4_bridge: {request_offbaord: true}"), "b.yaml: px4_bridge.request_offbaord: unknown key");
  EXPECT_EQ(px4_topic("", "fmu/in/trajectory_setpoint"), "/fmu/in/trajectory_setpoint");
  EXPECT_EQ(px4_topic("/px4_1", "fmu/in/trajectory_setpoint"), "/px4_1/fmu/in/trajectory_setpoint");
}
