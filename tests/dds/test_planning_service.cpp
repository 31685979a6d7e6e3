// The planning service as a real process over real DDS, fed by a mapping-like publisher.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <fstream>
#include <optional>
#include <thread>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "process.hpp"
#include "slanted_wall.hpp"

namespace md = mri::dds;
namespace topics = mri::dds::topics;
using mri::test::bin_dir;
using mri::test::eventually;
using mri::test::Process;
using mri::test::test_env;
using namespace std::chrono_literals;

namespace {
// The wall x ~ 1.5 m with a 1 m gap centred at y = 1 m (voxel centres on the 5 cm lattice).
mri_msgs::msg::LocalMap wall_map(double cx, double cy) {
  mri_msgs::msg::LocalMap m;
  m.header().frame_id("world");
  m.resolution_m(0.05);
  m.radius_m(3.0);
  m.center().x(cx);
  m.center().y(cy);
  m.center().z(1.0);
  for (int ix = 30; ix <= 31; ++ix)
    for (int iy = -60; iy < 60; ++iy) {
      const double y = (iy + 0.5) * 0.05;
      if (y > 0.5 && y < 1.5) continue;
      for (int iz = 0; iz < 40; ++iz)
        for (double v : {(ix + 0.5) * 0.05, y, (iz + 0.5) * 0.05}) m.occupied_xyz().push_back(static_cast<float>(v));
    }
  return m;
}
}  // namespace

TEST(PlanningService, AGoalYieldsAValidPathAndTheStatusFollowsTheDroneToTheGoal) {
  const std::string cfg = ::testing::TempDir() + "planning_test.yaml";
  std::ofstream(cfg) << "planning:\n  region: disc\n  altitude_m: 1.0\n  seed: 7\n";
  Process svc({bin_dir() + "/mri_planning", "--config", cfg}, test_env());
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<mri_msgs::msg::LocalMap> map(p, topics::map_local);
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  md::Writer<mri_msgs::msg::Goal> goal(p, topics::planning_goal);
  std::mutex mutex;
  std::vector<std::uint8_t> states;
  nav_msgs::msg::Path path;
  md::Reader<mri_msgs::msg::PlannerStatus> status(p, topics::planning_status, [&](const auto& s, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    if (states.empty() || states.back() != s.state()) states.push_back(s.state());
  });
  md::Reader<nav_msgs::msg::Path> paths(p, topics::planning_path, [&](const auto& m, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    path = m;
  });
  ASSERT_TRUE(goal.wait_for_matched(1, 20s)) << svc.output();
  std::array<double, 3> drone{0, 0, 1};
  mri::test::Repeat feeder(100ms, [&] {
    std::array<double, 3> d;
    {
      std::lock_guard<std::mutex> lock(mutex);
      d = drone;
    }
    nav_msgs::msg::Odometry o;
    o.pose().pose().position().x(d[0]);
    o.pose().pose().position().y(d[1]);
    o.pose().pose().position().z(d[2]);
    o.pose().pose().orientation().w(1);
    odom.write(o);
    map.write(wall_map(d[0], d[1]));
  });
  std::this_thread::sleep_for(500ms);
  mri_msgs::msg::Goal g;
  g.goal_id(1);
  g.action(1);
  g.position().x(2.5);
  g.position().z(1.0);
  goal.write(g);
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return path.poses().size() >= 2;
  }, 10s)) << svc.output();
  std::vector<std::array<double, 3>> pts;
  {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& ps : path.poses()) pts.push_back({ps.pose().position().x(), ps.pose().position().y(), ps.pose().position().z()});
  }
  // Through the gap, never through the wall.
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const auto& a = pts[i - 1];
    const auto& b = pts[i];
    if ((a[0] - 1.55) * (b[0] - 1.55) <= 0 && std::abs(b[0] - a[0]) > 1e-9) {
      const double y = a[1] + (b[1] - a[1]) * (1.55 - a[0]) / (b[0] - a[0]);
      EXPECT_GT(y, 0.5 + 0.25 - 0.05);
      EXPECT_LT(y, 1.5 - 0.25 + 0.05);
    }
  }
  // The drone follows the setpoints one by one.
  for (const auto& pt : pts) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      drone = pt;
    }
    std::this_thread::sleep_for(150ms);
  }
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return !states.empty() && states.back() == 3;  // REACHED
  }, 10s)) << svc.output();
  feeder.stop();
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_NE(std::find(states.begin(), states.end(), 2), states.end());  // FOLLOWING came before
}

