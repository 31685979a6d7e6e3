// The admittance service's wire unit: what each message decodes to, and which counter refuses it.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "admittance_wire.hpp"

using namespace mri::admittance;
using Eigen::Vector3d;

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();

nav_msgs::msg::Odometry odometry_at(const Vector3d& p, double yaw, const Vector3d& v_body) {
  nav_msgs::msg::Odometry m;
  m.pose().pose().position(mri::msg::point(p));
  m.pose().pose().orientation().z(std::sin(yaw / 2));
  m.pose().pose().orientation().w(std::cos(yaw / 2));
  m.twist().twist().linear(mri::msg::vector3(v_body));
  return m;
}
}  // namespace

TEST(AdmittanceWire, OdometryIsTurnedIntoWAndABadOneIsRefusedByName) {
  // Yawed 90 degrees: the body's x axis is W's y, so 1 m/s forward is 1 m/s along W's y.
  auto d = wire::odometry(odometry_at({1, 2, 0.8}, M_PI / 2, {1, 0, 0}), 42);
  ASSERT_TRUE(d.value);
  EXPECT_EQ(d.value->position, Vector3d(1, 2, 0.8));
  EXPECT_NEAR(d.value->velocity.x(), 0.0, 1e-12);
  EXPECT_NEAR(d.value->velocity.y(), 1.0, 1e-12);
  EXPECT_NEAR(d.value->yaw_rad, M_PI / 2, 1e-12);
  EXPECT_EQ(d.value->received_ns, 42);
  d = wire::odometry(odometry_at({1, kNaN, 0.8}, 0, {0, 0, 0}), 0);
  EXPECT_FALSE(d.value);
  EXPECT_STREQ(d.rejected, "rejected.odometry_nonfinite");
  d = wire::odometry(odometry_at({1, 2, 0.8}, 0, {kNaN, 0, 0}), 0);
  EXPECT_STREQ(d.rejected, "rejected.odometry_nonfinite");
  auto zero = odometry_at({1, 2, 0.8}, 0, {0, 0, 0});
  zero.pose().pose().orientation().w(0);
  d = wire::odometry(zero, 0);
  EXPECT_FALSE(d.value);
  EXPECT_STREQ(d.rejected, "rejected.odometry_bad_quaternion");
}

TEST(AdmittanceWire, AForceWithANonFiniteFieldIsRefused) {
  mri_msgs::msg::VirtualForce m;
  m.force(mri::msg::vector3({3, -4, 0}));
  m.marker_position(mri::msg::point({1, 1, 1}));
  m.active(true);
  auto d = wire::force(m, 7);
  ASSERT_TRUE(d.value);
  EXPECT_EQ(d.value->force_n, Vector3d(3, -4, 0));
  EXPECT_TRUE(d.value->active);
  EXPECT_EQ(d.value->received_ns, 7);
  m.marker_velocity(mri::msg::vector3({0, kNaN, 0}));
  d = wire::force(m, 7);
  EXPECT_FALSE(d.value);
  EXPECT_STREQ(d.rejected, "rejected.force_nonfinite");
}

