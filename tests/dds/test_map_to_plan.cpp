// Mapping and planning as real processes over real DDS, with their shipped configs: a door that opens
// must be gone from map/local within a stated number of scans, and the planner must then fly through
// it.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstring>
#include <mutex>
#include <optional>
#include <thread>
#include <tuple>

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

// Mapping and planning as processes with their shipped configs, and a participant that feeds them
// clouds, odometry and goals and keeps the newest map/local (and how many came), path and planner
// status (and how many came).
struct MapAndPlan {
  const std::string config = std::string(MRI_SOURCE_DIR) + "/config/";
  Process mapping{{bin_dir() + "/mri_mapping", "--config", config + "mapping.yaml"}, test_env()};
  Process planning{{bin_dir() + "/mri_planning", "--config", config + "planning.yaml"}, test_env()};
  md::Participant p{mri::test::dds_config(), "test"};
  md::Writer<mri_msgs::msg::SensorCloud> clouds{p, topics::robot_points};
  md::Writer<nav_msgs::msg::Odometry> odom{p, topics::robot_odometry};
  md::Writer<mri_msgs::msg::Goal> goals{p, topics::planning_goal};
  std::mutex mutex;
  std::optional<mri_msgs::msg::LocalMap> local;
  std::size_t local_count = 0;
  nav_msgs::msg::Path path;
  std::optional<mri_msgs::msg::PlannerStatus> status;
  std::size_t statuses = 0;
  md::Reader<mri_msgs::msg::LocalMap> local_reader{p, topics::map_local, [this](const auto& m, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    local = m;
    ++local_count;
  }};
  md::Reader<nav_msgs::msg::Path> path_reader{p, topics::planning_path, [this](const auto& m, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    path = m;
  }};
  md::Reader<mri_msgs::msg::PlannerStatus> status_reader{p, topics::planning_status, [this](const auto& m, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    status = m;
    ++statuses;
  }};
  // Odometry of a drone at rest at `at`, heading `yaw_rad`.
  static nav_msgs::msg::Odometry odometry(const Eigen::Vector3d& at, double yaw_rad) {
    nav_msgs::msg::Odometry o;
    o.header().frame_id("world");
    o.pose().pose().position().x(at.x());
    o.pose().pose().position().y(at.y());
    o.pose().pose().position().z(at.z());
    o.pose().pose().orientation().z(std::sin(yaw_rad / 2));
    o.pose().pose().orientation().w(std::cos(yaw_rad / 2));
    return o;
  }
};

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
// (+3.48) below the 0.5 threshold in 9 scans that see through it (8 leave it at +0.24), so the door
// is in map/local after the eighth scan the map took in and gone after the ninth. The planning side: a goal behind the
// wall, refused or waited on while the door is shut, gets a path through the doorway once it is open.
TEST(MapToPlan, ADoorThatOpensLeavesTheLocalMapOnTheNinthScanAndThePlannerFliesThroughIt) {
  MapAndPlan rig;
  auto& mapping = rig.mapping; auto& planning = rig.planning; auto& clouds = rig.clouds;
  auto& odom = rig.odom; auto& goals = rig.goals; auto& mutex = rig.mutex; auto& local = rig.local;
  auto& path = rig.path; auto& status = rig.status;
  ASSERT_TRUE(clouds.wait_for_matched(1, 20s)) << mapping.output();
  ASSERT_TRUE(goals.wait_for_matched(1, 20s)) << planning.output();
  const auto o = MapAndPlan::odometry(Eigen::Vector3d(0, 0, kEye), 0);
  mri::test::Repeat odometry(20ms, [&] { odom.write(o); });
  // Each scan goes out stamped, and the next only once map/local carries that stamp (the mapping
  // service stamps map/local with its newest inserted cloud): the count of scans is what the map
  // took in, however fast this machine maps (the service drops a cloud it cannot keep up with).
  // Clouds are best effort and go in several fragments, so one can be lost on a busy machine: a scan
  // that map/local has not taken after 3 s goes out again, with its own stamp.
  std::int32_t stamp_s = 0;
  auto feed = [&](mri_msgs::msg::SensorCloud c, int n) {
    for (int i = 0; i < n; ++i) {
      c.header().stamp().sec(++stamp_s);
      const std::int32_t sent = stamp_s;
      auto taken = [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return local && local->header().stamp().sec() >= sent;
      };
      bool ok = false;
      for (int attempt = 0; attempt < 5 && !ok; ++attempt) {
        clouds.write(c);
        ok = eventually(taken, 3s);
      }
      if (!ok) return false;
    }
    return true;
  };

  const auto shut = scan(false), open = scan(true);
  // The door shut: seen often enough to be clamped occupied.
  ASSERT_TRUE(feed(shut, 15)) << mapping.output();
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

  // The door opens: eight scans through it leave the panel, the ninth takes it away.
  ASSERT_TRUE(feed(open, 8)) << mapping.output();
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_GT(door_voxels(*local), 300u) << "the door went before the ninth scan through it";
  }
  ASSERT_TRUE(feed(open, 1)) << mapping.output();
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(door_voxels(*local), 0u) << "door voxels left in map/local after 9 scans through the open door";
  }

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