TEST(PlanningService, AGoalOutsideTheGeofenceIsRefusedWithItsReason) {
  Process svc({bin_dir() + "/mri_planning"}, test_env());
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<mri_msgs::msg::LocalMap> map(p, topics::map_local);
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  md::Writer<mri_msgs::msg::Goal> goal(p, topics::planning_goal);
  std::mutex mutex;
  std::optional<mri_msgs::msg::PlannerStatus> last;
  md::Reader<mri_msgs::msg::PlannerStatus> status(p, topics::planning_status, [&](const auto& s, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    last = s;
  });
  ASSERT_TRUE(goal.wait_for_matched(1, 20s));
  nav_msgs::msg::Odometry o;
  o.pose().pose().position().z(1.0);
  o.pose().pose().orientation().w(1);
  odom.write(o);
  map.write(wall_map(0, 0));
  std::this_thread::sleep_for(300ms);
  odom.write(o);
  mri_msgs::msg::Goal g;
  g.goal_id(9);
  g.action(1);
  g.position().x(1000);
  goal.write(g);
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return last && last->goal_id() == 9 && last->state() == 4;
  }, 10s));
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(last->reason(), 6);  // REASON_GOAL_INVALID
  EXPECT_NE(last->detail().find("geofence"), std::string::npos);
}

TEST(PlanningService, EveryGoalIsAnsweredWithItsIdAndAnEndedGoalLeavesNoPath) {
  // Against the running service with the shipped config: goal 66 is followed; goal 67 (NaN) and goal
  // 68 (30 m outside the geofence) each get a failed status with their own id, and goal 66's path is
  // replaced by an empty one. Goal 71 is reached and its path cleared; with the drone then 1 m to the
  // side, goal 72 is planned, not taken for a bypass of 71's path. A cancel carries the cancel's id.
  Process svc({bin_dir() + "/mri_planning"}, test_env());
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<mri_msgs::msg::LocalMap> map(p, topics::map_local);
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  md::Writer<mri_msgs::msg::Goal> goal(p, topics::planning_goal);
  std::mutex mutex;
  std::vector<mri_msgs::msg::PlannerStatus> statuses;
  std::optional<std::size_t> path_size;
  md::Reader<mri_msgs::msg::PlannerStatus> status(p, topics::planning_status, [&](const auto& s, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    statuses.push_back(s);
  });
  md::Reader<nav_msgs::msg::Path> paths(p, topics::planning_path, [&](const auto& m, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    path_size = m.poses().size();
  });
  ASSERT_TRUE(goal.wait_for_matched(1, 20s)) << svc.output();
  ASSERT_TRUE(status.wait_for_matched(1, 20s)) << svc.output();
  std::array<double, 3> drone{0, 0, 1};
  mri::test::Repeat feeder(100ms, [&] {
    std::array<double, 3> d;
    {
      std::lock_guard<std::mutex> lock(mutex);
      d = drone;
    }
    nav_msgs::msg::Odometry o;
    o.pose().pose().position().x(d[0]);
    o.pose().pose().position().y(d[1]);
    o.pose().pose().position().z(d[2]);
    o.pose().pose().orientation().w(1);
    odom.write(o);
    mri_msgs::msg::LocalMap m;  // open space, observed everywhere
    m.header().frame_id("world");
    m.resolution_m(0.05);
    m.radius_m(3.0);
    m.center().x(d[0]);
    m.center().y(d[1]);
    m.center().z(d[2]);
    map.write(m);
  });
  auto send = [&](std::uint32_t id, double x, double y, std::uint8_t action = 1) {
    mri_msgs::msg::Goal g;
    g.goal_id(id);
    g.action(action);
    g.position().x(x);
    g.position().y(y);
    g.position().z(1.0);
    goal.write(g);
  };
  auto latest = [&](std::uint32_t id, std::uint8_t state) {
    return eventually([&] {
      std::lock_guard<std::mutex> lock(mutex);
      return !statuses.empty() && statuses.back().goal_id() == id && statuses.back().state() == state;
    }, 10s);
  };
  std::this_thread::sleep_for(500ms);
  send(66, 2.0, 0.0);
  ASSERT_TRUE(latest(66, 2)) << svc.output();  // FOLLOWING
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return path_size && *path_size >= 2;
  }, 10s));
  send(67, std::nan(""), 0.0);
  ASSERT_TRUE(latest(67, 4)) << svc.output();  // FAILED
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(statuses.back().reason(), 6);  // REASON_GOAL_INVALID
  }
  EXPECT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return path_size && *path_size == 0;
  }, 10s));
  send(68, 30.0, 0.0);
  ASSERT_TRUE(latest(68, 4)) << svc.output();
  send(69, 0, 0, 2);  // cancel goal 69
  ASSERT_TRUE(latest(69, 4)) << svc.output();
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(statuses.back().reason(), 7);  // REASON_CANCELLED
  }
  send(71, 1.0, 0.0);
  ASSERT_TRUE(latest(71, 2)) << svc.output();
  {
    std::lock_guard<std::mutex> lock(mutex);
    drone = {0.95, 0.0, 1.0};
  }
  ASSERT_TRUE(latest(71, 3)) << svc.output();  // REACHED
  EXPECT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return path_size && *path_size == 0;
  }, 10s));
  {
    std::lock_guard<std::mutex> lock(mutex);
    drone = {0.95, 1.0, 1.0};
  }
  std::this_thread::sleep_for(300ms);
  send(72, 1.0, -1.5);
  ASSERT_TRUE(latest(72, 2)) << svc.output();  // following, not paused
  feeder.stop();
}

