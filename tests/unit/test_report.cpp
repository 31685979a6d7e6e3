// The scripted person's player and the simulation report: numbers worked out by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "person_script.hpp"
#include "report.hpp"
#include "svg_plot.hpp"

using namespace mri::sim;
using Eigen::Vector3d;
namespace config = mri::config;

namespace {
PersonInputs at(double t, std::optional<Vector3d> drone, bool reached = false) {
  PersonInputs in;
  in.t_s = t;
  in.drone_position = drone;
  in.goal_reached = reached;
  return in;
}

PersonScript script_from(const std::string& yaml) {
  config::Node root = config::Node::load_string(yaml, "<test>");
  return load_script(root);
}
}  // namespace

TEST(PersonScript, MinimumJerkMeetsItsEndsAndMidpoint) {
  EXPECT_DOUBLE_EQ(minimum_jerk(0), 0);
  EXPECT_DOUBLE_EQ(minimum_jerk(1), 1);
  EXPECT_DOUBLE_EQ(minimum_jerk(0.5), 0.5);             // 10/8 - 15/16 + 6/32
  EXPECT_NEAR(minimum_jerk(0.25), 0.103515625, 1e-12);  // 10/64 - 15/256 + 6/1024
  EXPECT_DOUBLE_EQ(minimum_jerk(-1), 0);
  EXPECT_DOUBLE_EQ(minimum_jerk(2), 1);
}

TEST(PersonScript, GrabDragReleaseMovesTheMarkerAndPinch) {
  ScriptPlayer player(script_from("script:\n"
                                  "  - {wait_s: 1}\n"
                                  "  - {grab: true}\n"
                                  "  - {drag_by_m: [2, 0, 0], duration_s: 2}\n"
                                  "  - {release: true}\n"
                                  "  - {goal_m: [5, 1, 0.8]}\n"
                                  "  - {mode: apvi, damping: squared}\n"));
  const Vector3d drone(1, 1, 0.8);
  // Nothing happens before the drone's position is known.
  PersonOutput o = player.update(at(0.0, std::nullopt, false));
  EXPECT_FALSE(o.marker_valid);
  o = player.update(at(0.0, drone, false));
  EXPECT_TRUE(o.marker_valid);
  EXPECT_FALSE(o.pinch);
  EXPECT_EQ(o.marker, drone);
  ASSERT_TRUE(o.started_step.has_value());
  EXPECT_EQ(*o.started_step, 0u);
  // After the wait: grab, then the drag begins at the drone.
  o = player.update(at(1.0, drone, false));
  EXPECT_TRUE(o.pinch);
  EXPECT_EQ(player.step_index(), 2u);
  o = player.update(at(2.0, Vector3d(1.5, 1, 0.8), false));  // half way: minimum jerk gives exactly half
  EXPECT_TRUE(o.pinch);
  EXPECT_NEAR(o.marker.x(), 2.0, 1e-12);
  EXPECT_NEAR(o.marker.y(), 1.0, 1e-12);
  // The drag ends, the release lets go (the cube stays where it was dropped), goal and mode fire together.
  o = player.update(at(3.0, Vector3d(2.8, 1, 0.8), false));
  EXPECT_FALSE(o.pinch);
  EXPECT_NEAR((o.marker - Vector3d(3, 1, 0.8)).norm(), 0, 1e-12);
  ASSERT_EQ(o.actions.size(), 2u);
  EXPECT_EQ(o.actions[0]->kind, ScriptStep::Kind::goal);
  EXPECT_EQ(o.actions[0]->vector, Vector3d(5, 1, 0.8));
  EXPECT_EQ(o.actions[1]->mode, 1);
  EXPECT_EQ(o.actions[1]->damping_function, 1);
  EXPECT_TRUE(o.done);
}

TEST(PersonScript, DragsAlongAndBackToThePlannedPath) {
  ScriptPlayer player(script_from("script:\n"
                                  "  - {grab: true}\n"
                                  "  - {drag_along: path, duration_s: 4}\n"
                                  "  - {drag_by_m: [-1, 0.5, 0], duration_s: 1}\n"
                                  "  - {drag_to: path, duration_s: 2}\n"));
  PersonInputs in = at(0.0, Vector3d(0, 0, 1));
  in.path = {{0, 0, 1}, {2, 0, 1}, {2, 2, 1}};  // 4 m long
  player.update(in);
  in.t_s = 2.0;  // half the time: minimum jerk gives half the length, the corner (2, 0, 1)
  EXPECT_NEAR((player.update(in).marker - Vector3d(2, 0, 1)).norm(), 0, 1e-9);
  in.t_s = 4.0;  // the end of the path; the next drag starts here
  player.update(in);
  in.t_s = 5.0;  // (2, 2, 1) + (-1, 0.5, 0)
  in.drone_position = Vector3d(1, 0.5, 1);
  EXPECT_NEAR((player.update(in).marker - Vector3d(1, 2.5, 1)).norm(), 0, 1e-9);
  // Back to the path's point nearest the drone at (1, 0.5, 1): (1, 0, 1), 0.5 m away.
  in.t_s = 7.0;
  const PersonOutput o = player.update(in);
  EXPECT_NEAR((o.marker - Vector3d(1, 0, 1)).norm(), 0, 1e-9);
  EXPECT_TRUE(o.done);
}

