// The safety filter in the whole loop, in process: the shipped settings (config/), the simulated
// quadrotor with its SO(3) controller, the map built by the mapping library from the drone's camera
// and the headset, and a person who pulls at the force limit into a wall, a corner, a thin pillar, the
// floor, the ceiling, and backwards into a wall no sensor has seen. What is measured is the vehicle's
// true position against the true world.
#include <gtest/gtest.h>

#include "closed_loop.hpp"

using namespace mri::sim;
using Eigen::Vector3d;

namespace {

LoopParams shipped() { return shipped_loop_params(std::string(MRI_SOURCE_DIR) + "/config"); }

// A room 8 m x 6 m, 2.5 m high, with the person near the drone looking at it.
Episode room(const Vector3d& start, double yaw_rad) {
  Episode ep;
  ep.world.add_wall({0, 0}, {8, 0}, 0.15, 2.5, {}, "south");
  ep.world.add_wall({8, 0}, {8, 6}, 0.15, 2.5, {}, "east");
  ep.world.add_wall({8, 6}, {0, 6}, 0.15, 2.5, {}, "north");
  ep.world.add_wall({0, 6}, {0, 0}, 0.15, 2.5, {}, "west");
  ep.start = start;
  ep.start_yaw_rad = yaw_rad;
  ep.headset_position = start + Vector3d(-1.5, -1.0, 0.8);
  ep.headset_yaw_rad = std::atan2(1.0, 1.5);
  ep.headset_sweep_rad = 0.8;
  ep.warmup_s = 2.0;
  return ep;
}

// Drags straight to target at 4 m/s and holds it there for 4 s: F_usr saturates at 40 N.
void pull(Episode& ep, const Vector3d& target) { ep.drags.push_back({target, 4.0, 4.0, false}); }

void expect_clear(const EpisodeResult& r, const std::string& what) {
  EXPECT_EQ(r.collisions, 0) << what;
  // The body (0.2 m) never touches anything: the true clearance stays above zero.
  EXPECT_GT(r.min_clearance_m, 0.0) << what << ": worst at (" << r.worst_position.transpose() << ") t = " << r.worst_time_s;
}

}  // namespace

TEST(SafetyClosedLoop, ThePullIsStrongEnoughToCrashWithoutTheSafetyFilter) {
  // The check below can fail: with the keep-out set emptied (no braking, no boundary) the same pull into
  // the east wall crashes the same vehicle.
  LoopParams p = shipped();
  p.controller.safety.inflation_m = -10;  // every boundary far inside the obstacles
  p.controller.repulsion.surface_force_n = 0;
  Episode ep = room(Vector3d(6.5, 3, 1.0), 0);
  pull(ep, Vector3d(10.0, 3, 1.0));
  const EpisodeResult r = run_episode(ep, p);
  EXPECT_GE(r.collisions, 1);
  EXPECT_LT(r.min_clearance_m, 0.0);
}

TEST(SafetyClosedLoop, IntoAWall) {
  Episode ep = room(Vector3d(6.0, 3, 1.0), 0);  // facing the east wall
  pull(ep, Vector3d(10.0, 3, 1.0));             // 2 m behind it
  expect_clear(run_episode(ep, shipped()), "east wall");
}

TEST(SafetyClosedLoop, IntoACorner) {
  Episode ep = room(Vector3d(6.5, 4.5, 1.0), 0.6);
  pull(ep, Vector3d(9.5, 7.5, 1.0));
  expect_clear(run_episode(ep, shipped()), "north-east corner");
}

TEST(SafetyClosedLoop, ThroughAThinPillar) {
  Episode ep = room(Vector3d(2.0, 3, 1.0), 0);
  ep.world.add(Cylinder{Eigen::Vector2d(3.5, 3.0), 0.05, 0.0, 2.5, "pillar"});
  pull(ep, Vector3d(5.5, 3.0, 1.0));
  expect_clear(run_episode(ep, shipped()), "pillar");
}

TEST(SafetyClosedLoop, IntoTheFloorAndTheCeiling) {
  Episode ep = room(Vector3d(3.0, 3, 1.0), 0);
  ep.world.set_ceiling(2.2);
  pull(ep, Vector3d(3.5, 3, -2.0));  // 2 m below the floor
  pull(ep, Vector3d(3.5, 3, 4.2));   // 2 m above the ceiling
  expect_clear(run_episode(ep, shipped()), "floor and ceiling");
}

TEST(SafetyClosedLoop, BackwardsIntoAWallNoSensorHasSeen) {
  // The drone faces +x; the person stands in front of it looking at it, so neither the camera nor the
  // headset sees the west wall behind the drone. Pulled backwards at full force, the drone may not
  // enter space nobody observed faster than it can stop inside observed space.
  Episode ep = room(Vector3d(1.6, 3, 1.0), 0);
  ep.headset_position = Vector3d(6.5, 3.0, 1.6);
  ep.headset_yaw_rad = M_PI;  // toward the drone; the wall behind it is beyond the headset's 5 m range
  ep.headset_sweep_rad = 0.2;
  pull(ep, Vector3d(-2.0, 3, 1.0));  // 2 m behind the west wall
  pull(ep, Vector3d(1.0, 8.0, 1.0)); // and sideways
  // The heading stays put, so the camera never turns to the wall: only the unknown-space rule can
  // keep the drone off it (with the shipped heading rule the camera would see it).
  LoopParams p = shipped();
  p.controller.yaw_follows_pull = false;
  expect_clear(run_episode(ep, p), "unseen wall");
}

TEST(SafetyClosedLoop, RandomEpisodesReplayExactlyFromTheirSeed) {
  const LoopParams p = shipped();
  const EpisodeResult a = run_episode(random_episode(42, p.takeoff_clear_radius_m), p), b = run_episode(random_episode(42, p.takeoff_clear_radius_m), p);
  EXPECT_EQ(a.min_clearance_m, b.min_clearance_m);
  EXPECT_EQ(a.distance_flown_m, b.distance_flown_m);
  EXPECT_GT(a.distance_flown_m, 0.5);  // it flew
}

// Every random episode honours the take-off precondition the operator is asked to check: nothing but
// the ground within the take-off volume (the mapping service takes it as observed free). A start
// 0.8 m below a ceiling, which the generator once allowed, put space beyond the ceiling into that
// volume, and the drone later flew into the ceiling.
TEST(SafetyClosedLoop, EveryRandomEpisodeStartsWithItsTakeOffVolumeClear) {
  const LoopParams p = shipped();
  for (std::uint64_t seed = 1; seed <= 3000; ++seed) {
    const Episode ep = random_episode(seed, p.takeoff_clear_radius_m);
    World above_floor = ep.world;
    above_floor.set_floor(false);
    ASSERT_GT(above_floor.distance(ep.start), p.takeoff_clear_radius_m) << "seed " << seed;
    ASSERT_GT(ep.world.distance(ep.start), p.robot_radius_m) << "seed " << seed;
  }
}
