// The control loop closed across real processes: a user force on DDS -> admittance -> setpoints ->
// the simulated drone -> odometry -> admittance.
#include <gtest/gtest.h>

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

TEST(DroneLoop, APullOnTheMarkerFliesTheSimulatedDroneThereAndAWallStopsIt) {
  const std::string dir = ::testing::TempDir();
  std::ofstream(dir + "loop_scenario.yaml") << "world:\n  boxes:\n    - {center_m: [2.0, 0, 1.25], size_m: [0.1, 4, 2.5], name: wall}\n"
                                               "drone:\n  start_m: [0, 0, 1.0]\n";
  std::ofstream(dir + "loop_sim.yaml") << "sim:\n  scenario: " << dir << "loop_scenario.yaml\n  camera_rate_hz: 0\n";
  Process sim({bin_dir() + "/mri_sim_drone", "--config", dir + "loop_sim.yaml"}, test_env());
  // A 10 cm margin beyond the robot radius: room for the tracking error of a vehicle simulated on a
  // loaded 2-core machine.
  std::ofstream(dir + "loop_admittance.yaml") << "admittance:\n  safety:\n    obstacle_margin_m: 0.1\n";
  Process admittance({bin_dir() + "/mri_admittance", "--config", dir + "loop_admittance.yaml"}, test_env());
  md::Participant p(mri::test::dds_config(), "person");
  md::Writer<mri_msgs::msg::VirtualForce> force(p, topics::headset_force);
  md::Writer<mri_msgs::msg::LocalMap> map(p, topics::map_local);
  std::mutex mutex;
  std::optional<nav_msgs::msg::Odometry> odom;
  md::Reader<nav_msgs::msg::Odometry> or_(p, topics::robot_odometry, [&](const auto& m, const auto&) { std::lock_guard<std::mutex> l(mutex); odom = m; });
  ASSERT_TRUE(force.wait_for_matched(1, 20s)) << admittance.output();
  auto x = [&] {
    std::lock_guard<std::mutex> l(mutex);
    return odom ? odom->pose().pose().position().x() : NAN;
  };
  // The wall as the mapping service would give it: voxels of the plane x = 1.95..2.05.
  mri_msgs::msg::LocalMap wall;
  wall.resolution_m(0.05);
  for (int iy = -40; iy < 40; ++iy)
    for (int iz = 0; iz < 50; ++iz)
      for (float v : {1.975f, 0.025f + 0.05f * iy, 0.025f + 0.05f * iz}) wall.occupied_xyz().push_back(v);
  // The person pinches the marker 1 m ahead of the drone and keeps pulling it forward.
  double max_x = -1;
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < 8s) {
    const double here = std::isnan(x()) ? 0.0 : x();
    mri_msgs::msg::VirtualForce f;
    f.marker_position().x(here + 1.0);
    f.marker_position().z(1.0);
    f.force().x(30.0 * 1.0);  // K_p * 1 m
    f.active(true);
    force.write(f);
    map.write(wall);
    max_x = std::max(max_x, x());
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_GT(max_x, 1.0) << admittance.output() << sim.output();
  std::printf("closest approach: drone centre at x = %.3f m, wall face at 1.950 m\n", max_x);  // it flew toward the marker
  EXPECT_LT(max_x, 2.0 - 0.05 - 0.2);  // and stopped at least the robot radius before the wall face
  EXPECT_EQ(sim.output().find("collision"), std::string::npos) << sim.output();
}
