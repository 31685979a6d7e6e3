// The planning service's wire unit: what each message decodes to, and which counter refuses it.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "planning_wire.hpp"

using namespace mri::planning;

TEST(PlanningWire, AGoalIsSetOrCancelledAndAnythingElseIsRefusedByName) {
  mri_msgs::msg::Goal g;
  g.goal_id(7);
  g.action(mri_msgs::msg::Goal_Constants::ACTION_SET);
  g.position().x(1.5);
  g.position().y(-2);
  g.position().z(0.8);
  auto in = wire::goal(g);
  ASSERT_TRUE(in.value);
  EXPECT_EQ(in.value->action, wire::GoalInput::Action::set);
  EXPECT_EQ(in.value->id, 7u);
  EXPECT_EQ(in.value->position, Eigen::Vector3d(1.5, -2, 0.8));
  EXPECT_FALSE(in.value->nonfinite);
  g.position().y(std::nan(""));
  in = wire::goal(g);  // still a goal: the session answers it as invalid, with its id
  ASSERT_TRUE(in.value);
  EXPECT_TRUE(in.value->nonfinite);
  g.action(mri_msgs::msg::Goal_Constants::ACTION_CANCEL);
  in = wire::goal(g);
  ASSERT_TRUE(in.value);
  EXPECT_EQ(in.value->action, wire::GoalInput::Action::cancel);
  g.action(9);
  in = wire::goal(g);
  EXPECT_FALSE(in.value);
  EXPECT_STREQ(in.rejected, "rejected.goal_action");
}

TEST(PlanningWire, FpviStopsThePlannerApviRunsItAnUnknownModeIsRefused) {
  mri_msgs::msg::InteractionMode m;
  m.mode(mri_msgs::msg::InteractionMode_Constants::MODE_FPVI);
  EXPECT_EQ(wire::planner_on(m).value, false);
  m.mode(mri_msgs::msg::InteractionMode_Constants::MODE_APVI);
  EXPECT_EQ(wire::planner_on(m).value, true);
  m.mode(2);
  EXPECT_FALSE(wire::planner_on(m).value);
  EXPECT_STREQ(wire::planner_on(m).rejected, "rejected.mode_unknown");
}

TEST(PlanningWire, ALocalMapKeepsItsFiniteVoxelsAndCountsTheRest) {
  mri_msgs::msg::LocalMap m;
  m.resolution_m(0.05);
  m.unknown_cell_m(0.1);
  m.occupied_xyz({1, 2, 3, NAN, 0, 0, 4, 5, 6});
  m.unknown_xyz({0, 0, INFINITY, 7, 8, 9});
  auto in = wire::local_map(m, false);
  ASSERT_TRUE(in.value);
  EXPECT_EQ(in.value->occupied_xyz, (std::vector<float>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(in.value->unknown_xyz, (std::vector<float>{7, 8, 9}));
  EXPECT_EQ(in.value->nonfinite_voxels, 1u);
  EXPECT_EQ(in.value->nonfinite_unknown, 1u);
  // Taken as free, unobserved space is not passed on at all.
  in = wire::local_map(m, true);
  ASSERT_TRUE(in.value);
  EXPECT_TRUE(in.value->unknown_xyz.empty());
  EXPECT_EQ(in.value->nonfinite_unknown, 0u);
  // What cannot be read as a map is refused whole.
  m.occupied_xyz({1, 2});
  EXPECT_STREQ(wire::local_map(m, false).rejected, "rejected.map_ragged");
  m.occupied_xyz({});
  m.resolution_m(0);
  EXPECT_STREQ(wire::local_map(m, false).rejected, "rejected.map_resolution");
  m.resolution_m(0.05);
  m.center().x(NAN);
  EXPECT_STREQ(wire::local_map(m, false).rejected, "rejected.map_center_nonfinite");
}

TEST(PlanningWire, TheStatusCarriesTheLibrarysStateAndReasonAsTheIdlNumbersThem) {
  Status s;
  s.goal_id = 4;
  s.state = State::reached;
  s.reason = Reason::none;
  s.detail = "goal reached";
  const auto m = wire::status(s, 1500000000);
  EXPECT_EQ(m.state(), mri_msgs::msg::PlannerStatus_Constants::STATE_REACHED);
  EXPECT_EQ(m.reason(), mri_msgs::msg::PlannerStatus_Constants::REASON_NONE);
  EXPECT_EQ(m.goal_id(), 4u);
  EXPECT_EQ(m.header().stamp().sec(), 1);
  EXPECT_EQ(m.header().stamp().nanosec(), 500000000u);
  const auto p = wire::path({{0, 0, 1}, {1, 0, 1}}, 0);
  ASSERT_EQ(p.poses().size(), 2u);
  EXPECT_EQ(p.header().frame_id(), "world");
  EXPECT_EQ(p.poses()[1].pose().position().x(), 1.0);
}

TEST(PlanningWire, EveryRejectionCounterIsNamedOnceUnderRejected) {
  std::set<std::string> names;
  for (const char* n : wire::rejected::all) {
    EXPECT_EQ(std::string(n).rfind("rejected.", 0), 0u) << n;
    EXPECT_TRUE(names.insert(n).second) << n << " twice";
  }
  EXPECT_EQ(names.size(), 10u);
}