TEST(PersonScript, FollowingThePathKeepsUpWithItsReplansUntilTheGoal) {
  // The hand moves along the path at 0.5 m/s from its point nearest the hand; when the path is
  // replaced (it grew past where it ended), the hand goes on from where it is along the new one; the
  // step ends when the goal is reached.
  ScriptPlayer player(script_from("script:\n  - {grab: true}\n  - {follow: path, speed_m_s: 0.5, timeout_s: 30}\n"));
  PersonInputs in = at(0.0, Vector3d(0, 0, 1));
  in.path = {{0, 0, 1}, {1, 0, 1}};
  player.update(in);
  in.t_s = 1.0;
  EXPECT_NEAR((player.update(in).marker - Vector3d(0.5, 0, 1)).norm(), 0, 1e-9);
  in.t_s = 3.0;  // the end of this path: the hand waits there
  EXPECT_NEAR((player.update(in).marker - Vector3d(1, 0, 1)).norm(), 0, 1e-9);
  in.path = {{0.9, 0, 1}, {1, 0, 1}, {1, 2, 1}};  // replanned as the map grew
  in.t_s = 3.5;
  player.update(in);  // the route is taken from the hand, which goes on: 0.25 m along it
  in.t_s = 5.5;
  PersonOutput o = player.update(in);
  EXPECT_NEAR((o.marker - Vector3d(1, 1.25, 1)).norm(), 0, 1e-9);
  EXPECT_FALSE(o.done);
  in.goal_reached = true;
  in.t_s = 6.0;
  o = player.update(in);
  EXPECT_TRUE(o.done);
  EXPECT_TRUE(o.failure.empty());
}

TEST(PersonScript, WaitForTheGoalTimesOutAsAFailure) {
  ScriptPlayer player(script_from("script:\n  - {wait_for: goal_reached, timeout_s: 5}\n  - {wait_s: 1}\n"));
  const Vector3d drone(0, 0, 1);
  EXPECT_TRUE(player.update(at(0.0, drone, false)).failure.empty());
  EXPECT_TRUE(player.update(at(4.9, drone, false)).failure.empty());
  const PersonOutput late = player.update(at(5.1, drone, false));
  EXPECT_NE(late.failure.find("timed out"), std::string::npos);
  EXPECT_TRUE(late.done);

  ScriptPlayer ok(script_from("script:\n  - {wait_for: goal_reached, timeout_s: 5}\n"));
  ok.update(at(0.0, drone, false));
  const PersonOutput reached = ok.update(at(2.0, drone, true));
  EXPECT_TRUE(reached.failure.empty());
  EXPECT_TRUE(reached.done);
}

TEST(PersonScript, BadStepsNameTheProblem) {
  auto error_of = [](const std::string& yaml) {
    try {
      script_from(yaml);
    } catch (const config::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of("script:\n  - {jump: 3}\n").find("a step needs one of"), std::string::npos);
  EXPECT_NE(error_of("script:\n  - {wait_s: 1, grab: true}\n").find("does one thing"), std::string::npos);
  EXPECT_NE(error_of("script:\n  - {mode: hover}\n").find("mode"), std::string::npos);
  EXPECT_NE(error_of("script:\n  - {drag_by_m: [1, 0], duration_s: 1}\n").find("drag_by_m"), std::string::npos);
  EXPECT_NE(error_of("script:\n  - {wait_s: 1, colour: red}\n").find("colour"), std::string::npos);
}

TEST(Report, RmseCountsOnlySelectedRows) {
  const std::vector<Vector3d> a{{0, 0, 0}, {1, 0, 0}, {0, 0, 0}}, b{{0, 0, 0}, {0, 0, 0}, {0, 3, 4}};
  // Rows 0 and 1: sqrt((0 + 1) / 2).
  EXPECT_NEAR(*rmse(a, b, {true, true, false}), std::sqrt(0.5), 1e-12);
  // Row 2 alone: |(0, 3, 4)| = 5.
  EXPECT_NEAR(*rmse(a, b, {false, false, true}), 5.0, 1e-12);
  EXPECT_FALSE(rmse(a, b, {false, false, false}).has_value());
}

TEST(Report, PercentilesOfAKnownList) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  const Percentiles p = percentiles(v);
  EXPECT_EQ(p.count, 100u);
  EXPECT_DOUBLE_EQ(p.p50, 51);  // index round(0.5 * 99) = 50
  EXPECT_DOUBLE_EQ(p.p95, 95);  // index round(0.95 * 99) = 94
  EXPECT_DOUBLE_EQ(p.p99, 99);
  EXPECT_DOUBLE_EQ(p.max, 100);
}

