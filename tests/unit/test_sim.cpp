// The simulated world and quadrotor.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "headset_sensor.hpp"
#include "px4_stand_in.hpp"
#include "quadrotor.hpp"
#include "world.hpp"

using namespace mri::sim;
using Eigen::Vector3d;

TEST(World, RaycastsAndDistancesAgainstBoxesWallsAndCylinders) {
  World w;
  w.set_floor(false);
  w.add(Box{{3, 0, 1}, {1, 2, 2}, 0, "box"});
  w.add(Cylinder{{0, 3}, 0.5, 0, 2, "pillar"});
  auto t = w.raycast(Vector3d(0, 0, 1), Vector3d(1, 0, 0), 10);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(*t, 2.5, 1e-9);  // the box's near face at x = 2.5
  t = w.raycast(Vector3d(0, 0, 1), Vector3d(0, 1, 0), 10);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(*t, 2.5, 1e-9);  // the cylinder's surface at y = 2.5
  EXPECT_FALSE(w.raycast(Vector3d(0, 0, 1), Vector3d(-1, 0, 0), 10).has_value());
  EXPECT_NEAR(w.distance(Vector3d(0, 0, 1)), 2.5, 1e-9);
  EXPECT_EQ(w.distance(Vector3d(3, 0, 1)), 0.0);  // inside
  // A wall along x with a 1 m door centred 2 m from its start.
  World d;
  d.set_floor(false);
  d.add_wall({0, 5}, {4, 5}, 0.1, 2.5, {{2.0, 1.0}});
  EXPECT_FALSE(d.raycast(Vector3d(2, 0, 1), Vector3d(0, 1, 0), 10).has_value());  // through the door
  EXPECT_TRUE(d.raycast(Vector3d(1, 0, 1), Vector3d(0, 1, 0), 10).has_value());
}

TEST(World, TheFloorAndTheCeilingAreSurfaces) {
  World w;  // nothing but the floor
  EXPECT_NEAR(w.distance(Vector3d(1, 2, 0.8)), 0.8, 1e-12);
  EXPECT_NEAR(*w.raycast(Vector3d(0, 0, 1.0), Vector3d(0, 0, -1), 5.0), 1.0, 1e-12);
  EXPECT_NEAR(*w.raycast(Vector3d(0, 0, 1.0), Vector3d(0.6, 0, -0.8), 5.0), 1.25, 1e-12);  // 1 m down at 0.8 per m
  EXPECT_FALSE(w.raycast(Vector3d(0, 0, 1.0), Vector3d(0, 0, 1), 5.0));  // no ceiling yet
  w.set_ceiling(2.5);
  EXPECT_NEAR(*w.raycast(Vector3d(0, 0, 1.0), Vector3d(0, 0, 1), 5.0), 1.5, 1e-12);
  EXPECT_NEAR(w.distance(Vector3d(0, 0, 2.3)), 0.2, 1e-12);
  EXPECT_TRUE(w.inside_obstacle(Vector3d(0, 0, -0.1)));
  w.set_floor(false);
  w.set_ceiling(std::nullopt);
  EXPECT_FALSE(w.raycast(Vector3d(0, 0, 1.0), Vector3d(0, 0, -1), 5.0));
}

TEST(DepthCamera, SeesAWallAtItsDistanceWithinRange) {
  World w;
  w.set_floor(false);  // the wall only
  w.add(Box{{3, 0, 1}, {0.2, 10, 10}, 0, "wall"});
  DepthCameraParams cam;
  cam.width = 32;
  cam.height = 24;
  const auto pts = render_depth(w, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1)), cam, 1);
  ASSERT_EQ(pts.size(), 32u * 24u);
  for (const auto& p : pts) EXPECT_NEAR(p.x(), 2.9, 1e-4);  // camera frame, x forward
  cam.max_range_m = 2.0;
  EXPECT_TRUE(render_depth(w, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 1)), cam, 1).empty());
}

