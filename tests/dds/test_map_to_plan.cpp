// Mapping and planning as real processes over real DDS, with their shipped configs: a door that opens
// must be gone from map/local within a stated number of scans, and the planner must then fly through
// it.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <cstring>
#include <mutex>
#include <optional>
#include <thread>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "process.hpp"
#include "sensor_cloud.hpp"

namespace md = mri::dds;
namespace topics = mri::dds::topics;
using mri::test::bin_dir;
using mri::test::eventually;
using mri::test::Process;
using mri::test::test_env;
using namespace std::chrono_literals;

namespace {

// The scene, seen by a camera at (0, 0, 1) looking along +x: a wall x = 2 (|y| <= 2.5, z <= 2.5) with a
// door |y| < 0.6, z < 2.2 in it, a back wall x = 3.2 (4 m high, so that every ray through the door
// returns within the camera's 4 m) behind it, and the floor z = 0.
constexpr double kWallX = 2.0, kBackX = 3.2, kDoorHalfWidth = 0.6, kDoorTop = 2.2, kEye = 1.0;

// The first surface along a ray from the camera, or nothing.
std::optional<Eigen::Vector3d> cast(const Eigen::Vector3d& d, bool door_open) {
  double best = INFINITY;
  if (d.z() < 0) best = -kEye / d.z();  // the floor
  const Eigen::Vector3d eye(0, 0, kEye);
  const double t_wall = kWallX / d.x();
  const Eigen::Vector3d at_wall = eye + t_wall * d;
  if (t_wall < best && std::abs(at_wall.y()) <= 2.5 && at_wall.z() >= 0 && at_wall.z() <= 2.5) {
    const bool through = door_open && std::abs(at_wall.y()) < kDoorHalfWidth && at_wall.z() < kDoorTop;
    if (!through) best = t_wall;
    else {
      const double t_back = kBackX / d.x();
      const Eigen::Vector3d at_back = eye + t_back * d;
      if (t_back < best && std::abs(at_back.y()) <= 2.5 && at_back.z() >= 0 && at_back.z() <= 4.0) best = t_back;
    }
  }
  if (!std::isfinite(best)) return std::nullopt;
  return eye + best * d;
}

// One depth scan: 0.6 degree steps over +-50 degrees by +-35 degrees (2 cm apart at the wall, so every
// 5 cm voxel of the door is crossed by several rays), in the camera frame (x forward, as W here).
mri_msgs::msg::SensorCloud scan(bool door_open) {
  std::vector<float> xyz;
  const double step = 0.6 * M_PI / 180;
  for (double az = -50 * M_PI / 180; az <= 50 * M_PI / 180; az += step)
    for (double el = -35 * M_PI / 180; el <= 35 * M_PI / 180; el += step) {
      const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      if (auto p = cast(d, door_open)) xyz.insert(xyz.end(), {float(p->x()), float(p->y()), float(p->z() - kEye)});
    }
  return mri::test::sensor_cloud(xyz, 1, 0, 0, kEye);  // the drone's camera
}

// Occupied voxels of map/local in the doorway (the door panel's voxels).
std::size_t door_voxels(const mri_msgs::msg::LocalMap& m) {
  std::size_t n = 0;
  const auto& v = m.occupied_xyz();
  for (std::size_t i = 0; i + 2 < v.size(); i += 3)
    if (std::abs(v[i] - kWallX) < 0.1 && std::abs(v[i + 1]) < kDoorHalfWidth - 0.05 && v[i + 2] > 0.2 && v[i + 2] < kDoorTop - 0.1) ++n;
  return n;
}

}  // namespace