namespace {

// A wall 0.1 m thick and 4 m high through (1.5, 0), at `angle_rad` to the voxel grid, 2 m long each
// way from a gap of `gap_m`; a back wall 2.15 m behind it and the floor. The drone stands 1.5 m in
// front of the gap and faces it (yaw -angle_rad), so the camera observes the space behind the gap
// across its whole width.
struct SlantedWall {
  double angle_rad, gap_m;
  Eigen::Vector3d normal{std::cos(angle_rad), -std::sin(angle_rad), 0}, along{std::sin(angle_rad), std::cos(angle_rad), 0};
  Eigen::Vector3d mid{1.5, 0, 0};
  Eigen::Vector3d drone = mid - 1.5 * normal + Eigen::Vector3d(0, 0, kEye);
  // Where p lies along the wall, from the gap's centre.
  double at(const Eigen::Vector3d& p) const { return (p - mid).dot(along); }
};

// The entry distance of the ray eye + t d into the box |(q - c) . n| <= h_n, a_lo <= (q - c) . a <=
// a_hi, 0 <= z <= z_hi, or infinity.
double ray_box(const Eigen::Vector3d& eye, const Eigen::Vector3d& d, const Eigen::Vector3d& c, const Eigen::Vector3d& n,
               double h_n, const Eigen::Vector3d& a, double a_lo, double a_hi, double z_hi) {
  double t0 = 0, t1 = INFINITY;
  auto slab = [&](double origin, double dir, double lo, double hi) {
    if (std::abs(dir) < 1e-12) return origin >= lo && origin <= hi;
    double ta = (lo - origin) / dir, tb = (hi - origin) / dir;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    return t0 <= t1;
  };
  const Eigen::Vector3d o = eye - c;
  if (!slab(o.dot(n), d.dot(n), -h_n, h_n) || !slab(o.dot(a), d.dot(a), a_lo, a_hi) || !slab(eye.z(), d.z(), 0, z_hi))
    return INFINITY;
  return t0;
}

mri_msgs::msg::SensorCloud slanted_scan(const SlantedWall& w) {
  const Eigen::Vector3d eye = w.drone;
  const Eigen::Vector3d forward = w.normal, left = Eigen::Vector3d::UnitZ().cross(w.normal);  // the camera's x and y in W
  std::vector<float> xyz;
  const double step = 0.6 * M_PI / 180;
  for (double az = -50 * M_PI / 180; az <= 50 * M_PI / 180; az += step)
    for (double el = -35 * M_PI / 180; el <= 35 * M_PI / 180; el += step) {
      const Eigen::Vector3d dc(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));  // camera frame
      const Eigen::Vector3d d = dc.x() * forward + dc.y() * left + dc.z() * Eigen::Vector3d::UnitZ();
      double t = d.z() < 0 ? -kEye / d.z() : INFINITY;  // the floor
      t = std::min(t, ray_box(eye, d, w.mid, w.normal, 0.05, w.along, w.gap_m / 2, 2.0, 4.0));
      t = std::min(t, ray_box(eye, d, w.mid, w.normal, 0.05, w.along, -2.0, -w.gap_m / 2, 4.0));
      t = std::min(t, ray_box(eye, d, w.mid + 2.15 * w.normal, w.normal, 0.05, w.along, -3, 3, 4.0));
      if (!std::isfinite(t)) continue;
      const Eigen::Vector3d p = t * dc;
      xyz.insert(xyz.end(), {float(p.x()), float(p.y()), float(p.z())});
    }
  return mri::test::sensor_cloud(xyz, 1, eye.x(), eye.y(), eye.z(), std::sin(-w.angle_rad / 2), std::cos(-w.angle_rad / 2));
}

}  // namespace