TEST(PlanningService, ThePapersGapAtAnAngleToTheGridGetsAPathAndAFortyCentimetreGapNone) {
  // map/local holds a wall from the floor to above the geofence, at 30 or 45 degrees to the voxel
  // grid, every voxel whose cube touches it marked (tests/support/slanted_wall.hpp). With the shipped
  // config, a goal behind the 0.68 m gap is followed on a path through it that keeps the drone's
  // radius from both ends of the wall; behind a 0.40 m gap no path crosses the wall. (With the
  // clearance rule "centre distance less one voxel", 30 degrees at these grid offsets was refused as
  // unreachable.)
  struct Case {
    double deg, offset_m, gap_m;
  };
  for (const auto& [deg, offset, gap] : std::vector<Case>{{30, 0.017, 0.68}, {30, 0.031, 0.68}, {45, 0, 0.68}, {30, 0.017, 0.40}, {45, 0, 0.40}}) {
    SCOPED_TRACE(std::to_string(static_cast<int>(deg)) + " degrees, grid offset " + std::to_string(offset) + " m, gap " +
                 std::to_string(gap) + " m");
    const double a = deg * M_PI / 180;
    Process svc({bin_dir() + "/mri_planning"}, test_env());
    md::Participant p(mri::test::dds_config(), "test");
    md::Writer<mri_msgs::msg::LocalMap> map(p, topics::map_local);
    md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
    md::Writer<mri_msgs::msg::Goal> goal(p, topics::planning_goal);
    std::mutex mutex;
    std::optional<mri_msgs::msg::PlannerStatus> last;
    nav_msgs::msg::Path path;
    md::Reader<mri_msgs::msg::PlannerStatus> status(p, topics::planning_status, [&](const auto& s, const auto&) {
      std::lock_guard<std::mutex> lock(mutex);
      last = s;
    });
    md::Reader<nav_msgs::msg::Path> paths(p, topics::planning_path, [&](const auto& m, const auto&) {
      std::lock_guard<std::mutex> lock(mutex);
      path = m;
    });
    ASSERT_TRUE(goal.wait_for_matched(1, 20s)) << svc.output();
    mri_msgs::msg::LocalMap m;
    m.header().frame_id("world");
    m.resolution_m(0.05);
    m.radius_m(3.5);
    m.center().z(1.0);
    m.occupied_xyz(mri::test::slanted_wall_voxels(a, gap, offset, 0.05, 0, 66));
    nav_msgs::msg::Odometry o;
    o.pose().pose().position().z(1.0);
    o.pose().pose().orientation().w(1);
    mri::test::Repeat feeder(100ms, [&] {
      odom.write(o);
      map.write(m);
    });
    std::this_thread::sleep_for(500ms);
    mri_msgs::msg::Goal g;
    g.goal_id(3);
    g.action(1);
    g.position().x(2.8);
    g.position().z(1.0);
    goal.write(g);
    const bool following = eventually([&] {
      std::lock_guard<std::mutex> lock(mutex);
      return last && last->goal_id() == 3u && last->state() == 2 && path.poses().size() >= 2;  // FOLLOWING
    }, 10s);
    feeder.stop();
    std::lock_guard<std::mutex> lock(mutex);
    ASSERT_TRUE(last.has_value()) << svc.output();
    const Eigen::Vector3d mid(1.5 + offset, 0.7 * offset, 0), normal(std::cos(a), -std::sin(a), 0), along(std::sin(a), std::cos(a), 0);
    int crossings = 0;
    for (std::size_t i = 1; i < path.poses().size(); ++i) {
      const auto& pa = path.poses()[i - 1].pose().position();
      const auto& pb = path.poses()[i].pose().position();
      const Eigen::Vector3d pa3(pa.x(), pa.y(), pa.z()), pb3(pb.x(), pb.y(), pb.z());
      const double da = (pa3 - mid).dot(normal), db = (pb3 - mid).dot(normal);
      if (da * db > 0 || std::abs(db - da) < 1e-9) continue;
      const Eigen::Vector3d x = pa3 + (pb3 - pa3) * (da / (da - db));
      ++crossings;
      EXPECT_LT(std::abs((x - mid).dot(along)), gap / 2 - 0.2) << "crossing the wall off the gap's centre";
    }
    if (gap > 0.5) {
      EXPECT_TRUE(following) << "state " << int(last->state()) << ": " << last->detail() << "\n" << svc.output();
      EXPECT_EQ(crossings, 1);
    } else {
      EXPECT_EQ(crossings, 0) << "a path through a gap narrower than the drone's clearance";
      EXPECT_NE(last->state(), 2) << "following a path behind a 0.40 m gap";
    }
  }
}