TEST(Report, MapPrecisionAndRecallAgainstABox) {
  World w;
  w.add(Box{{0, 0, 1}, {1, 1, 2}, 0, "block"});  // faces at x, y = +-0.5, z from 0 to 2
  const double res = 0.1;
  // The face x = +0.5 seen completely (one voxel per 0.1 m in y and z), plus 10 voxels in free space.
  std::vector<RecordedVoxel> voxels;
  for (int j = 0; j < 10; ++j)
    for (int k = 0; k < 20; ++k) voxels.push_back({0.55f, -0.45f + 0.1f * j, 0.05f + 0.1f * k, 1u});
  for (int i = 0; i < 10; ++i) voxels.push_back({3.0f, static_cast<float>(i) * 0.1f, 1.0f, 2u});
  const Region face{"face", {0.45, -1, 0}, {1, 1, 3}};
  const Region all{"all", {-1, -1, 0}, {1, 1, 3}};
  const MapQuality robot = map_quality(voxels, 1u, res, w, {face, all}, 0);
  EXPECT_EQ(robot.voxels, 200u);
  EXPECT_DOUBLE_EQ(robot.precision, 1.0);
  EXPECT_DOUBLE_EQ(robot.recall[0].second, 1.0);  // the face: every sample has a voxel beside it
  // All exposed faces: four sides of 10 x 20 samples and the top of 10 x 10 (the bottom sits on the
  // floor); the one seen side covers its own 200 samples and, within one voxel, the edges of the
  // neighbouring sides (20 each) and of the top (10).
  const double expected = (200.0 + 2 * 20 + 10) / (4 * 200 + 100);
  EXPECT_NEAR(robot.recall[1].second, expected, 1e-12);
  const MapQuality device = map_quality(voxels, 2u, res, w, {face}, 0);
  EXPECT_EQ(device.voxels, 10u);
  EXPECT_DOUBLE_EQ(device.precision, 0.0);  // all in free space
  const MapQuality merged = map_quality(voxels, 3u, res, w, {face}, 0);
  EXPECT_NEAR(merged.precision, 200.0 / 210.0, 1e-12);
}

TEST(Report, MetricsAndChecksFromARecording) {
  Recording rec;
  rec.start_ns = 0;
  rec.end_ns = 10'000'000'000;
  StateSeries& s = rec.state;
  // Four control steps: two FPVI with |p_r - p_c| = 0.03 m and 0.04 m, two APVI with 2 m.
  for (int i = 0; i < 4; ++i) {
    s.t.push_back(i);
    const bool apvi = i >= 2;
    s.reference.push_back(Vector3d(i, 0, 1));
    s.commanded.push_back(Vector3d(i, apvi ? 2.0 : (i == 0 ? 0.03 : 0.04), 1));
    s.user_force.push_back(Vector3d::Zero());
    s.repulsive_force.push_back(Vector3d::Zero());
    s.damping.push_back(Vector3d::Constant(20));
    s.theta.push_back(0);
    s.mode.push_back(apvi ? 1 : 0);
    s.hold.push_back(0);
  }
  rec.truth.t = {0, 1, 2, 3, 3.5};
  rec.truth.p = {{0, 0, 1}, {1, 0, 1}, {2, 1.5, 1}, {3, 0, 1}, {3.9, 0, 1}};  // 0.1 m from the goal at REACHED
  rec.paths.push_back({1.5, {{0, 0, 1}, {4, 0, 1}}});
  rec.goals.push_back({1.5, 1, 1, {4, 0, 1}});
  rec.statuses.push_back({3.5, 1, 3, 0, "goal reached"});
  rec.services["sim"].counters["collisions"] = 0;
  rec.services["sim"].pids = {100};
  rec.services["mapping"].pids = {200, 201};  // it restarted once
  rec.services["mapping"].counters["rejected.cloud_layout"] = 3;

  ReportSpec spec;
  spec.world.add(Box{{2, 3, 1}, {1, 1, 2}, 0, "block"});  // its face y = 2.5 is 1.0 m from (2, 1.5)
  spec.clearance_radius_m = 0.2;
  spec.pass.goal_reached = true;
  spec.pass.max_fpvi_rmse_m = 0.1;
  spec.pass.min_bypass_deviation_m = 1.0;
  spec.pass.min_clearance_m = 0.5;
  const Metrics m = compute_metrics(rec, spec);
  EXPECT_NEAR(*m.rmse_fpvi_m, std::sqrt((0.03 * 0.03 + 0.04 * 0.04) / 2), 1e-12);
  EXPECT_NEAR(*m.rmse_apvi_m, 2.0, 1e-12);
  ASSERT_EQ(m.mode_switch_t_s.size(), 1u);
  EXPECT_EQ(m.mode_switch_t_s[0], 2.0);
  EXPECT_TRUE(m.goal_reached);
  EXPECT_EQ(*m.goal_reached_t_s, 3.5);
  EXPECT_NEAR(*m.goal_true_distance_m, 0.1, 1e-12);
  EXPECT_NEAR(*m.max_first_path_deviation_m, 1.5, 1e-12);  // (2, 1.5) from the line y = 0
  EXPECT_NEAR(*m.min_clearance_m, 1.0 - 0.2, 1e-12);
  ASSERT_EQ(m.services.size(), 2u);
  EXPECT_EQ(m.services[0].name, "mapping");
  EXPECT_EQ(m.services[0].restarts, 1u);
  EXPECT_EQ(m.services[0].rejected, 3u);
  // Every check passes but the restart one.
  for (const auto& c : m.checks) EXPECT_EQ(c.pass, c.name != "no service restarted") << c.name << ": " << c.text;
  EXPECT_FALSE(m.pass);

  // The JSON carries the verdict.
  const auto j = report_json(spec, m, {});
  EXPECT_FALSE(j["pass"].get<bool>());
  const std::string html = report_html(rec, spec, m, {});
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("FAIL"), std::string::npos);
}

