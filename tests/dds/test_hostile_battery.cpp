// The whole pipeline against hostile input over real DDS: mapping, planning, admittance, the headset
// gateway and the PX4 bridge run as processes while a battery publishes malformed samples of every
// kind on every topic they read, between good ones. Nothing may crash, no output may carry a NaN or
// an Inf, and every service must count what it rejected on `diagnostics`.
// (The gateway's WebSocket side has its own battery in test_gateway_service.cpp and a fuzz target.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "msg/cloud.hpp"
#include "process.hpp"

namespace md = mri::dds;
namespace topics = mri::dds::topics;
using mri::test::bin_dir;
using mri::test::eventually;
using mri::test::Process;
using mri::test::test_env;
using namespace std::chrono_literals;

namespace {

const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

mri_msgs::msg::SensorCloud cloud(const std::vector<float>& xyz, std::uint8_t source) {
  mri_msgs::msg::SensorCloud c;
  c.header().frame_id(source == 1 ? "camera" : "sr");
  c.source(source);
  c.sensor_pose().orientation().w(1);
  c.sensor_pose().position().z(1);
  mri::msg::fill_xyz(c.cloud(), xyz.data(), static_cast<std::uint32_t>(xyz.size() / 3));
  return c;
}

// Every malformed cloud: non-finite points, empty, sizes that disagree with the data, missing or
// misplaced fields, big-endian, a broken sensor pose, an unknown source.
std::vector<mri_msgs::msg::SensorCloud> bad_clouds(std::uint8_t source) {
  std::vector<mri_msgs::msg::SensorCloud> out;
  const std::vector<float> wall = {2, 0, 1, 2, 0.1f, 1, 2, -0.1f, 1};
  auto c = cloud({NAN, 0, 1, INFINITY, 0, 1, 2, -INFINITY, 1}, source);  // every point non-finite
  out.push_back(c);
  out.push_back(cloud({}, source));                                      // empty
  c = cloud(wall, source);
  c.cloud().width(1000000);                                              // claims far more than it holds
  out.push_back(c);
  c = cloud(wall, source);
  c.cloud().point_step(0);
  out.push_back(c);
  c = cloud(wall, source);
  c.cloud().fields().erase(c.cloud().fields().begin());                 // no x
  out.push_back(c);
  c = cloud(wall, source);
  c.cloud().fields()[2].offset(4000);                                    // z outside the point
  out.push_back(c);
  c = cloud(wall, source);
  c.cloud().is_bigendian(true);
  out.push_back(c);
  c = cloud(wall, source);
  c.sensor_pose().orientation().w(0);                                    // zero quaternion
  out.push_back(c);
  c = cloud(wall, source);
  c.sensor_pose().position().x(kNan);
  out.push_back(c);
  c = cloud(wall, source);
  c.source(99);
  out.push_back(c);
  return out;
}

bool finite(const geometry_msgs::msg::Point& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }
bool finite(const geometry_msgs::msg::Vector3& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }

}  // namespace