// The paper's 0.68 m gap, in a wall at 30 and at 45 degrees to the voxel grid, as the mapping service
// maps it from depth scans, and the planning service with its shipped config: a goal behind the wall
// gets a path through the gap that keeps the robot's radius from both ends of the wall. A 0.40 m gap,
// where the drone's 0.25 m of clearance cannot fit, gets no path across the wall.
TEST(MapToPlan, ThePapersGapAtAnAngleToTheGridIsFlownThroughAndAFortyCentimetreGapIsNot) {
  for (const auto& [deg, gap] : std::vector<std::pair<double, double>>{{30, 0.68}, {45, 0.68}, {30, 0.40}, {45, 0.40}}) {
    SCOPED_TRACE(std::to_string(static_cast<int>(deg)) + " degrees, gap " + std::to_string(gap) + " m");
    MapAndPlan rig;
    auto& mapping = rig.mapping; auto& planning = rig.planning; auto& clouds = rig.clouds;
    auto& odom = rig.odom; auto& goals = rig.goals; auto& mutex = rig.mutex; auto& path = rig.path;
    auto& status = rig.status; auto& statuses = rig.statuses;
    ASSERT_TRUE(clouds.wait_for_matched(1, 20s)) << mapping.output();
    ASSERT_TRUE(goals.wait_for_matched(1, 20s)) << planning.output();
    const SlantedWall wall{deg * M_PI / 180, gap};
    const auto o = MapAndPlan::odometry(wall.drone, -wall.angle_rad);
    mri::test::Repeat odometry(20ms, [&] { odom.write(o); });
    const auto cloud = slanted_scan(wall);
    mri::test::Repeat scanning(100ms, [&] { clouds.write(cloud); });
    std::this_thread::sleep_for(2s);  // the wall seen 20 times: clamped occupied, the space through the gap free
    mri_msgs::msg::Goal g;
    g.goal_id(9);
    g.action(1);
    const Eigen::Vector3d goal = wall.mid + 1.3 * wall.normal + Eigen::Vector3d(0, 0, kEye);  // 1.3 m behind the gap
    g.position().x(goal.x());
    g.position().y(goal.y());
    g.position().z(goal.z());
    goals.write(g);
    // The planner's answer for goal 9: following (with a path), or, for the narrow gap, anything but a
    // path across the wall within the same time.
    const bool following = eventually([&] {
      std::lock_guard<std::mutex> lock(mutex);
      return status && status->goal_id() == 9u && status->state() == 2 && path.poses().size() >= 2;  // FOLLOWING
    }, 15s);
    std::lock_guard<std::mutex> lock(mutex);
    ASSERT_TRUE(status.has_value()) << planning.output();
    EXPECT_EQ(status->goal_id(), 9u);
    int crossings = 0;
    const auto& ps = path.poses();
    auto point = [](const auto& pose) {
      return Eigen::Vector3d(pose.pose().position().x(), pose.pose().position().y(), pose.pose().position().z());
    };
    for (std::size_t i = 1; i < ps.size(); ++i) {
      const Eigen::Vector3d a = point(ps[i - 1]), b = point(ps[i]);
      const double da = (a - wall.mid).dot(wall.normal), db = (b - wall.mid).dot(wall.normal);
      if (da * db > 0 || std::abs(db - da) < 1e-9) continue;
      const Eigen::Vector3d x = a + (b - a) * (da / (da - db));
      ++crossings;
      // The crossing keeps the drone's radius (0.2 m) from both ends of the wall.
      EXPECT_LT(std::abs(wall.at(x)), gap / 2 - 0.2) << "crossing the wall " << wall.at(x) << " m from the gap's centre";
    }
    if (gap > 0.5) {
      EXPECT_TRUE(following) << "state " << int(status->state()) << ": " << status->detail() << "\n" << planning.output();
      EXPECT_EQ(crossings, 1) << "the path does not cross the wall";
      if (!ps.empty()) {
        EXPECT_GT((point(ps.back()) - wall.mid).dot(wall.normal), 1.0);
      }
    } else {
      EXPECT_EQ(crossings, 0) << "a path through a gap narrower than the drone's clearance";
      EXPECT_GT(statuses, 0u);
    }
  }
}