TEST(SvgPlot, TicksAreRoundAndCoverTheRange) {
  const auto t = nice_ticks(0, 10, 5);
  ASSERT_EQ(t.size(), 6u);
  EXPECT_DOUBLE_EQ(t[1], 2.0);
  const auto u = nice_ticks(-0.3, 0.7, 4);
  EXPECT_DOUBLE_EQ(u.front(), -0.25);
  EXPECT_DOUBLE_EQ(u[1], 0.0);
  SvgPlot p("a < b", "t", "y");
  p.line({0, 1}, {0, 1}, "#000", "line");
  const std::string svg = p.svg();
  EXPECT_NE(svg.find("a &lt; b"), std::string::npos);
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
}

TEST(PersonScript, ALinkDropFiresOnceAndLasts) {
  ScriptPlayer player(script_from("script:\n  - {disconnect_s: 3}\n  - {wait_s: 1}\n"));
  const Vector3d drone(0, 0, 1);
  PersonOutput o = player.update(at(0.0, drone));
  ASSERT_EQ(o.actions.size(), 1u);
  EXPECT_EQ(o.actions[0]->kind, ScriptStep::Kind::disconnect);
  EXPECT_EQ(o.actions[0]->duration_s, 3.0);
  EXPECT_TRUE(player.update(at(2.9, drone)).actions.empty());
  EXPECT_EQ(player.step_index(), 0u);
  player.update(at(3.0, drone));
  EXPECT_EQ(player.step_index(), 1u);
}