namespace {
// The tilt of the body's z axis from W's.
double tilt_rad(const Quadrotor& q) {
  const Vector3d up = q.state().attitude * Vector3d::UnitZ();
  return std::acos(std::clamp(up.z(), -1.0, 1.0));
}

void fly(Quadrotor& q, const TrackingSetpoint& sp, double seconds, double* max_thrust = nullptr, double* max_tilt = nullptr) {
  const double dt = 0.002;  // 500 Hz
  for (int i = 0; i < static_cast<int>(seconds / dt); ++i) {
    const RotorThrusts t = q.control(sp, TrackingGains{});
    for (double x : t) {
      ASSERT_GE(x, 0.0);
      ASSERT_LE(x, q.params().max_rotor_thrust_n);
      if (max_thrust) *max_thrust = std::max(*max_thrust, x);
    }
    q.step(t, dt);
    if (max_tilt) *max_tilt = std::max(*max_tilt, tilt_rad(q));
  }
}
}  // namespace

TEST(Quadrotor, FreeFallFollowsGravity) {
  QuadrotorState s;
  s.position = Vector3d(0, 0, 10);
  QuadrotorParams p;
  p.linear_drag_n_s_m = 0;
  Quadrotor q(p, s);
  for (int i = 0; i < 500; ++i) q.step({0, 0, 0, 0}, 0.002);  // 1 s
  EXPECT_NEAR(q.state().position.z(), 10 - 0.5 * 9.81, 1e-9);
}

TEST(Quadrotor, HoversAtItsSetpoint) {
  QuadrotorState s;
  s.position = Vector3d(0, 0, 1);
  Quadrotor q(QuadrotorParams{}, s);
  TrackingSetpoint sp;
  sp.position = Vector3d(0, 0, 1);
  fly(q, sp, 5);
  EXPECT_LT((q.state().position - sp.position).norm(), 1e-3);
  // Hover thrust: m g / 4 per rotor.
  const auto t = q.control(sp, TrackingGains{});
  for (double x : t) EXPECT_NEAR(x, 9.81 / 4, 0.05);
}

TEST(Quadrotor, ReachesAStepWithinTheRotorLimitsAndTracksYaw) {
  QuadrotorState s;
  s.position = Vector3d(0, 0, 1);
  Quadrotor q(QuadrotorParams{}, s);
  TrackingSetpoint sp;
  sp.position = Vector3d(1.5, -0.5, 1.5);
  sp.yaw_rad = 1.0;
  double max_thrust = 0;
  fly(q, sp, 6, &max_thrust);
  EXPECT_LT((q.state().position - sp.position).norm(), 0.02);
  EXPECT_NEAR(q.yaw(), 1.0, 0.02);
  EXPECT_LE(max_thrust, q.params().max_rotor_thrust_n);
  EXPECT_TRUE(q.state().attitude.coeffs().allFinite());
}

TEST(Quadrotor, AFarSetpointSaturatesWithoutLosingControl) {
  QuadrotorState s;
  s.position = Vector3d(0, 0, 1);
  Quadrotor q(QuadrotorParams{}, s);
  TrackingSetpoint sp;
  sp.position = Vector3d(50, 0, 1);
  double max_tilt = 0;
  fly(q, sp, 3, nullptr, &max_tilt);
  std::printf("largest tilt %.4f rad (limit %.2f)\n", max_tilt, TrackingGains{}.max_tilt_rad);
  // The commanded tilt is capped at max_tilt_rad; the attitude loop overshoots it in the transient as
  // a second-order system J theta'' = -k_R theta - k_w theta' does a step: damping ratio
  // zeta = k_w / (2 sqrt(k_R J)) = 0.12 / (2 sqrt(0.8 x 0.01)) = 0.67, overshoot
  // exp(-zeta pi / sqrt(1 - zeta^2)) = 5.8 %; 0.01 rad more for the loop's nonlinearity at 0.6 rad.
  const TrackingGains gains;
  const double zeta = gains.angular_rate.x() / (2 * std::sqrt(gains.attitude.x() * q.params().inertia_kg_m2.x()));
  const double overshoot = std::exp(-zeta * M_PI / std::sqrt(1 - zeta * zeta));
  EXPECT_LE(max_tilt, gains.max_tilt_rad * (1 + overshoot) + 0.01);
  EXPECT_GT(max_tilt, TrackingGains{}.max_tilt_rad * 0.9);  // a far setpoint does use the tilt it may
  EXPECT_NEAR(q.state().position.z(), 1.0, 0.3);
  EXPECT_GT(q.state().velocity.x(), 1.0);
}