TEST(HostileBattery, NothingCrashesNoOutputCarriesNanAndEveryRejectionIsCounted) {
  const std::string src = MRI_SOURCE_DIR;
  const std::string dir = ::testing::TempDir();
  std::ofstream(dir + "battery_gateway.yaml") << "headset_gateway:\n  port: 0\n";
  std::vector<std::unique_ptr<Process>> services;
  for (const auto& [bin, cfg] : std::vector<std::pair<std::string, std::string>>{
           {"mri_mapping", src + "/config/mapping.yaml"},
           {"mri_planning", src + "/config/planning.yaml"},
           {"mri_admittance", src + "/config/admittance.yaml"},
           {"mri_headset_gateway", dir + "battery_gateway.yaml"},
           {"mri_px4_bridge", src + "/config/px4_bridge.yaml"}})
    services.push_back(std::make_unique<Process>(std::vector<std::string>{bin_dir() + "/" + bin, "--config", cfg}, test_env()));

  md::Participant p(mri::test::dds_config(), "battery");
  md::Writer<nav_msgs::msg::Odometry> odometry(p, topics::robot_odometry);
  md::Writer<mri_msgs::msg::SensorCloud> robot_points(p, topics::robot_points), headset_points(p, topics::headset_points);
  md::Writer<mri_msgs::msg::VirtualForce> force(p, topics::headset_force);
  md::Writer<mri_msgs::msg::Goal> goal(p, topics::planning_goal);
  md::Writer<mri_msgs::msg::InteractionMode> mode(p, topics::control_mode);
  md::Writer<nav_msgs::msg::Path> path(p, topics::planning_path);
  md::Writer<mri_msgs::msg::LocalMap> local_map(p, topics::map_local);
  md::Writer<mri_msgs::msg::MapCommand> map_command(p, topics::map_command);
  md::Writer<mri_msgs::msg::Setpoint> setpoint(p, topics::control_setpoint);
  md::Writer<px4_msgs::msg::VehicleOdometry> px4_odometry(p, "/fmu/out/vehicle_odometry", md::QosProfile::px4_out);

  // What comes out, checked sample by sample.
  std::mutex mutex;
  std::vector<std::string> bad_outputs;
  std::map<std::string, std::map<std::string, std::uint64_t>> counters;
  std::map<std::string, int> outputs;
  auto flag = [&](const std::string& what) {
    std::lock_guard<std::mutex> l(mutex);
    if (bad_outputs.size() < 20) bad_outputs.push_back(what);
  };
  auto count = [&](const char* topic) {
    std::lock_guard<std::mutex> l(mutex);
    ++outputs[topic];
  };
  md::Reader<mri_msgs::msg::AdmittanceState> state_reader(p, topics::control_state, [&](const auto& s, const auto&) {
    count("control/state");
    if (!finite(s.commanded_position()) || !finite(s.commanded_velocity()) || !finite(s.user_force()) || !finite(s.repulsive_force()))
      flag("control/state with a non-finite field");
  });
  // map/local is both an output (mapping's) and a hostile input (the battery's own writer): only
  // mapping's samples count.
  const auto own_map = local_map.native()->get_instance_handle();
  md::Reader<mri_msgs::msg::LocalMap> map_reader(p, topics::map_local, [&](const auto& m, const auto& info) {
    if (info.publication_handle == own_map) return;
    count("map/local");
    for (float v : m.occupied_xyz())
      if (!std::isfinite(v)) return flag("map/local with a non-finite voxel");
  });
  const auto own_path = path.native()->get_instance_handle();
  md::Reader<nav_msgs::msg::Path> path_reader(p, topics::planning_path, [&](const auto& m, const auto& info) {
    if (info.publication_handle == own_path) return;
    count("planning/path");
    for (const auto& ps : m.poses())
      if (!finite(ps.pose().position())) return flag("planning/path with a non-finite point");
  });
  md::Reader<px4_msgs::msg::TrajectorySetpoint> px4_reader(p, "/fmu/in/trajectory_setpoint", md::QosProfile::px4_in, [&](const auto& m, const auto&) {
    count("fmu/in/trajectory_setpoint");
    for (float v : m.position())
      if (!std::isfinite(v)) return flag("fmu/in/trajectory_setpoint with a non-finite position");
  });
  md::Reader<mri_msgs::msg::ServiceStatus> diag(p, topics::diagnostics, [&](const auto& s, const auto&) {
    std::lock_guard<std::mutex> l(mutex);
    for (const auto& c : s.counters()) counters[s.service()][c.name()] = c.value();
  });
  ASSERT_TRUE(force.wait_for_matched(1, 30s)) << services[2]->output();
  ASSERT_TRUE(goal.wait_for_matched(1, 30s)) << services[1]->output();
  ASSERT_TRUE(robot_points.wait_for_matched(1, 30s)) << services[0]->output();
  ASSERT_TRUE(setpoint.wait_for_matched(1, 30s)) << services[4]->output();

  auto good_odometry = [] {
    nav_msgs::msg::Odometry o;
    o.header().frame_id("world");
    o.pose().pose().position().z(1);
    o.pose().pose().orientation().w(1);
    return o;
  };
  const auto robot_bad = bad_clouds(1), headset_bad = bad_clouds(2);
  const auto end = std::chrono::steady_clock::now() + 8s;
  for (int round = 0; std::chrono::steady_clock::now() < end; ++round) {
    // Good input keeps every service working: odometry, a wall, a gentle force.
    odometry.write(good_odometry());
    robot_points.write(cloud({2, 0, 1, 2, 0.1f, 1, 2, -0.1f, 1, 2, 0.2f, 1}, 1));
    mri_msgs::msg::VirtualForce f;
    f.header().frame_id("world");
    f.force().x(1);
    f.marker_position().z(1);
    f.active(true);
    force.write(f);
    // And the hostile part, a different kind every round.
    nav_msgs::msg::Odometry o = good_odometry();
    switch (round % 3) {
      case 0: o.pose().pose().position().x(kNan); break;
      case 1: o.pose().pose().orientation().w(0); break;
      case 2: o.twist().twist().linear().y(kInf); break;
    }
    odometry.write(o);
    robot_points.write(robot_bad[round % robot_bad.size()]);
    headset_points.write(headset_bad[round % headset_bad.size()]);
    mri_msgs::msg::VirtualForce hf = f;
    switch (round % 3) {
      case 0: hf.force().y(kNan); break;
      case 1: hf.force().x(1e9); break;  // 1e9 N: scaled down to the limit, and counted
      case 2: hf.marker_position().x(kInf); break;
    }
    force.write(hf);
    if (round % 5 == 0) {
      mri_msgs::msg::Goal g;
      g.goal_id(round + 1);
      g.action(round % 15 == 0 ? 99 : 1);
      g.position().x(round % 10 == 0 ? kNan : 1e6);  // non-finite, or far outside the geofence
      g.position().z(1);
      goal.write(g);
      mri_msgs::msg::InteractionMode m;
      m.mode(7);
      m.damping_function(9);
      mode.write(m);
      nav_msgs::msg::Path pt;
      pt.poses().resize(round % 10 == 0 ? 1 : 3);  // one point, or the same point three times
      for (auto& ps : pt.poses()) ps.pose().position().z(1);
      // A NaN point in a three-point path (rounds 5, 35, 65, ...; round 20 sends one point and has no
      // second one to spoil).
      if (round % 15 == 5 && pt.poses().size() > 1) pt.poses()[1].pose().position().y(kNan);
      path.write(pt);
      mri_msgs::msg::LocalMap lm;
      lm.resolution_m(0.05);
      switch ((round / 5) % 3) {
        case 0: lm.occupied_xyz({1, 0, 1, 2, 0}); break;         // ragged
        case 1: lm.occupied_xyz({1, 0, NAN, 2, 0, 1}); break;    // a NaN voxel
        case 2: lm.resolution_m(0.0); lm.occupied_xyz({1, 0, 1}); break;
      }
      local_map.write(lm);
      mri_msgs::msg::MapCommand mc;
      mc.command(99);
      map_command.write(mc);
      mri_msgs::msg::Setpoint sp;
      sp.position().x(kNan);
      setpoint.write(sp);
      px4_msgs::msg::VehicleOdometry vo;
      vo.pose_frame(1);
      vo.position({NAN, 0, 0});
      vo.q({1, 0, 0, 0});
      px4_odometry.write(vo);
    }
    std::this_thread::sleep_for(20ms);
  }
  // Every malformed kind that a service reads has its own counter there, and each counted; give
  // diagnostics (1 Hz) time to report them.
  const std::map<std::string, std::vector<std::string>> expected = {
      {"mapping",
       {"rejected.cloud_empty",           // an empty cloud
        "rejected.cloud_strides",         // width 10^6 with data for 3 points
        "rejected.cloud_fields",          // no x; z outside the point; point_step 0
        "rejected.cloud_bigendian", "rejected.cloud_pose_not_unit", "rejected.cloud_pose_nonfinite",
        "rejected.cloud_source",          // source 99
        "points.nonfinite_dropped",       // every point non-finite
        "rejected.map_command", "rejected.odometry_nonfinite"}},
      {"planning",
       {"rejected.goal_action", "rejected.goal_nonfinite", "rejected.map_ragged", "rejected.map_nonfinite_voxels",
        "rejected.map_resolution", "rejected.mode_unknown", "rejected.odometry_nonfinite"}},
      {"admittance",
       {"rejected.force_nonfinite", "saturated.force", "rejected.odometry_nonfinite", "rejected.odometry_bad_quaternion",
        "rejected.map_ragged", "rejected.map_nonfinite_voxels", "rejected.map_resolution", "rejected.mode_unknown",
        "rejected.path", "rejected.path_too_short"}},
      {"headset_gateway", {"rejected.odometry_nonfinite", "rejected.odometry_bad_quaternion"}},
      {"px4_bridge", {"rejected.px4_odometry", "rejected.setpoint_nonfinite"}},
  };
  auto missing = [&] {
    std::lock_guard<std::mutex> l(mutex);
    std::vector<std::string> out;
    for (const auto& [service, names] : expected)
      for (const auto& n : names) {
        auto s = counters.find(service);
        if (s == counters.end() || !s->second.count(n) || s->second.at(n) == 0) out.push_back(service + ": " + n);
      }
    return out;
  };
  EXPECT_TRUE(eventually([&] { return missing().empty(); }, 5s));
  for (const auto& m : missing()) ADD_FAILURE() << "not counted: " << m;
  {
    std::lock_guard<std::mutex> l(mutex);
    for (const auto& [n, _] : expected) {
      std::string list;
      for (const auto& [name, value] : counters[n])
        if (name.rfind("rejected.", 0) == 0 || name.rfind("saturated.", 0) == 0 || name == "points.nonfinite_dropped")
          list += " " + name + "=" + std::to_string(value);
      std::cout << n << ":" << list << "\n";
    }
    for (const auto& b : bad_outputs) ADD_FAILURE() << b;
    EXPECT_GT(outputs["control/state"], 50);
    EXPECT_GT(outputs["map/local"], 5);
  }
  for (std::size_t i = 0; i < services.size(); ++i) EXPECT_TRUE(services[i]->running()) << services[i]->output();
}
