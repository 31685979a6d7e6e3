// The simulated drone as a real process: it follows setpoints, hovers when they stop, and its camera
// sees the scenario's world.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <thread>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "process.hpp"

namespace md = mri::dds;
namespace topics = mri::dds::topics;
using mri::test::bin_dir;
using mri::test::eventually;
using mri::test::Process;
using mri::test::test_env;
using namespace std::chrono_literals;

TEST(SimService, FollowsSetpointsHoversWhenTheyStopAndSeesTheWorld) {
  const std::string dir = ::testing::TempDir();
  std::ofstream(dir + "sim_scenario.yaml") << "world:\n  boxes:\n    - {center_m: [3.0, 0, 1.25], size_m: [0.2, 4, 2.5], name: wall}\n"
                                              "drone:\n  start_m: [0, 0, 1.0]\n";
  std::ofstream(dir + "sim.yaml") << "sim:\n  scenario: " << dir << "sim_scenario.yaml\n  camera: {width: 64, height: 48}\n";
  Process sim({bin_dir() + "/mri_sim_drone", "--config", dir + "sim.yaml"}, test_env());
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<mri_msgs::msg::Setpoint> setpoints(p, topics::control_setpoint);
  std::mutex mutex;
  std::optional<nav_msgs::msg::Odometry> odom;
  std::optional<mri_msgs::msg::SensorCloud> cloud;
  md::Reader<nav_msgs::msg::Odometry> or_(p, topics::robot_odometry, [&](const auto& m, const auto&) { std::lock_guard<std::mutex> l(mutex); odom = m; });
  md::Reader<mri_msgs::msg::SensorCloud> cr(p, topics::robot_points, [&](const auto& m, const auto&) { std::lock_guard<std::mutex> l(mutex); cloud = m; });
  ASSERT_TRUE(setpoints.wait_for_matched(1, 20s)) << sim.output();
  auto position = [&] {
    std::lock_guard<std::mutex> l(mutex);
    return odom ? std::array<double, 3>{odom->pose().pose().position().x(), odom->pose().pose().position().y(),
                                        odom->pose().pose().position().z()}
                : std::array<double, 3>{NAN, NAN, NAN};
  };
  // Hovering at the start before any setpoint.
  ASSERT_TRUE(eventually([&] { return std::abs(position()[2] - 1.0) < 0.02; }, 10s)) << sim.output();
  mri_msgs::msg::Setpoint sp;
  sp.position().x(1.0);
  sp.position().z(1.2);
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < end) {
    setpoints.write(sp);
    std::this_thread::sleep_for(20ms);
  }
  const auto at = position();
  EXPECT_NEAR(at[0], 1.0, 0.05);
  EXPECT_NEAR(at[1], 0.0, 0.05);
  EXPECT_NEAR(at[2], 1.2, 0.05);
  // Setpoints stop: it hovers where it is.
  std::this_thread::sleep_for(2s);
  const auto later = position();
  EXPECT_NEAR(later[0], at[0], 0.1);
  EXPECT_NEAR(later[2], at[2], 0.1);
  EXPECT_NE(sim.output().find("hovering"), std::string::npos);
  // The camera sees the wall 2 m ahead of the drone (1.9 m from the camera, 0.1 m forward of the body).
  std::lock_guard<std::mutex> l(mutex);
  ASSERT_TRUE(cloud.has_value());
  EXPECT_EQ(cloud->source(), 1);
  EXPECT_GT(cloud->cloud().width(), 1000u);
  float first[3];
  std::memcpy(first, cloud->cloud().data().data(), 12);
  EXPECT_GT(first[0], 1.5f);
  EXPECT_LT(first[0], 2.6f);
}
