// The simulated drone's wire unit, and that what it sends is what the services read.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "admittance_wire.hpp"
#include "mapping_wire.hpp"
#include "sim_wire.hpp"

using Eigen::Vector3d;

TEST(SimWire, ASetpointWithANonFiniteFieldIsRefused) {
  mri_msgs::msg::Setpoint m;
  m.position(mri::msg::point({1, 2, 0.8}));
  m.yaw_rad(0.3);
  auto d = mri::sim::wire::setpoint(m);
  ASSERT_TRUE(d.value);
  EXPECT_EQ(d.value->position, Vector3d(1, 2, 0.8));
  EXPECT_EQ(d.value->yaw_rad, 0.3);
  m.yaw_rad(std::numeric_limits<double>::quiet_NaN());
  EXPECT_STREQ(mri::sim::wire::setpoint(m).rejected, "rejected.setpoint_nonfinite");
  m.yaw_rad(0);
  m.acceleration().z(std::numeric_limits<double>::infinity());
  EXPECT_STREQ(mri::sim::wire::setpoint(m).rejected, "rejected.setpoint_nonfinite");
}

TEST(SimWire, TheOdometryTheDroneSendsIsTheStateTheAdmittanceReads) {
  mri::sim::QuadrotorState s;
  s.position = {1, -2, 0.8};
  s.attitude = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ()));
  s.velocity = {0, 0.5, 0.1};  // W: along the nose, which points along W's y
  s.angular_velocity = {0, 0, 0.2};
  const auto o = mri::sim::wire::odometry(s, 1234);
  // In the body frame, as ROS has it: forward and up.
  EXPECT_NEAR(o.twist().twist().linear().x(), 0.5, 1e-12);
  EXPECT_NEAR(o.twist().twist().linear().y(), 0.0, 1e-12);
  EXPECT_NEAR(o.twist().twist().linear().z(), 0.1, 1e-12);
  EXPECT_EQ(o.child_frame_id(), "body");
  const auto in = mri::admittance::wire::odometry(o, 0);
  ASSERT_TRUE(in.value);
  EXPECT_TRUE(in.value->position.isApprox(s.position));
  EXPECT_TRUE(in.value->velocity.isApprox(s.velocity, 1e-12));
  EXPECT_NEAR(in.value->yaw_rad, M_PI / 2, 1e-12);
}

TEST(SimWire, TheCameraCloudIsWhatTheMappingServiceTakesFromTheDrone) {
  const std::vector<Eigen::Vector3f> pts = {{1, 0, 0}, {2, 0.5f, -0.25f}};
  const Eigen::Isometry3d cam = Eigen::Translation3d(0.1, 0, 0.8) * Eigen::AngleAxisd(0.1, Vector3d::UnitY());
  const auto c = mri::sim::wire::camera_cloud(pts, cam, 5);
  const auto in = mri::mapping::wire::cloud(c, mri::mapping::kRobot, 1e-6);
  ASSERT_TRUE(in.value) << in.rejected;
  EXPECT_EQ(in.value->points, pts);
  EXPECT_TRUE(in.value->sensor_to_world.isApprox(cam, 1e-12));
  EXPECT_EQ(in.value->stamp_ns, 5);
  // The headset's topic does not take the drone's cloud.
  EXPECT_STREQ(mri::mapping::wire::cloud(c, mri::mapping::kDevice, 1e-6).rejected, "rejected.cloud_source");
}