TEST(AdmittanceWire, TheForcesStampGoesInAndTheStepsStateNamesIt) {
  mri_msgs::msg::VirtualForce m;
  m.header(mri::msg::header(2'000'250'000, "world"));
  const auto d = wire::force(m, 2'001'000'000);
  ASSERT_TRUE(d.value);
  EXPECT_EQ(d.value->stamp_ns, 2'000'250'000);
  EXPECT_EQ(d.value->received_ns, 2'001'000'000);
  ControllerOutput out;
  out.force_stamp_ns = d.value->stamp_ns;
  const auto st = wire::state(out, 2'005'000'000);
  EXPECT_EQ(st.force_stamp().sec(), 2);
  EXPECT_EQ(st.force_stamp().nanosec(), 250'000u);
  EXPECT_EQ(wire::state(ControllerOutput{}, 7).force_stamp().nanosec(), 0u);
}

TEST(AdmittanceWire, AMapKeepsItsFinitePointsAndIsRefusedOnlyForItsVoxelSize) {
  mri_msgs::msg::LocalMap m;
  m.resolution_m(0.05);
  m.unknown_cell_m(0.05);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  m.occupied_xyz({1, 2, 3, nan, 0, 0, 4, 5, 6, 7});  // one non-finite triple, one stray float
  m.unknown_xyz({0, 0, nan, 1, 1, 1});
  auto d = wire::local_map(m);
  ASSERT_TRUE(d.value);
  EXPECT_EQ(*d.value->occupied_xyz, (std::vector<float>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(*d.value->unknown_xyz, (std::vector<float>{1, 1, 1}));
  EXPECT_EQ(d.value->nonfinite_voxels, 1u);
  EXPECT_EQ(d.value->nonfinite_unknown, 1u);
  EXPECT_TRUE(d.value->ragged);
  EXPECT_EQ(d.value->resolution_m, 0.05);
  for (const double bad : {0.0, -0.05, kNaN}) {
    m.resolution_m(bad);
    d = wire::local_map(m);
    EXPECT_FALSE(d.value) << bad;
    EXPECT_STREQ(d.rejected, "rejected.map_resolution");
  }
  m.resolution_m(0.05);
  m.unknown_cell_m(kNaN);
  EXPECT_STREQ(wire::local_map(m).rejected, "rejected.map_resolution");
}

TEST(AdmittanceWire, APathLosesItsRepeatsAndOneOfOnePointMeansNoPath) {
  nav_msgs::msg::Path m;
  m.header().stamp(mri::msg::to_time(1500000000));
  for (const Vector3d& p : {Vector3d(0, 0, 1), Vector3d(0, 0, 1), Vector3d(1, 0, 1)}) {
    geometry_msgs::msg::PoseStamped ps;
    ps.pose().position(mri::msg::point(p));
    m.poses().push_back(ps);
  }
  auto d = wire::path(m, 100);
  ASSERT_TRUE(d.value);
  EXPECT_EQ(d.value->points.size(), 2u);
  EXPECT_EQ(d.value->repeated_removed, 1u);
  EXPECT_FALSE(d.value->too_short);
  EXPECT_EQ(d.value->stamp_ns, 1500000000);
  EXPECT_STREQ(wire::path(m, 2).rejected, "rejected.path");  // more points than allowed
  m.poses().pop_back();
  d = wire::path(m, 100);
  ASSERT_TRUE(d.value);
  EXPECT_TRUE(d.value->too_short);
  m.poses()[0].pose().position().x(kNaN);
  EXPECT_STREQ(wire::path(m, 100).rejected, "rejected.path");
}

TEST(AdmittanceWire, AModeNamesFpviOrApviAndADampingFunctionOrTheConfiguredOne) {
  namespace k = mri_msgs::msg::InteractionMode_Constants;
  mri_msgs::msg::InteractionMode m;
  m.mode(k::MODE_APVI);
  m.damping_function(k::DAMPING_SQUARED);
  auto d = wire::mode(m);
  ASSERT_TRUE(d.value);
  EXPECT_EQ(d.value->mode, Mode::apvi);
  EXPECT_EQ(d.value->damping, DampingFunction::squared);
  m.damping_function(k::DAMPING_CONFIGURED);
  d = wire::mode(m);
  ASSERT_TRUE(d.value);
  EXPECT_FALSE(d.value->damping);
  m.damping_function(9);
  EXPECT_STREQ(wire::mode(m).rejected, "rejected.mode_unknown");
  m.damping_function(k::DAMPING_LINEAR);
  m.mode(7);
  EXPECT_STREQ(wire::mode(m).rejected, "rejected.mode_unknown");
}

TEST(AdmittanceWire, ReachedFailedAndIdleEndTheGoalPlanningAndFollowingDoNot) {
  namespace k = mri_msgs::msg::PlannerStatus_Constants;
  mri_msgs::msg::PlannerStatus m;
  for (const auto& [state, ends] : {std::pair{k::STATE_IDLE, true}, {k::STATE_PLANNING, false}, {k::STATE_FOLLOWING, false},
                                   {k::STATE_REACHED, true}, {k::STATE_FAILED, true}, {k::STATE_PAUSED, false}}) {
    m.state(state);
    EXPECT_EQ(wire::ends_goal(m), ends) << int(state);
  }
}

TEST(AdmittanceWire, TheStateCarriesTheSafetyBitsTheHoldAndAFiniteClearance) {
  namespace k = mri_msgs::msg::AdmittanceState_Constants;
  ControllerOutput out;
  out.safety_governed = true;
  out.unmapped = true;
  out.hold = HoldReason::force_deadline_missed;
  out.vehicle_clearance_m = std::numeric_limits<double>::infinity();
  out.mode = Mode::apvi;
  auto st = wire::state(out, 2000000001);
  EXPECT_EQ(st.safety(), k::SAFETY_GOVERNED | k::SAFETY_UNMAPPED);
  EXPECT_EQ(st.hold_reason(), k::HOLD_FORCE_DEADLINE_MISSED);
  EXPECT_EQ(st.vehicle_clearance_m(), 1e9);
  EXPECT_EQ(st.mode(), mri_msgs::msg::InteractionMode_Constants::MODE_APVI);
  EXPECT_EQ(st.header().stamp().sec(), 2);
  EXPECT_EQ(st.header().stamp().nanosec(), 1u);
  out.vehicle_clearance_m = 0.42;
  out.position = {1, 2, 3};
  EXPECT_EQ(wire::state(out, 0).vehicle_clearance_m(), 0.42);
  EXPECT_EQ(mri::msg::vec(wire::setpoint(out, 0).position()), Vector3d(1, 2, 3));
}

TEST(AdmittanceWire, EveryRejectionCounterIsListedOnceByItsOwnName) {
  std::set<std::string> names;
  for (const char* n : wire::rejected::all) {
    EXPECT_EQ(std::string(n).rfind("rejected.", 0), 0u) << n;
    EXPECT_TRUE(names.insert(n).second) << n;
  }
  EXPECT_EQ(names.size(), 10u);
}