// The mapping side: octomap's miss update (log-odds of 0.4 = -0.405) takes a voxel clamped at 0.97
// (+3.48) below the 0.5 threshold in 9 scans that see through it; with the publication at 10 Hz on
// top, the door must be gone from map/local within 12 scans. The planning side: a goal behind the
// wall, refused or waited on while the door is shut, gets a path through the doorway once it is open.
TEST(MapToPlan, ADoorThatOpensLeavesTheLocalMapWithinTwelveScansAndThePlannerFliesThroughIt) {
  const std::string config = std::string(MRI_SOURCE_DIR) + "/config/";
  Process mapping({bin_dir() + "/mri_mapping", "--config", config + "mapping.yaml"}, test_env());
  Process planning({bin_dir() + "/mri_planning", "--config", config + "planning.yaml"}, test_env());
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<mri_msgs::msg::SensorCloud> clouds(p, topics::robot_points);
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  md::Writer<mri_msgs::msg::Goal> goals(p, topics::planning_goal);
  std::mutex mutex;
  std::optional<mri_msgs::msg::LocalMap> local;
  std::size_t local_count = 0;
  nav_msgs::msg::Path path;
  std::optional<mri_msgs::msg::PlannerStatus> status;
  md::Reader<mri_msgs::msg::LocalMap> local_reader(p, topics::map_local, [&](const auto& m, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    local = m;
    ++local_count;
  });
  md::Reader<nav_msgs::msg::Path> path_reader(p, topics::planning_path, [&](const auto& m, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    path = m;
  });
  md::Reader<mri_msgs::msg::PlannerStatus> status_reader(p, topics::planning_status, [&](const auto& m, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    status = m;
  });
  ASSERT_TRUE(clouds.wait_for_matched(1, 20s)) << mapping.output();
  ASSERT_TRUE(goals.wait_for_matched(1, 20s)) << planning.output();
  nav_msgs::msg::Odometry o;
  o.header().frame_id("world");
  o.pose().pose().position().z(kEye);
  o.pose().pose().orientation().w(1);
  mri::test::Repeat odometry(20ms, [&] { odom.write(o); });
  // The latest map/local that has taken in every scan sent so far (map/local is published at 10 Hz).
  auto settle = [&] {
    std::size_t seen;
    {
      std::lock_guard<std::mutex> lock(mutex);
      seen = local_count;
    }
    return eventually([&] {
      std::lock_guard<std::mutex> lock(mutex);
      return local_count >= seen + 2;
    }, 5s);
  };

  const auto shut = scan(false), open = scan(true);
  for (int i = 0; i < 15; ++i) {  // the door shut: seen often enough to be clamped occupied
    clouds.write(shut);
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_TRUE(settle()) << mapping.output();
  {
    std::lock_guard<std::mutex> lock(mutex);
    ASSERT_TRUE(local.has_value());
    EXPECT_GT(door_voxels(*local), 300u);  // the panel: about 22 x 38 voxels of 5 cm
  }
  // A goal behind the wall: nothing is known of the far side, and the door is shut.
  mri_msgs::msg::Goal g;
  g.goal_id(5);
  g.action(1);
  g.position().x(2.8);
  g.position().z(kEye);
  goals.write(g);
  std::this_thread::sleep_for(1500ms);
  {
    std::lock_guard<std::mutex> lock(mutex);
    ASSERT_TRUE(status.has_value()) << planning.output();
    EXPECT_EQ(status->goal_id(), 5u);
    for (const auto& ps : path.poses()) EXPECT_LT(ps.pose().position().x(), kWallX - 0.2) << "a path through a shut door";
  }

  // The door opens. Scan by scan, the door's voxels go; by the twelfth none is left.
  int scans = 0;
  std::size_t left = 0;
  for (scans = 1; scans <= 12; ++scans) {
    clouds.write(open);
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_TRUE(settle()) << mapping.output();
  {
    std::lock_guard<std::mutex> lock(mutex);
    left = door_voxels(*local);
  }
  EXPECT_EQ(left, 0u) << "door voxels left in map/local after 12 scans through the open door";

  // The planner now has the doorway and the room behind it: the goal gets a path through the door.
  mri::test::Repeat scanning(100ms, [&] { clouds.write(open); });
  g.goal_id(6);
  goals.write(g);
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return status && status->goal_id() == 6u && status->state() == 2 && path.poses().size() >= 2;  // FOLLOWING
  }, 15s)) << planning.output();
  std::lock_guard<std::mutex> lock(mutex);
  bool through_door = false;
  const auto& ps = path.poses();
  for (std::size_t i = 1; i < ps.size(); ++i) {
    const auto& a = ps[i - 1].pose().position();
    const auto& b = ps[i].pose().position();
    if ((a.x() - kWallX) * (b.x() - kWallX) > 0 || std::abs(b.x() - a.x()) < 1e-9) continue;
    const double s = (kWallX - a.x()) / (b.x() - a.x());
    const double y = a.y() + s * (b.y() - a.y()), z = a.z() + s * (b.z() - a.z());
    // The crossing keeps the planner's clearance (robot radius 0.2 + margin 0.05) from the frame.
    EXPECT_LT(std::abs(y), kDoorHalfWidth - 0.2) << "crossing the wall at y = " << y;
    EXPECT_LT(z, kDoorTop - 0.2) << "crossing the wall at z = " << z;
    through_door = true;
  }
  EXPECT_TRUE(through_door) << "the path does not cross the wall";
  EXPECT_GT(ps.back().pose().position().x(), kWallX);
}