// ---- The PX4 stand-in's state machine (px4_stand_in.hpp), on a clock of its own ----

namespace {
constexpr mri::Nanoseconds kMs = 1000000;
TrackingSetpoint at(const Vector3d& p, double yaw = 0) {
  TrackingSetpoint s;
  s.position = p;
  s.yaw_rad = yaw;
  return s;
}
Px4Command set_mode(float main_mode, float sub_mode = 0) { return {mri::px4::kCmdDoSetMode, 1, main_mode, sub_mode, 1}; }
const Px4Command kOffboard = set_mode(mri::px4::kPx4MainModeOffboard);
const Px4Command kLoiter = set_mode(mri::px4::kPx4MainModeAuto, mri::px4::kPx4AutoSubModeLoiter);
}  // namespace

TEST(Px4StandIn, StartsArmedInLoiterHoldingItsStart) {
  Px4StandIn px4({}, at(Vector3d(1, 2, 0.8), 0.3));
  EXPECT_TRUE(px4.armed());
  EXPECT_EQ(px4.nav_state(), mri::px4::kNavStateAutoLoiter);
  EXPECT_TRUE(px4.take_status_changed());  // the first status goes out at once
  EXPECT_FALSE(px4.take_status_changed());
  const auto s = px4.step(100 * kMs, 0.002, Vector3d(1, 2, 0.8), 0.3);
  EXPECT_FALSE(s.fresh);
  EXPECT_TRUE(s.motors_on);
  EXPECT_EQ(s.setpoint.position, Vector3d(1, 2, 0.8));
  EXPECT_EQ(s.setpoint.yaw_rad, 0.3);
}

TEST(Px4StandIn, OffboardNeedsTheControlModeStreamAndAnArmedVehicle) {
  Px4StandInParams disarmed;
  disarmed.start_armed = false;
  Px4StandIn off(disarmed, at(Vector3d::Zero()));
  off.on_control_mode(10 * kMs);
  EXPECT_EQ(off.on_command(kOffboard, Vector3d::Zero(), 0, 20 * kMs), Px4Event::offboard_refused_disarmed);
  EXPECT_FALSE(off.step(20 * kMs, 0.002, Vector3d::Zero(), 0).motors_on);  // a disarmed PX4 spins nothing

  Px4StandIn px4({}, at(Vector3d(0, 0, 1)));
  EXPECT_EQ(px4.on_command(kOffboard, Vector3d(0, 0, 1), 0, 10 * kMs), Px4Event::offboard_refused_no_stream);
  px4.on_control_mode(500 * kMs);
  // Offboard_loss_s (1 s) after the last OffboardControlMode the proof of life has gone.
  EXPECT_EQ(px4.on_command(kOffboard, Vector3d(0, 0, 1), 0, 1500 * kMs), Px4Event::offboard_refused_no_stream);
  EXPECT_EQ(px4.on_command(kOffboard, Vector3d(0, 0, 1), 0, 1499 * kMs), Px4Event::offboard_entered);
  EXPECT_EQ(px4.nav_state(), mri::px4::kNavStateOffboard);
  EXPECT_EQ(px4.on_command(kOffboard, Vector3d(0, 0, 1), 0, 1499 * kMs), Px4Event::none);  // already there
}