// The planner sees what lies just beyond its horizon: a wall 3.05 m ahead, a goal 2.9 m ahead (0.15 m
// in front of it, inside the drone's 0.25 m of clearance). With the shipped configs, map/local
// (radius 3.5 m) holds the wall, and the goal is refused as occupied; with map/local cut at the
// horizon (3.0 m) the wall was not in it and the goal was accepted.
TEST(MapToPlan, AWallJustBeyondTheHorizonIsInTheLocalMapAndAGoalAtItIsRefused) {
  MapAndPlan rig;
  auto& mapping = rig.mapping; auto& planning = rig.planning; auto& clouds = rig.clouds;
  auto& odom = rig.odom; auto& goals = rig.goals; auto& mutex = rig.mutex; auto& status = rig.status;
  auto& local = rig.local;
  ASSERT_TRUE(clouds.wait_for_matched(1, 20s)) << mapping.output();
  ASSERT_TRUE(goals.wait_for_matched(1, 20s)) << planning.output();
  const auto o = MapAndPlan::odometry(Eigen::Vector3d(0, 0, kEye), 0);
  mri::test::Repeat odometry(20ms, [&] { odom.write(o); });
  // The wall x = 3.05 (|y| <= 3, z <= 4) and the floor, from the camera at (0, 0, 1) looking along +x.
  std::vector<float> xyz;
  const double step = 0.6 * M_PI / 180;
  for (double az = -50 * M_PI / 180; az <= 50 * M_PI / 180; az += step)
    for (double el = -35 * M_PI / 180; el <= 35 * M_PI / 180; el += step) {
      const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      double t = d.z() < 0 ? -kEye / d.z() : INFINITY;
      const double tw = 3.05 / d.x();
      const Eigen::Vector3d at = Eigen::Vector3d(0, 0, kEye) + tw * d;
      if (tw < t && std::abs(at.y()) <= 3 && at.z() >= 0 && at.z() <= 4) t = tw;
      if (std::isfinite(t)) xyz.insert(xyz.end(), {float(t * d.x()), float(t * d.y()), float(t * d.z())});
    }
  const auto cloud = mri::test::sensor_cloud(xyz, 1, 0, 0, kEye);
  mri::test::Repeat scanning(100ms, [&] { clouds.write(cloud); });
  std::this_thread::sleep_for(2s);
  {
    std::lock_guard<std::mutex> lock(mutex);
    ASSERT_TRUE(local.has_value()) << mapping.output();
    std::size_t wall = 0;
    for (std::size_t i = 0; i + 2 < local->occupied_xyz().size(); i += 3)
      wall += std::abs(local->occupied_xyz()[i] - 3.05) < 0.1 && std::abs(local->occupied_xyz()[i + 1]) < 0.5;
    EXPECT_GT(wall, 100u) << "the wall 3.05 m ahead is not in map/local (radius " << local->radius_m() << " m)";
  }
  mri_msgs::msg::Goal g;
  g.goal_id(12);
  g.action(1);
  g.position().x(2.9);
  g.position().z(kEye);
  goals.write(g);
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return status && status->goal_id() == 12u && status->state() != 1;  // answered, not just planning
  }, 10s)) << planning.output();
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(status->state(), 4) << status->detail();   // FAILED
  EXPECT_EQ(status->reason(), 3) << status->detail();  // GOAL_OCCUPIED
}
