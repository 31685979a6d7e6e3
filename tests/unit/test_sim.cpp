// The simulated world and quadrotor.
#include <gtest/gtest.h>

#include <cmath>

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