TEST(Px4StandIn, InOffboardItFliesFreshSetpointsAndHoldsWhereTheyStopped) {
  Px4StandIn px4({}, at(Vector3d(0, 0, 1)));
  px4.on_control_mode(0);
  ASSERT_EQ(px4.on_command(kOffboard, Vector3d(0, 0, 1), 0, 0), Px4Event::offboard_entered);
  px4.on_setpoint(at(Vector3d(2, 0, 1)), 10 * kMs);
  px4.on_control_mode(10 * kMs);
  auto s = px4.step(20 * kMs, 0.002, Vector3d(0.5, 0, 1), 0);
  EXPECT_TRUE(s.fresh);
  EXPECT_EQ(s.setpoint.position, Vector3d(2, 0, 1));
  // setpoint_timeout_s (0.5 s) later the setpoint is stale: it holds where the vehicle is then, and
  // keeps that hold while the vehicle drifts.
  px4.on_control_mode(500 * kMs);
  s = px4.step(510 * kMs, 0.002, Vector3d(0.9, 0.1, 1), 0.2);
  EXPECT_FALSE(s.fresh);
  EXPECT_EQ(s.setpoint.position, Vector3d(0.9, 0.1, 1));
  EXPECT_EQ(s.setpoint.yaw_rad, 0.2);
  s = px4.step(512 * kMs, 0.002, Vector3d(0.95, 0.1, 1), 0.2);
  EXPECT_EQ(s.setpoint.position, Vector3d(0.9, 0.1, 1));
  EXPECT_EQ(px4.nav_state(), mri::px4::kNavStateOffboard);
  // A new setpoint is flown again.
  px4.on_setpoint(at(Vector3d(3, 0, 1)), 600 * kMs);
  s = px4.step(602 * kMs, 0.002, Vector3d(0.95, 0.1, 1), 0.2);
  EXPECT_TRUE(s.fresh);
  EXPECT_EQ(s.setpoint.position, Vector3d(3, 0, 1));
}

TEST(Px4StandIn, WhenTheProofOfLifeStopsAFailsafeHoldsInLoiter) {
  Px4StandIn px4({}, at(Vector3d(0, 0, 1)));
  px4.on_control_mode(0);
  ASSERT_EQ(px4.on_command(kOffboard, Vector3d(0, 0, 1), 0, 0), Px4Event::offboard_entered);
  px4.take_status_changed();
  px4.on_setpoint(at(Vector3d(2, 0, 1)), 990 * kMs);
  EXPECT_TRUE(px4.step(999 * kMs, 0.002, Vector3d(1, 0, 1), 0).fresh);
  const auto s = px4.step(1000 * kMs, 0.002, Vector3d(1.01, 0, 1), 0);  // 1 s after the last OffboardControlMode
  EXPECT_EQ(s.event, Px4Event::failsafe_offboard_loss);
  EXPECT_FALSE(s.fresh);
  EXPECT_EQ(s.setpoint.position, Vector3d(1.01, 0, 1));
  EXPECT_EQ(px4.nav_state(), mri::px4::kNavStateAutoLoiter);
  EXPECT_TRUE(px4.failsafe());
  EXPECT_TRUE(px4.take_status_changed());
  // The stream comes back, and offboard is asked for again: the fail-safe clears.
  px4.on_control_mode(1100 * kMs);
  EXPECT_EQ(px4.on_command(kOffboard, Vector3d(1, 0, 1), 0, 1100 * kMs), Px4Event::offboard_entered);
  EXPECT_FALSE(px4.failsafe());
}

TEST(Px4StandIn, LoiterHoldsWhereTheVehicleIs) {
  Px4StandIn px4({}, at(Vector3d(0, 0, 1)));
  px4.on_control_mode(0);
  px4.on_command(kOffboard, Vector3d(0, 0, 1), 0, 0);
  px4.on_setpoint(at(Vector3d(2, 0, 1)), 0);
  EXPECT_EQ(px4.on_command(kLoiter, Vector3d(1.5, 0.2, 1.1), 0.4, 10 * kMs), Px4Event::loiter_entered);
  const auto s = px4.step(12 * kMs, 0.002, Vector3d(1.6, 0.2, 1.1), 0.4);
  EXPECT_FALSE(s.fresh);  // the setpoint is fresh, but LOITER does not fly it
  EXPECT_EQ(s.setpoint.position, Vector3d(1.5, 0.2, 1.1));
}