TEST(Report, OutagesAndLinkDropsFromARecording) {
  Recording rec;
  rec.start_ns = 1'000'000'000'000;
  rec.end_ns = rec.start_ns + 20'000'000'000;
  // The true pose: still at the origin, then 0.1 m off at t = 6 (admittance down from 5 to 6.5 s).
  for (int i = 0; i <= 20; ++i) {
    rec.truth.t.push_back(i * 0.5);
    rec.truth.p.push_back(i * 0.5 >= 6.0 && i * 0.5 <= 6.5 ? Vector3d(0.1, 0, 1) : Vector3d(0, 0, 1));
  }
  // map/voxels: 1000 voxels before mapping went down at 2 s, 960 in the first map after it was back.
  rec.map_t = {1.0, 1.9, 3.5, 4.0};
  rec.map_occupied = {900, 1000, 960, 990};
  // The link drops at 10 s and comes back at 13 s. Control steps every 0.1 s: F_usr 5 N until the
  // lease (+0.6 s) ran out, then zero and HOLD; after 13 s p_c moves 10 mm per step.
  rec.events = {{10.0, "link_down", "drop"}, {13.0, "link_up", "back"}};
  for (int k = 0; k <= 200; ++k) {
    const double t = k * 0.1;
    rec.state.t.push_back(t);
    const bool lease_over = t >= 10.6 && t <= 13.0;
    rec.state.user_force.push_back(lease_over || t < 10.0 ? Vector3d(lease_over ? 0 : 5, 0, 0) : Vector3d(5, 0, 0));
    rec.state.hold.push_back(lease_over ? 2 : 0);
    rec.state.commanded.push_back(Vector3d(t > 13.0 ? (t - 13.0) * 0.1 : 0, 0, 1));
    rec.state.commanded_velocity.push_back(Vector3d(t > 13.0 ? 0.1 : 0, 0, 0));  // 0 to 0.1 m/s in 0.1 s: 1 m/s^2
    rec.state.reference.push_back(rec.state.commanded.back());
    rec.state.repulsive_force.push_back(Vector3d::Zero());
    rec.state.damping.push_back(Vector3d::Constant(20));
    rec.state.theta.push_back(0);
    rec.state.mode.push_back(0);
  }
  std::vector<ProcessStats> processes(2);
  processes[0].name = "mapping";
  processes[0].restarts = 1;
  processes[0].outages = {{rec.start_ns + 2'000'000'000, rec.start_ns + 3'200'000'000, true}};
  processes[1].name = "admittance";
  processes[1].restarts = 1;
  processes[1].outages = {{rec.start_ns + 5'000'000'000, rec.start_ns + 6'500'000'000, true}};
  ReportSpec spec;
  spec.pass.no_collision = false;
  spec.pass.no_restarts = false;
  spec.pass.max_recovery_s = 2.0;
  spec.pass.max_hover_drift_m = 0.15;
  spec.pass.min_map_recovered = 0.95;
  spec.pass.link_drop_holds = true;
  spec.pass.max_resume_step_m = 0.05;
  spec.pass.link_drop_smooth = true;
  spec.command_max_acceleration_m_s2 = 3.0;
  const Metrics m = compute_metrics(rec, spec, processes);
  ASSERT_EQ(m.outages.size(), 2u);
  EXPECT_NEAR(*m.outages[0].up_s - m.outages[0].down_s, 1.2, 1e-9);
  EXPECT_NEAR(*m.outages[0].map_recovered, 0.96, 1e-12);  // 960 / 1000
  {
    // Saving every 0.5 s, the map may come back as it was at 1.5 s: 900 voxels then, 960 / 900.
    ReportSpec saving = spec;
    saving.map_save_period_s = 0.5;
    EXPECT_NEAR(*compute_metrics(rec, saving, processes).outages[0].map_recovered, 960.0 / 900.0, 1e-12);
  }
  EXPECT_NEAR(m.outages[1].drift_m, 0.1, 1e-12);
  ASSERT_EQ(m.link_drops.size(), 1u);
  EXPECT_EQ(m.link_drops[0].max_user_force_n, 0);
  EXPECT_TRUE(m.link_drops[0].held);
  EXPECT_NEAR(m.link_drops[0].max_resume_step_m, 0.01, 1e-9);
  ASSERT_TRUE(m.link_drops[0].max_command_accel_m_s2.has_value());
  EXPECT_NEAR(*m.link_drops[0].max_command_accel_m_s2, 1.0, 1e-9);
  for (const auto& c : m.checks) EXPECT_TRUE(c.pass) << c.name << ": " << c.text;
  EXPECT_TRUE(m.pass);
  // The hold is judged from spec.link_drop_hold_s on (the gateway's marker timeout, the admittance's
  // force timeout and one control step, 0.56 s by default): from 0.45 s the step at 10.5 s, still
  // pulling and not held, fails the check.
  ReportSpec early = spec;
  early.link_drop_hold_s = 0.45;
  const Metrics e = compute_metrics(rec, early, processes);
  ASSERT_EQ(e.link_drops.size(), 1u);
  EXPECT_FALSE(e.link_drops[0].held);
  EXPECT_EQ(e.link_drops[0].max_user_force_n, 5);
  EXPECT_FALSE(e.pass);
  // A force that goes on after the lease, and a slower comeback, fail their checks.
  rec.state.user_force[110] = Vector3d(1, 0, 0);
  spec.pass.max_recovery_s = 1.0;
  const Metrics bad = compute_metrics(rec, spec, processes);
  EXPECT_FALSE(bad.pass);
  int failed = 0;
  for (const auto& c : bad.checks) failed += !c.pass;
  EXPECT_EQ(failed, 2);
  // A command that jumps to 0.5 m/s in one 0.1 s step (5 m/s^2, above the 3 m/s^2 limit) as the link
  // comes back is felt as a jump: the smoothness check fails, and says by how much.
  rec.state.user_force[110] = Vector3d::Zero();
  spec.pass.max_recovery_s = 2.0;
  rec.state.commanded_velocity[131] = Vector3d(0.5, 0, 0);
  const Metrics jump = compute_metrics(rec, spec, processes);
  EXPECT_FALSE(jump.pass);
  for (const auto& c : jump.checks)
    if (c.name == "control holds and resumes without a jump in p_c") {
      EXPECT_FALSE(c.pass);
      EXPECT_NE(c.text.find("5.00 m/s^2 <= 3.30"), std::string::npos) << c.text;
    } else {
      EXPECT_TRUE(c.pass) << c.name << ": " << c.text;
    }
}

TEST(Report, MemoryGrowthAfterWarmupAndControlLoss) {
  Recording rec;
  rec.start_ns = 0;
  rec.end_ns = 200'000'000'000;
  rec.setpoints_received = 1000;
  rec.services["sim"].counters["control.setpoints_received"] = 998;  // the vehicle's reader
  // mapping: 100 MiB at 60 s, then 104, 106, 108: the mean of the last three is 106, +6 %.
  std::vector<ProcessStats> processes(2);
  processes[0].name = "mapping";
  processes[0].rss_mib = {{5, 80}, {60, 100}, {65, 101}, {70, 104}, {75, 106}, {80, 108}};
  processes[1].name = "short";
  processes[1].rss_mib = {{5, 10}, {60, 20}};  // too short to tell: left out
  ReportSpec spec;
  spec.pass.no_collision = false;
  spec.pass.no_restarts = false;
  spec.pass.max_memory_growth = 0.10;
  spec.pass.memory_warmup_s = 60;
  spec.pass.no_control_loss = true;
  Metrics m = compute_metrics(rec, spec, processes);
  ASSERT_EQ(m.memory.size(), 1u);
  EXPECT_NEAR(m.memory[0].growth, 0.06, 1e-12);
  EXPECT_TRUE(m.pass);
  spec.pass.max_memory_growth = 0.05;
  rec.setpoints_lost = 2;
  m = compute_metrics(rec, spec, processes);
  EXPECT_FALSE(m.pass);
  for (const auto& c : m.checks) EXPECT_FALSE(c.pass) << c.name << ": " << c.text;
  // Lost at the vehicle only, or a vehicle that never said: the control check fails too.
  auto control_check = [&](const Metrics& mm) {
    for (const auto& c : mm.checks)
      if (c.name == "no control sample lost") return c;
    ADD_FAILURE() << "no control check";
    return Check{};
  };
  rec.setpoints_lost = 0;
  EXPECT_TRUE(control_check(compute_metrics(rec, spec, processes)).pass);
  rec.services["sim"].counters["control.setpoints_lost"] = 3;
  const Check lost = control_check(compute_metrics(rec, spec, processes));
  EXPECT_FALSE(lost.pass);
  EXPECT_NE(lost.text.find("vehicle: 3 of 1001 lost"), std::string::npos) << lost.text;
  rec.services.erase("sim");
  const Check silent = control_check(compute_metrics(rec, spec, processes));
  EXPECT_FALSE(silent.pass);
  EXPECT_NE(silent.text.find("never reported"), std::string::npos) << silent.text;
}