TEST(PlanningService, APathAMapHasBlockedIsNeverFollowedAfterAFailedReplan) {
  // Against the running service with the shipped config: goal 1 straight ahead in open space is
  // followed. Then map/local shows a wall across the path (x = 1.2, y from -1.0 to 0.3, floor to above
  // the geofence) and a voxel 0.2 m from the drone, and no further map comes: every replan fails
  // (start occupied, not final). Until the drone moves clear, the status must not return to following
  // the path through the wall; once it has, the new path goes around the wall.
  Process svc({bin_dir() + "/mri_planning"}, test_env());
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<mri_msgs::msg::LocalMap> map(p, topics::map_local);
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  md::Writer<mri_msgs::msg::Goal> goal(p, topics::planning_goal);
  std::mutex mutex;
  std::vector<mri_msgs::msg::PlannerStatus> statuses;
  nav_msgs::msg::Path path;
  std::vector<nav_msgs::msg::Path> paths_while_following;
  md::Reader<nav_msgs::msg::Path> paths(p, topics::planning_path, [&](const auto& m, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    path = m;
  });
  md::Reader<mri_msgs::msg::PlannerStatus> status(p, topics::planning_status, [&](const auto& s, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    statuses.push_back(s);
    if (s.state() == 2) paths_while_following.push_back(path);
  });
  ASSERT_TRUE(goal.wait_for_matched(1, 20s)) << svc.output();
  auto local_map = [](const std::vector<float>& voxels) {
    mri_msgs::msg::LocalMap m;
    m.header().frame_id("world");
    m.resolution_m(0.05);
    m.radius_m(3.5);
    m.center().z(1.0);
    m.occupied_xyz(voxels);
    return m;
  };
  std::array<double, 3> drone{0, 0, 1};
  auto send_odometry = [&] {
    nav_msgs::msg::Odometry o;
    {
      std::lock_guard<std::mutex> lock(mutex);
      o.pose().pose().position().x(drone[0]);
      o.pose().pose().position().y(drone[1]);
      o.pose().pose().position().z(drone[2]);
    }
    o.pose().pose().orientation().w(1);
    odom.write(o);
  };
  const auto open = local_map({-3.025f, -3.025f, 0.025f});  // one voxel far away: a map, and open space
  mri::test::Repeat feeder(100ms, [&] {
    send_odometry();
    map.write(open);
  });
  std::this_thread::sleep_for(500ms);
  mri_msgs::msg::Goal g;
  g.goal_id(1);
  g.action(1);
  g.position().x(2.5);
  g.position().z(1.0);
  goal.write(g);
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return !statuses.empty() && statuses.back().goal_id() == 1u && statuses.back().state() == 2 && path.poses().size() >= 2;
  }, 10s)) << svc.output();
  feeder.stop();

  std::vector<float> blocked;
  for (int ix = 23; ix <= 24; ++ix)          // x 1.15 .. 1.25
    for (int iy = -20; iy < 6; ++iy)         // y -1.0 .. 0.3
      for (int iz = 0; iz < 66; ++iz)        // z 0 .. 3.3
        blocked.insert(blocked.end(), {float((ix + 0.5) * 0.05), float((iy + 0.5) * 0.05), float((iz + 0.5) * 0.05)});
  blocked.insert(blocked.end(), {0.025f, 0.225f, 1.025f});  // 0.2 m from the drone
  const auto wall = local_map(blocked);
  std::size_t mark;
  {
    std::lock_guard<std::mutex> lock(mutex);
    mark = statuses.size();
    paths_while_following.clear();
  }
  for (int i = 0; i < 3; ++i) {  // best effort: sent a few times, then no more maps
    map.write(wall);
    send_odometry();
    std::this_thread::sleep_for(100ms);
  }
  mri::test::Repeat still(100ms, send_odometry);
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(mutex);
    for (std::size_t i = mark; i < statuses.size(); ++i)
      if (statuses[i].reason() == 2) return true;  // REASON_START_OCCUPIED
    return false;
  }, 5s)) << svc.output();
  std::this_thread::sleep_for(2s);  // replans every 0.5 s fail; odometry only
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_NE(statuses.back().state(), 2) << "following again with no new map: " << statuses.back().detail();
    EXPECT_TRUE(paths_while_following.empty()) << "the path through the wall was followed after the failed replan";
  }
  // The drone moves clear of the voxel: a new path, around the wall.
  {
    std::lock_guard<std::mutex> lock(mutex);
    drone = {0, -0.6, 1};
  }
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return statuses.back().state() == 2 && !paths_while_following.empty();
  }, 10s)) << svc.output();
  still.stop();
  std::lock_guard<std::mutex> lock(mutex);
  const auto& ps = path.poses();
  ASSERT_GE(ps.size(), 2u);
  for (std::size_t i = 1; i < ps.size(); ++i) {
    const auto& a = ps[i - 1].pose().position();
    const auto& b = ps[i].pose().position();
    if ((a.x() - 1.2) * (b.x() - 1.2) > 0 || std::abs(b.x() - a.x()) < 1e-9) continue;
    const double s = (1.2 - a.x()) / (b.x() - a.x());
    const double y = a.y() + s * (b.y() - a.y());
    EXPECT_TRUE(y < -1.0 - 0.2 || y > 0.3 + 0.2) << "the new path crosses the wall at y = " << y;
  }
}