TEST(Px4StandIn, LandDescendsAtHalfAMetrePerSecondAndDisarmsOnTheGround) {
  Px4StandIn px4({}, at(Vector3d(0, 0, 1)));
  EXPECT_EQ(px4.on_command({mri::px4::kCmdNavLand, 0, 0, 0, 1}, Vector3d(0.5, 0, 1.0), 0, 0), Px4Event::land_started);
  EXPECT_EQ(px4.nav_state(), mri::px4::kNavStateAutoLand);
  // 100 steps of 10 ms: the hold sinks 0.5 m/s x 1 s = 0.5 m.
  Px4StandIn::Step s;
  for (int k = 1; k <= 100; ++k) s = px4.step(k * 10 * kMs, 0.01, Vector3d(0.5, 0, 1.0), 0);
  EXPECT_NEAR(s.setpoint.position.z(), 0.5, 1e-9);
  EXPECT_EQ(s.setpoint.position.x(), 0.5);
  // It disarms only once the hold is at the ground and the vehicle below 5 cm.
  for (int k = 101; k <= 200; ++k) s = px4.step(k * 10 * kMs, 0.01, Vector3d(0.5, 0, 0.2), 0);
  EXPECT_EQ(s.setpoint.position.z(), 0.0);
  EXPECT_TRUE(px4.armed());
  s = px4.step(2010 * kMs, 0.01, Vector3d(0.5, 0, 0.04), 0);
  EXPECT_EQ(s.event, Px4Event::landed);
  EXPECT_FALSE(px4.armed());
  EXPECT_FALSE(s.motors_on);
}

TEST(Px4StandIn, DisarmIsRefusedInFlightAndCommandsForOthersAreIgnored) {
  Px4StandIn px4({}, at(Vector3d(0, 0, 1)));
  const Px4Command disarm{mri::px4::kCmdArmDisarm, 0, 0, 0, 1};
  EXPECT_EQ(px4.on_command(disarm, Vector3d(0, 0, 0.11), 0, 0), Px4Event::disarm_refused);
  EXPECT_TRUE(px4.armed());
  EXPECT_EQ(px4.on_command(disarm, Vector3d(0, 0, 0.09), 0, 0), Px4Event::disarmed);
  EXPECT_FALSE(px4.armed());
  EXPECT_EQ(px4.on_command({mri::px4::kCmdArmDisarm, 1, 0, 0, 0}, Vector3d::Zero(), 0, 0), Px4Event::armed);  // 0: every system
  Px4Command other = disarm;
  other.target_system = 2;
  EXPECT_EQ(px4.on_command(other, Vector3d::Zero(), 0, 0), Px4Event::other_system);
  EXPECT_TRUE(px4.armed());
  EXPECT_EQ(px4.on_command({511, 0, 0, 0, 1}, Vector3d::Zero(), 0, 0), Px4Event::unsupported_command);
  // DO_SET_MODE with a main mode it does not fly, or without the custom-mode flag.
  EXPECT_EQ(px4.on_command(set_mode(3), Vector3d::Zero(), 0, 0), Px4Event::unsupported_command);
  EXPECT_EQ(px4.on_command({mri::px4::kCmdDoSetMode, 0, mri::px4::kPx4MainModeOffboard, 0, 1}, Vector3d::Zero(), 0, 0),
            Px4Event::unsupported_command);
}

TEST(Px4StandIn, EveryRefusalAndFailsafeIsCountedAndWarnedAboutUnsupportedCommandsOnlyCounted) {
  for (Px4Event e : {Px4Event::offboard_refused_disarmed, Px4Event::offboard_refused_no_stream, Px4Event::disarm_refused,
                     Px4Event::failsafe_offboard_loss}) {
    EXPECT_NE(report_of(e).counter, nullptr);
    EXPECT_TRUE(report_of(e).warning);
    EXPECT_NE(report_of(e).text, nullptr);
  }
  EXPECT_STREQ(report_of(Px4Event::offboard_refused_no_stream).counter, "px4.offboard_refused");
  EXPECT_STREQ(report_of(Px4Event::failsafe_offboard_loss).counter, "px4.failsafe.offboard_loss");
  EXPECT_STREQ(report_of(Px4Event::unsupported_command).counter, "px4.commands_unsupported");
  EXPECT_EQ(report_of(Px4Event::unsupported_command).text, nullptr);
  for (Px4Event e : {Px4Event::offboard_entered, Px4Event::loiter_entered, Px4Event::land_started, Px4Event::armed, Px4Event::disarmed,
                     Px4Event::landed}) {
    EXPECT_EQ(report_of(e).counter, nullptr);
    EXPECT_FALSE(report_of(e).warning);
    EXPECT_NE(report_of(e).text, nullptr);
  }
  EXPECT_STREQ(report_of(Px4Event::landed).text, "landed, disarmed");
  for (Px4Event e : {Px4Event::none, Px4Event::other_system}) {
    EXPECT_EQ(report_of(e).counter, nullptr);
    EXPECT_EQ(report_of(e).text, nullptr);
  }
}