// The planner's REACHED is its own word, from odometry: the report believes the simulator's true pose.
TEST(Report, AGoalTheTruePoseNeverReachedIsNotReachedWhateverThePlannerSays) {
  Recording rec;
  rec.start_ns = 0;
  rec.end_ns = 5'000'000'000;
  rec.truth.t = {0, 1, 2, 3};
  rec.truth.p = {{0, 0, 1}, {1, 0, 1}, {2, 0, 1}, {3, 0, 1}};
  rec.goals.push_back({0.5, 7, 1, {4, 0, 1}});
  rec.statuses.push_back({3.0, 7, 3, 0, "goal reached"});  // odometry said so; the drone is 1 m short
  ReportSpec spec;
  spec.pass.goal_reached = true;
  spec.goal_tolerance_m = 0.3;
  Metrics m = compute_metrics(rec, spec);
  EXPECT_TRUE(m.goal_reported_reached);
  EXPECT_NEAR(*m.goal_true_distance_m, 1.0, 1e-12);
  EXPECT_FALSE(m.goal_reached);
  bool checked = false;
  for (const auto& c : m.checks)
    if (c.name == "goal reached") {
      checked = true;
      EXPECT_FALSE(c.pass);
      EXPECT_NE(c.text.find("1.000 m from the goal"), std::string::npos) << c.text;
    }
  EXPECT_TRUE(checked);
  // Within the tolerance it is reached.
  rec.truth.p.back() = {3.8, 0, 1};
  m = compute_metrics(rec, spec);
  EXPECT_TRUE(m.goal_reached);
}

// Fusion must add what neither source has alone, and the planner must go around the obstacle that
// only the fused map holds, measured on its paths against the true geometry.
TEST(Report, FusionGainAndPathsAroundANamedObstacle) {
  Recording rec;
  rec.start_ns = 0;
  rec.end_ns = 5'000'000'000;
  rec.resolution_m = 0.1;
  ReportSpec spec;
  spec.world.add(Box{{2, 0, 0.5}, {1, 1, 1}, 0, "table"});  // x 1.5..2.5, y -0.5..0.5, z 0..1
  spec.regions.push_back({"room", {1.4, -0.6, -0.1}, {2.6, 0.6, 1.1}});
  // The table's top seen: its west half by the drone (source 1), its east half by the headset (2).
  for (double x = 1.55; x < 2.5; x += 0.1)
    for (double y = -0.45; y < 0.5; y += 0.1) rec.voxels.push_back({float(x), float(y), 1.0f, x < 2.0 ? 1u : 2u});
  rec.goals.push_back({1.0, 3, 1, {4, 0, 0.8}});
  rec.paths.push_back({1.2, {{0, 0, 0.8}, {1, 1, 0.8}, {3, 1, 0.8}, {4, 0, 0.8}}});  // 0.5 m north of the table
  spec.pass.min_fusion_gain.push_back({"room", 0.05});  // half the top of six faces each: about 8 points
  spec.pass.paths_around.push_back({"table", 0.25});
  Metrics m = compute_metrics(rec, spec);
  auto find = [&](const std::string& prefix) -> const Check* {
    for (const auto& c : m.checks)
      if (c.name.rfind(prefix, 0) == 0) return &c;
    return nullptr;
  };
  ASSERT_NE(find("fusion adds"), nullptr);
  EXPECT_TRUE(find("fusion adds")->pass) << find("fusion adds")->text;  // each half alone, both together
  ASSERT_NE(find("the planner went around"), nullptr);
  EXPECT_TRUE(find("the planner went around")->pass) << find("the planner went around")->text;
  EXPECT_NEAR(find("the planner went around")->value, 0.5, 0.02);
  // A path through the table fails; so does one source holding it all (no gain from fusion).
  rec.paths.push_back({2.0, {{0, 0, 0.8}, {4, 0, 0.8}}});
  for (auto& v : rec.voxels) v.source = 3;
  m = compute_metrics(rec, spec);
  EXPECT_FALSE(find("the planner went around")->pass) << find("the planner went around")->text;
  EXPECT_FALSE(find("fusion adds")->pass) << find("fusion adds")->text;
  // An obstacle not in the way proves nothing.
  rec.paths = {{1.2, {{0, 3, 0.8}, {4, 3, 0.8}}}};
  rec.goals = {{1.0, 3, 1, {4, 3, 0.8}}};
  m = compute_metrics(rec, spec);
  EXPECT_FALSE(find("the planner went around")->pass);
  EXPECT_NE(find("the planner went around")->text.find("not in the way"), std::string::npos);
}