// ------------------------------------------------------------------------------------ headset sensor

TEST(HeadsetSensor, TheHeadTurnsLeftAndRightByTheLookAroundAngle) {
  HeadsetParams p;
  p.position_m = Vector3d(1, 2, 1.6);
  p.yaw_rad = 0.5;
  p.look_around_rad = 0.8;
  p.sweep_period_s = 8;
  p.pitch_rad = 0.35;
  const HeadsetSensor s(p);
  const Eigen::Isometry3d at0 = s.head_pose(0.0), at2 = s.head_pose(2.0);  // a quarter of the sweep
  EXPECT_TRUE(at0.translation().isApprox(Vector3d(1, 2, 1.6)));
  auto yaw_of = [](const Eigen::Isometry3d& h) {
    const Vector3d x = h.linear() * Vector3d::UnitX();
    return std::atan2(x.y(), x.x());
  };
  EXPECT_NEAR(yaw_of(at0), 0.5, 1e-12);
  EXPECT_NEAR(yaw_of(at2), 0.5 + 0.8, 1e-12);
  // Looking down by the pitch: the optical axis points 0.35 rad below the horizon.
  EXPECT_NEAR((at0.linear() * Vector3d::UnitX()).z(), -std::sin(0.35), 1e-12);
}

TEST(HeadsetSensor, SpatialPointsInSrLieOnTheSurfacesOfTheWorld) {
  World world;
  world.set_floor(false);
  world.add_wall({3, -5}, {3, 5}, 0.2, 3.0, {}, "ahead");  // its near face at x = 2.9
  HeadsetParams p;
  p.position_m = Vector3d(0, 0, 1.5);
  p.pitch_rad = 0;
  p.look_around_rad = 0;
  p.sr_to_world = Eigen::Translation3d(1, 2, 0) * Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ());
  p.spatial = DepthCameraParams{32, 18, 1.2, 0.1, 5.0, 0.0, 0.0};  // no noise, no dropout
  const HeadsetSensor s(p);
  const std::vector<std::uint8_t> bytes = s.spatial_points_sr(world, 0.0, 1);
  ASSERT_EQ(bytes.size() % 12, 0u);
  ASSERT_EQ(bytes.size() / 12, 32u * 18u);  // every pixel sees the wall
  for (std::size_t i = 0; i < bytes.size() / 12; ++i) {
    float xyz[3];
    std::memcpy(xyz, &bytes[12 * i], 12);
    const Vector3d in_w = p.sr_to_world * Vector3d(xyz[0], xyz[1], xyz[2]);
    EXPECT_NEAR(in_w.x(), 2.9, 1e-3) << i;
  }
  EXPECT_EQ(s.spatial_points_sr(world, 0.0, 1), bytes);  // a frame is repeatable
}

TEST(HeadsetSensor, APoseInWGoesToSrThroughTheInverseOfSrToWorld) {
  // SR at (1, 2, 0) in W, turned 90 degrees about z: the point (x, y, z) of W is (y - 2, 1 - x, z) in
  // SR, and a heading of 0 in W is one of -90 degrees in SR.
  HeadsetParams p;
  p.sr_to_world = Eigen::Translation3d(1, 2, 0) * Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ());
  const HeadsetSensor s(p);
  const Eigen::Isometry3d in_sr = s.to_sr(Eigen::Isometry3d(Eigen::Translation3d(4, 3, 1.5)));
  EXPECT_TRUE(in_sr.translation().isApprox(Vector3d(1, -3, 1.5), 1e-12));
  const Vector3d heading = in_sr.linear() * Vector3d::UnitX();
  EXPECT_NEAR(std::atan2(heading.y(), heading.x()), -M_PI / 2, 1e-12);
}