// The planner has resumed only when it follows a path again (or reaches the goal): planning, failing
// or going idle after a pause is no resumption.
TEST(Report, ThePlannerResumesOnlyWhenItFollowsAgain) {
  Recording rec;
  rec.start_ns = 0;
  rec.end_ns = 10'000'000'000;
  rec.goals.push_back({0.5, 4, 1, {4, 0, 1}});
  rec.statuses.push_back({1.0, 4, 2, 0, "following"});
  rec.statuses.push_back({2.0, 4, 5, 0, "paused"});
  rec.statuses.push_back({3.0, 4, 1, 5, "planning"});
  rec.statuses.push_back({4.0, 4, 4, 4, "unreachable"});
  rec.statuses.push_back({5.0, 4, 0, 0, "idle"});
  ReportSpec spec;
  spec.pass.planner_resumed = true;
  Metrics m = compute_metrics(rec, spec);
  ASSERT_EQ(m.planner_paused_t_s.size(), 1u);
  EXPECT_TRUE(m.planner_resumed_t_s.empty());
  auto check = [&](const Metrics& mm) {
    for (const auto& c : mm.checks)
      if (c.name == "the planner paused and resumed") return c;
    ADD_FAILURE() << "no resume check";
    return Check{};
  };
  EXPECT_FALSE(check(m).pass);
  EXPECT_NE(check(m).text.find("never resumed"), std::string::npos) << check(m).text;
  rec.statuses.push_back({6.0, 4, 2, 0, "following"});
  m = compute_metrics(rec, spec);
  ASSERT_EQ(m.planner_resumed_t_s.size(), 1u);
  EXPECT_DOUBLE_EQ(m.planner_resumed_t_s.front(), 6.0);
  EXPECT_TRUE(check(m).pass);
}

TEST(ProcessStats, RoundTripThroughReportJsonAndABrokenEntryIsNamed) {
  std::vector<ProcessStats> p(2);
  p[0].name = "mapping";
  p[0].outages = {{5'000'000'000, 6'200'000'000, true}, {9'000'000'000, 0, false}};  // the second never came back
  p[0].rss_mib = {{5, 80.5}, {10, 81.25}};
  p[0].restarts = 2;
  p[0].cpu_s = 12.5;
  p[0].wall_s = 50;
  p[0].max_rss_mib = 81.25;
  p[0].last_status = 137;
  p[1].name = "recorder";
  const nlohmann::json j = to_json(p);
  EXPECT_EQ(j[0]["cpu_percent"], 25.0);  // 12.5 s of CPU in 50 s
  EXPECT_TRUE(j[0]["outages"][1]["up_ns"].is_null());
  const std::vector<ProcessStats> back = process_stats_from_json(j);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].name, "mapping");
  ASSERT_EQ(back[0].outages.size(), 2u);
  EXPECT_EQ(back[0].outages[0].down_ns, 5'000'000'000);
  EXPECT_EQ(back[0].outages[0].up_ns, 6'200'000'000);
  EXPECT_TRUE(back[0].outages[0].fault);
  EXPECT_EQ(back[0].outages[1].up_ns, 0);
  EXPECT_EQ(back[0].rss_mib, p[0].rss_mib);
  EXPECT_EQ(back[0].restarts, 2u);
  EXPECT_EQ(back[0].cpu_s, 12.5);
  EXPECT_EQ(back[0].wall_s, 50);
  EXPECT_EQ(back[0].max_rss_mib, 81.25);
  EXPECT_EQ(back[0].last_status, 137);
  EXPECT_EQ(back[1].name, "recorder");
  nlohmann::json broken = j;
  broken[1].erase("restarts");
  try {
    process_stats_from_json(broken);
    ADD_FAILURE() << "an entry without restarts accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("processes[1]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(process_stats_from_json(nlohmann::json::object()), std::runtime_error);
}

TEST(ResponseDelays, ACopyOfTheCommandThreeTenthsOfASecondLateIsThreeTenthsLateInEveryWindow) {
  // Command (0.5 t, 0, 0) at 100 Hz for 10 s; the vehicle exactly there 0.3 s later, at 50 Hz.
  std::vector<double> ct, tt;
  std::vector<Vector3d> c, p;
  for (int i = 0; i <= 1000; ++i) ct.push_back(0.01 * i), c.emplace_back(0.005 * i, 0, 0);
  for (int i = 0; i <= 500; ++i) tt.push_back(0.02 * i), p.emplace_back(std::max(0.0, 0.5 * (0.02 * i - 0.3)), 0, 0);
  const ResponseDelays r = response_delays(ct, c, tt, p);
  // Windows of 2 s every 0.5 s, from 1 s (the command's start plus the longest delay) to 8 s.
  ASSERT_EQ(r.delay_s.size(), 15u);
  for (double d : r.delay_s) EXPECT_NEAR(d, 0.30, 1e-9);
  EXPECT_EQ(r.not_following, 0u);
}

TEST(ResponseDelays, AFirstOrderLagTrailsASteadyMotionByItsTimeConstant) {
  // Hover until 2 s, then the command moves at 0.6 m/s; the vehicle's velocity follows the command's
  // with a first-order lag of T = 0.25 s (dv/dt = (v_c - v) / T, Euler at 1 ms): on the ramp it
  // settles e^(-t/T) to a delay of exactly T behind the command.
  const double T = 0.25, dt = 0.001;
  std::vector<double> ct, tt;
  std::vector<Vector3d> c, p;
  double x = 0, v = 0;
  for (int i = 0; i <= 12000; ++i) {
    const double t = i * dt, vc = t >= 2.0 ? 0.6 : 0.0;
    if (i % 10 == 0) {
      ct.push_back(t), c.emplace_back(t >= 2.0 ? 0.6 * (t - 2.0) : 0.0, 0, 0);
      tt.push_back(t), p.emplace_back(x, 0, 0);
    }
    v += (vc - v) / T * dt;
    x += v * dt;
  }
  const ResponseDelays r = response_delays(ct, c, tt, p);
  ASSERT_FALSE(r.delay_s.empty());
  // The windows that start 1.5 s (6 T) after the ramp: the steady delay.
  int steady = 0;
  ASSERT_EQ(r.window_s.size(), r.delay_s.size());
  for (std::size_t k = 0; k < r.delay_s.size(); ++k) {
    if (r.window_s[k] < 3.5) continue;
    EXPECT_NEAR(r.delay_s[k], T, 0.011) << "window at " << r.window_s[k] << " s";
    ++steady;
  }
  EXPECT_GE(steady, 10);
}

TEST(ResponseDelays, AHoverTellsNothingAndAVehicleThatStaysPutDoesNotFollow) {
  std::vector<double> t;
  std::vector<Vector3d> still, moving;
  for (int i = 0; i <= 600; ++i) t.push_back(0.01 * i), still.emplace_back(1, 2, 1), moving.emplace_back(1 + 0.005 * i, 2, 1);
  const ResponseDelays hover = response_delays(t, still, t, still);
  EXPECT_TRUE(hover.delay_s.empty());
  EXPECT_EQ(hover.not_following, 0u);
  const ResponseDelays stuck = response_delays(t, moving, t, still);  // the command moves, the vehicle does not
  EXPECT_TRUE(stuck.delay_s.empty());
  EXPECT_GT(stuck.not_following, 0u);
}

TEST(Report, TheVehicleFollowsWithinTheSafetyFiltersLagOrTheCheckFails) {
  // The command moves (0.5 t, 0, 1) for 10 s at 100 Hz; the true pose is it 0.3 s late.
  Recording rec;
  for (int i = 0; i <= 1000; ++i) {
    const double t = 0.01 * i;
    rec.state.t.push_back(t);
    rec.state.commanded.emplace_back(0.5 * t, 0, 1);
    rec.state.mode.push_back(0);
    rec.state.hold.push_back(0);
    rec.truth.t.push_back(t);
    rec.truth.p.emplace_back(std::max(0.0, 0.5 * (t - 0.3)), 0, 1);
  }
  ReportSpec spec;
  spec.pass.no_collision = false;
  spec.pass.no_restarts = false;
  auto lag_check = [&](const Metrics& m) -> std::optional<Check> {
    for (const auto& c : m.checks)
      if (c.name == "the vehicle followed within the safety filter's lag") return c;
    return std::nullopt;
  };
  spec.vehicle_lag_s = 0.35;
  Metrics m = compute_metrics(rec, spec, {});
  ASSERT_TRUE(lag_check(m));
  EXPECT_TRUE(lag_check(m)->pass) << lag_check(m)->text;
  EXPECT_NEAR(m.vehicle_delay_s.p95, 0.30, 1e-9);
  spec.vehicle_lag_s = 0.25;  // the filter assumes a quicker vehicle than this one
  m = compute_metrics(rec, spec, {});
  ASSERT_TRUE(lag_check(m));
  EXPECT_FALSE(lag_check(m)->pass);
  EXPECT_FALSE(m.pass);
  spec.vehicle_lag_s = 0;  // a run whose lag nobody said
  EXPECT_FALSE(lag_check(compute_metrics(rec, spec, {}))->pass);
  // A hovering run has nothing to tell: no check.
  for (auto& p : rec.state.commanded) p = Eigen::Vector3d(0, 0, 1);
  for (auto& p : rec.truth.p) p = Eigen::Vector3d(0, 0, 1);
  spec.vehicle_lag_s = 0.35;
  EXPECT_FALSE(lag_check(compute_metrics(rec, spec, {})));
}
