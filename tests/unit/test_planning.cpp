// The planning library: the distance field, RRT* through gaps, reasons of failure, the online session.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "distance_field.hpp"
#include "planner.hpp"
#include "session.hpp"
#include "slanted_wall.hpp"

using namespace mri::planning;
using Eigen::Vector3d;

namespace {
constexpr double kRes = 0.05;
double centre(int k) { return (k + 0.5) * kRes; }

// A wall in the plane x ~ 1.5 m (two voxels thick), y in [-3, 3], z in [0, 2], with a free gap
// [y0 - w/2, y0 + w/2] between voxel faces.
std::vector<float> wall_with_gap(double y0, double w) {
  std::vector<float> v;
  for (int ix = 30; ix <= 31; ++ix)
    for (int iy = -60; iy < 60; ++iy) {
      const double c = centre(iy);
      if (c + kRes / 2 > y0 - w / 2 + 1e-9 && c - kRes / 2 < y0 + w / 2 - 1e-9) continue;  // in the gap
      for (int iz = 0; iz < 40; ++iz) v.insert(v.end(), {float(centre(ix)), float(c), float(centre(iz))});
    }
  return v;
}

// The wall of wall_with_gap with two openings: each (centre y, width).
std::vector<float> wall_with_openings(const std::vector<std::pair<double, double>>& openings) {
  std::vector<float> v;
  for (int ix = 30; ix <= 31; ++ix)
    for (int iy = -60; iy < 60; ++iy) {
      const double c = centre(iy);
      bool open = false;
      for (const auto& [y0, w] : openings) open = open || (c + kRes / 2 > y0 - w / 2 + 1e-9 && c - kRes / 2 < y0 + w / 2 - 1e-9);
      if (open) continue;
      for (int iz = 0; iz < 40; ++iz) v.insert(v.end(), {float(centre(ix)), float(c), float(centre(iz))});
    }
  return v;
}

// answer(q) says whether the field links (0, 0, 1) to q at altitude 1 m; it must agree with the flood's
// steps from there on 300 random targets of the +-2.85 m square (some reached, some in the wall's reach).
void expect_answers_as_the_flood(const DistanceField& f, double need, const std::function<bool(const Vector3d&)>& band,
                                 unsigned seed, const std::function<bool(const Vector3d&)>& answer) {
  const std::vector<std::int32_t> steps = f.steps_from(Vector3d(0, 0, 1), need, band);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.85, 2.85);
  int reached = 0, refused = 0;
  for (int i = 0; i < 300; ++i) {
    const Vector3d q(u(rng), u(rng), 1.0);
    const bool flood = f.steps_at(steps, q) >= 0;
    EXPECT_EQ(answer(q), flood) << q.transpose();
    (flood ? reached : refused)++;
  }
  EXPECT_GT(reached, 50);
  EXPECT_GT(refused, 20);
}

PlannerParams disc_params() {
  PlannerParams p;
  p.disc = true;
  p.altitude_m = 1.0;
  p.horizon_m = 3.0;
  p.robot_radius_m = 0.2;
  p.margin_m = 0.05;
  // Stop at the first solution with a generous budget: the tests assert what is found, not how fast
  // (a loaded machine must not turn a passable gap into a timeout).
  p.time_budget_s = 10.0;
  p.stop_at_first_solution = true;
  p.seed = 42;
  return p;
}

// Exact distance from p to the nearest voxel cube.
double exact_clearance(const Vector3d& p, const std::vector<float>& v) {
  double best = 1e9;
  for (std::size_t i = 0; i + 2 < v.size(); i += 3) {
    const Vector3d q = (p - Vector3d(v[i], v[i + 1], v[i + 2])).cwiseAbs() - Vector3d::Constant(kRes / 2);
    best = std::min(best, q.cwiseMax(0.0).norm());
  }
  return best;
}

void expect_dense_clearance(const std::vector<Vector3d>& path, const std::vector<float>& v, double need) {
  for (std::size_t i = 1; i < path.size(); ++i)
    for (int k = 0; k <= 50; ++k) {
      const Vector3d p = path[i - 1] + (path[i] - path[i - 1]) * (k / 50.0);
      ASSERT_GE(exact_clearance(p, v), need - 1e-9) << "edge " << i << " at " << p.transpose();
    }
}

double length(const std::vector<Vector3d>& path) {
  double l = 0;
  for (std::size_t i = 1; i < path.size(); ++i) l += (path[i] - path[i - 1]).norm();
  return l;
}
}  // namespace

TEST(DistanceField, ClearanceIsTheDistanceToTheNearestVoxelsCube) {
  DistanceField f;
  const std::vector<float> one{float(centre(20)), float(centre(0)), float(centre(0))};  // cube [1.0, 1.05] x [0, 0.05]^2
  f.build(one, kRes, Vector3d(-1, -1, -1), Vector3d(2, 1, 1));
  // Straight along x from (0.02, 0.02, 0.02), y and z within the cube's span: 1.0 - 0.02.
  EXPECT_NEAR(f.clearance(Vector3d(0.02, 0.02, 0.02)), 0.98, 1e-9);
  // From (0.875, 0.225, 0.025): 0.125 short of the face x = 1.0, 0.175 beyond y = 0.05, z within:
  // sqrt(0.125^2 + 0.175^2) = 0.21506.
  EXPECT_NEAR(f.clearance(Vector3d(centre(17), centre(4), centre(0))), std::sqrt(0.125 * 0.125 + 0.175 * 0.175), 1e-9);
  // Toward the corner (1, 0.05, 0.05) from (0.9, 0.15, 0.15): 0.1 on each axis, 0.1732.
  EXPECT_NEAR(f.clearance(Vector3d(0.9, 0.15, 0.15)), 0.1 * std::sqrt(3.0), 1e-9);
  EXPECT_TRUE(f.clear(Vector3d(0.9, 0.15, 0.15), 0.17));
  EXPECT_FALSE(f.clear(Vector3d(0.9, 0.15, 0.15), 0.18));
  // Beyond exact_within_m (1 m) a lower bound, short by at most half a cell's diagonal.
  const double far = f.clearance(Vector3d(-0.975, 0.025, 0.025));
  EXPECT_LE(far, 1.975 + 1e-9);
  EXPECT_GE(far, 1.975 - std::sqrt(3.0) / 2 * kRes - 1e-9);
  EXPECT_TRUE(f.occupied(Vector3d(1.03, 0.03, 0.03)));
  EXPECT_EQ(f.clearance(Vector3d(5, 5, 5)), DistanceField::far_m);  // outside the box
  DistanceField empty;
  empty.build({}, kRes, Vector3d(-1, -1, -1), Vector3d(1, 1, 1));
  EXPECT_EQ(empty.clearance(Vector3d::Zero()), DistanceField::far_m);
  EXPECT_TRUE(empty.clear(Vector3d::Zero(), 0.25));
}

TEST(DistanceField, ClearAndClearanceAgreeWithEveryCubeMeasuredOneByOne) {
  // 60 random voxels in a 1 m box, 4000 random points: clearance() is the least distance to the
  // cubes, and clear(p, need) says whether it reaches need, at the planner's need and around it.
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> cell(0, 19);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<float> voxels;
  for (int i = 0; i < 60; ++i)
    voxels.insert(voxels.end(), {float(centre(cell(rng))), float(centre(cell(rng))), float(centre(cell(rng)))});
  DistanceField f;
  f.build(voxels, kRes, Vector3d::Zero(), Vector3d::Constant(1.0));
  int checked = 0;
  for (int k = 0; k < 4000; ++k) {
    const Vector3d p(u(rng), u(rng), u(rng));
    if (f.occupied(p)) continue;
    double exact = 1e9;
    for (std::size_t i = 0; i < voxels.size(); i += 3) {
      const Vector3d c(voxels[i], voxels[i + 1], voxels[i + 2]);
      exact = std::min(exact, ((p - c).cwiseAbs() - Vector3d::Constant(kRes / 2)).cwiseMax(0.0).norm());
    }
    ASSERT_NEAR(f.clearance(p), exact, 1e-6) << p.transpose();  // the voxels are float centres
    for (const double need : {0.1, 0.2, 0.25, 0.3}) {
      if (std::abs(exact - need) > 1e-6) {
        ASSERT_EQ(f.clear(p, need), exact >= need) << p.transpose() << " need " << need << " exact " << exact;
      }
    }
    // The flood's cell test admits p's cell when p itself is clear, even just so.
    if (exact < 0.5) {
      ASSERT_TRUE(f.connected(p, p, exact - 1e-6)) << p.transpose() << " exact " << exact;
    }
    ++checked;
  }
  EXPECT_GT(checked, 3500);
  // The flood fill never refuses what the point check accepts: two points joined by a segment that
  // is clear at every quarter voxel (the planner's edge check) are connected, with the point right at
  // the edge of the needed clearance included.
  int pairs = 0;
  for (int k = 0; k < 4000; ++k) {
    const double need = k % 2 ? 0.1 : 0.2;
    const Vector3d a(u(rng), u(rng), u(rng)), d = Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 0.4;
    const Vector3d b = a + d;
    if ((b.array() < 0).any() || (b.array() >= 1).any()) continue;
    bool ok = true;
    for (double t = 0; t <= 1 && ok; t += kRes / 4 / std::max(d.norm(), 1e-9)) ok = f.clear(a + t * d, need);
    if (!ok || !f.clear(b, need)) continue;
    ASSERT_TRUE(f.connected(a, b, need)) << a.transpose() << " -> " << b.transpose() << " need " << need;
    ++pairs;
  }
  EXPECT_GT(pairs, 300);
}

TEST(DistanceField, TheChainOfCellsGoesThroughTheGapAndAnswersAsTheFloodDoes) {
  // The 0.68 m gap at y = 1 m; the field over the disc's layers around z = 1 m, the wall across the
  // whole field (it ends at y = +-3 m, the field at +-2.9 m), so the gap is the only way through.
  const auto wall = wall_with_gap(1.0, 0.68);
  DistanceField f;
  const Vector3d lo(-2.9, -2.9, 0.6), hi(2.9, 2.9, 1.4);
  f.build(wall, kRes, lo, hi);
  const double need = 0.25;
  auto band = [](const Vector3d& p) { return std::abs(p.z() - 1.0) <= kRes; };
  const auto chain = f.chain(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1), need, band);
  ASSERT_GE(chain.size(), 2u);
  Vector3d c;
  ASSERT_TRUE(f.cell_centre(Vector3d(0, 0, 1), c));
  EXPECT_TRUE(chain.front().isApprox(c));
  ASSERT_TRUE(f.cell_centre(Vector3d(2.5, 0, 1), c));
  EXPECT_TRUE(chain.back().isApprox(c));
  bool through_gap = false;
  for (std::size_t i = 1; i < chain.size(); ++i) {
    // each a neighbour of the one before (26-connected)
    EXPECT_LE((chain[i] - chain[i - 1]).cwiseAbs().maxCoeff(), kRes + 1e-9) << i;
    EXPECT_TRUE(band(chain[i])) << i;
    if (chain[i].x() > 1.45 && chain[i].x() < 1.6) {
      through_gap = through_gap || std::abs(chain[i].y() - 1.0) < 0.34;
      EXPECT_LT(std::abs(chain[i].y() - 1.0), 0.34) << "crosses the wall outside the gap at " << chain[i].transpose();
    }
  }
  EXPECT_TRUE(through_gap);
  // A gap narrower than the drone's sphere: no chain, as connected() and the flood say.
  DistanceField narrow;
  narrow.build(wall_with_gap(1.0, 0.40), kRes, lo, hi);
  EXPECT_TRUE(narrow.chain(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1), need, band).empty());
  EXPECT_FALSE(narrow.connected(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1), need, band));
  // connected() against the flood's steps from the start, for random targets on both sides.
  expect_answers_as_the_flood(f, need, band, 5, [&](const Vector3d& q) { return f.connected(Vector3d(0, 0, 1), q, need, band); });
}

TEST(DistanceField, ARoomyChainTakesTheWideDoorOverTheNarrowGapAndAnswersAsTheFloodDoes) {
  // A 0.68 m gap 0.3 m to one side of the straight line from (0, 0) to (2.5, 0) and a 1.1 m door
  // 0.9 m to the other: through the gap is the shorter way (by about 0.5 m), through the door the
  // roomier.
  const auto wall = wall_with_openings({{-0.3, 0.68}, {0.9, 1.1}});
  DistanceField f;
  const Vector3d lo(-2.9, -2.9, 0.6), hi(2.9, 2.9, 1.4);
  f.build(wall, kRes, lo, hi);
  const double need = 0.25;
  auto band = [](const Vector3d& p) { return std::abs(p.z() - 1.0) <= kRes; };
  // Where a chain crosses the wall (x in its two voxel columns): its mean y there.
  auto crossing_y = [](const std::vector<Vector3d>& chain) {
    double sum = 0;
    int n = 0;
    for (const auto& c : chain)
      if (c.x() > 1.45 && c.x() < 1.6) sum += c.y(), ++n;
    return n ? sum / n : 99.0;
  };
  const auto greedy = f.chain(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1), need, band);
  const auto roomy = f.chain(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1), need, band, 0.6);
  ASSERT_GE(greedy.size(), 2u);
  ASSERT_GE(roomy.size(), 2u);
  EXPECT_NEAR(crossing_y(greedy), -0.3, 0.34) << "best first goes through the gap";
  EXPECT_NEAR(crossing_y(roomy), 0.9, 0.55) << "the roomy chain takes the door";
  for (std::size_t i = 1; i < roomy.size(); ++i) {
    EXPECT_LE((roomy[i] - roomy[i - 1]).cwiseAbs().maxCoeff(), kRes + 1e-9) << i;
    EXPECT_TRUE(band(roomy[i])) << i;
    EXPECT_GE(f.clearance(roomy[i]), need - kRes) << roomy[i].transpose();
  }
  // Its yes or no is the flood's, for random targets on both sides.
  expect_answers_as_the_flood(f, need, band, 11,
                              [&](const Vector3d& q) { return !f.chain(Vector3d(0, 0, 1), q, need, band, 0.6).empty(); });
}

TEST(Planner, WithTheShippedGuideTheFirstPathTakesTheDoorWhereTheGapIsSomewhatShorter) {
  // The default scenario's choice, a little sharper: a 0.68 m gap 0.3 m to one side of the straight
  // line, a 1.1 m door 0.9 m to the other (the gap about 0.5 m shorter).
  const auto wall = wall_with_openings({{-0.3, 0.68}, {0.9, 1.1}});
  PlannerParams pp = disc_params();
  ASSERT_GT(pp.guide_bias, 0);  // the shipped sampler
  pp.stop_at_first_solution = true;
  int door = 0, gap = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    pp.seed = seed;
    Planner p(pp);
    p.set_map(wall, kRes, Vector3d(0, 0, 1));
    const auto r = p.plan(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1));
    ASSERT_EQ(r.reason, Reason::none) << r.detail;
    for (std::size_t i = 1; i < r.path.size(); ++i) {
      const Vector3d& a = r.path[i - 1];
      const Vector3d& b = r.path[i];
      if ((a.x() - 1.5) * (b.x() - 1.5) > 0) continue;
      const double y = a.y() + (b.y() - a.y()) * (1.5 - a.x()) / (b.x() - a.x());
      (y > 0 ? door : gap)++;
    }
  }
  EXPECT_GE(door, 18) << "door " << door << ", gap " << gap;
}

TEST(Planner, APlanThatFoundNothingAlongTheGuideIsFollowedByOneThatSamplesUniformly) {
  PlannerParams pp = disc_params();
  pp.stop_at_first_solution = false;
  pp.time_budget_s = 1e-6;  // too short for any path: every plan fails
  pp.corridor_fallback = false;
  pp.seed = 3;
  Planner p(pp);
  p.set_map(wall_with_gap(1.0, 0.68), kRes, Vector3d(0, 0, 1));
  std::vector<bool> guided;
  for (int i = 0; i < 4; ++i) {
    const auto r = p.plan(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1));
    ASSERT_EQ(r.reason, Reason::timeout) << r.detail;
    guided.push_back(r.guided);
  }
  EXPECT_EQ(guided, (std::vector<bool>{true, false, true, false}));
  // A plan that finds its path keeps the guide for the next one.
  PlannerParams ok = disc_params();
  ok.seed = 3;
  Planner q(ok);
  q.set_map(wall_with_gap(1.0, 0.68), kRes, Vector3d(0, 0, 1));
  for (int i = 0; i < 3; ++i) {
    const auto r = q.plan(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1));
    ASSERT_EQ(r.reason, Reason::none) << r.detail;
    EXPECT_TRUE(r.guided) << i;
  }
}

TEST(Planner, OpenSpaceGivesAStraightPath) {
  Planner p(disc_params());
  p.set_map({}, kRes, Vector3d(0, 0, 1));
  const auto r = p.plan(Vector3d(0, 0, 1), Vector3d(2, 1, 1));
  ASSERT_EQ(r.reason, Reason::none) << r.detail;
  EXPECT_NEAR(r.cost_m, std::sqrt(5.0), 1e-6);
  EXPECT_TRUE(r.path.back().isApprox(Vector3d(2, 1, 1)));
  for (std::size_t i = 1; i < r.path.size(); ++i) EXPECT_LE((r.path[i] - r.path[i - 1]).norm(), 0.5 + 1e-9);
}

TEST(Planner, PassesAWallThroughAOneMetreGap) {
  const auto wall = wall_with_gap(1.0, 1.0);
  Planner p(disc_params());
  p.set_map(wall, kRes, Vector3d(0, 0, 1));
  const auto r = p.plan(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1));
  ASSERT_EQ(r.reason, Reason::none) << r.detail;
  EXPECT_TRUE(p.path_valid(r.path));
  expect_dense_clearance(r.path, wall, 0.2 + 0.05 - kRes);
  // It crosses the wall's plane inside the gap.
  bool crossed = false;
  for (std::size_t i = 1; i < r.path.size(); ++i) {
    const Vector3d a = r.path[i - 1], b = r.path[i];
    if ((a.x() - 1.55) * (b.x() - 1.55) <= 0) {
      const double y = a.y() + (b.y() - a.y()) * (1.55 - a.x()) / (b.x() - a.x());
      EXPECT_GT(y, 0.5);
      EXPECT_LT(y, 1.5);
      crossed = true;
    }
  }
  EXPECT_TRUE(crossed);
  EXPECT_LT(r.cost_m, 4.5);  // RRT* with shortcuts: well below a wandering path
}

TEST(Planner, ThePapersNarrowGapIsPassableAndANarrowerOneIsNot) {
  {
    const auto wall = wall_with_gap(1.0, 0.68);
    Planner p(disc_params());
    p.set_map(wall, kRes, Vector3d(0, 0, 1));
    const auto r = p.plan(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1));
    ASSERT_EQ(r.reason, Reason::none) << r.detail;
    expect_dense_clearance(r.path, wall, 0.25 - kRes);
  }
  {
    const auto wall = wall_with_gap(1.0, 0.4);
    Planner p(disc_params());
    p.set_map(wall, kRes, Vector3d(0, 0, 1));
    const auto r = p.plan(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1));
    EXPECT_EQ(r.reason, Reason::unreachable) << r.detail;
    EXPECT_TRUE(r.path.empty());
  }
}

TEST(Planner, ReasonsForOccupiedStartAndGoalAndInvalidGoals) {
  const auto wall = wall_with_gap(1.0, 1.0);
  Planner p(disc_params());
  EXPECT_EQ(p.plan(Vector3d(0, 0, 1), Vector3d(1, 0, 1)).reason, Reason::no_map);
  p.set_map(wall, kRes, Vector3d(0, 0, 1));
  EXPECT_EQ(p.plan(Vector3d(0, 0, 1), Vector3d(1.55, -1.0, 1)).reason, Reason::goal_occupied);
  EXPECT_EQ(p.plan(Vector3d(1.4, -1.0, 1), Vector3d(0, 0, 1)).reason, Reason::start_occupied);
  EXPECT_EQ(p.plan(Vector3d(0, 0, 1), Vector3d(NAN, 0, 1)).reason, Reason::goal_invalid);
  EXPECT_EQ(p.plan(Vector3d(0, 0, 1), Vector3d(100, 0, 1)).reason, Reason::goal_invalid);  // outside the geofence
}

TEST(Planner, AGoalBeyondTheHorizonGivesAPathEndingOnItTowardTheGoal) {
  Planner p(disc_params());
  p.set_map({}, kRes, Vector3d(0, 0, 1));
  const auto r = p.plan(Vector3d(0, 0, 1), Vector3d(10, 0, 1));
  ASSERT_EQ(r.reason, Reason::none) << r.detail;
  EXPECT_FALSE(r.target_is_goal);
  // In open space the horizon's point nearest to the goal is on the line to it: the path ends inside
  // the horizon, on that line, and short of its edge by less than one RRT* extension step.
  const PlannerParams pp = disc_params();
  EXPECT_LE(r.path.back().x(), pp.horizon_m);
  EXPECT_GT(r.path.back().x(), pp.horizon_m - pp.range_m);
  EXPECT_NEAR(r.path.back().y(), 0.0, 1e-6);
}

TEST(Planner, SphereRegionPlansIn3d) {
  PlannerParams pp = disc_params();
  pp.disc = false;
  Planner p(pp);
  const auto wall = wall_with_gap(1.0, 1.0);
  p.set_map(wall, kRes, Vector3d(0, 0, 1));
  const auto r = p.plan(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1.2));
  ASSERT_EQ(r.reason, Reason::none) << r.detail;
  expect_dense_clearance(r.path, wall, 0.25 - kRes);
  EXPECT_NEAR(r.path.back().z(), 1.2, 0.06);
}

TEST(Session, FollowsReplansKeepingAValidPathPausesForTheBypassAndReaches) {
  SessionParams sp;
  sp.replan_period_s = 0.5;
  Session s(disc_params(), sp);
  const auto wall = wall_with_gap(1.0, 1.0);
  s.set_map(wall, kRes, Vector3d(0, 0, 1));
  s.set_goal(7, Vector3d(2.5, 0, 1));
  auto out = s.update(0.0, Vector3d(0, 0, 1));
  ASSERT_TRUE(out.path.has_value()) << s.status().detail;
  ASSERT_TRUE(out.status.has_value());
  EXPECT_EQ(out.status->state, State::following);
  EXPECT_EQ(out.status->goal_id, 7u);
  const auto first = *out.path;
  // A replan a period later keeps the still-valid path (no setpoint jump) unless much better.
  out = s.update(0.6, first[1]);
  if (out.path) {
    EXPECT_LT(length(*out.path), length(first) * 0.9);
  }
  const auto kept = s.path();
  // The person pulls the drone 1 m off the path: paused, no new path.
  out = s.update(0.7, first[1] + Vector3d(0, -1.0, 0));
  ASSERT_TRUE(out.status.has_value());
  EXPECT_EQ(out.status->state, State::paused);
  EXPECT_FALSE(out.path.has_value());
  out = s.update(2.0, first[1] + Vector3d(0, -1.0, 0));
  EXPECT_FALSE(out.path.has_value());
  // Back near the path: it resumes toward the goal.
  out = s.update(2.1, kept[kept.size() / 2]);
  ASSERT_TRUE(out.status.has_value());
  EXPECT_EQ(out.status->state, State::following);
  // At the goal: reached.
  out = s.update(3.0, Vector3d(2.45, 0.02, 1));
  ASSERT_TRUE(out.status.has_value());
  EXPECT_EQ(out.status->state, State::reached);
}

TEST(Session, UnreachableGoalFailsWithItsReasonAndCancelReports) {
  Session s(disc_params(), SessionParams{});
  s.set_map(wall_with_gap(1.0, 0.4), kRes, Vector3d(0, 0, 1));
  s.set_goal(3, Vector3d(2.5, 0, 1));
  auto out = s.update(0.0, Vector3d(0, 0, 1));
  ASSERT_TRUE(out.status.has_value());
  EXPECT_EQ(out.status->state, State::failed);
  EXPECT_EQ(out.status->reason, Reason::unreachable);
  s.set_goal(4, Vector3d(0.5, 0.5, 1));
  out = s.update(1.0, Vector3d(0, 0, 1));
  EXPECT_EQ(s.status().state, State::following);
  s.cancel(4);
  out = s.update(1.1, Vector3d(0, 0, 1));
  ASSERT_TRUE(out.status.has_value());
  EXPECT_EQ(out.status->reason, Reason::cancelled);
  ASSERT_TRUE(out.path.has_value());
  EXPECT_TRUE(out.path->empty());
}

namespace {
// The border of unobserved space around an observed box [-1, x_end] x [-1.5, 1.5] (z from 0 to 2),
// as map/local carries it: the centres of the 0.1 m cells just outside the box's faces.
std::vector<float> border_of_box(double x_end) {
  std::vector<float> u;
  auto add = [&](double x, double y, double z) { u.insert(u.end(), {float(x), float(y), float(z)}); };
  const int x_cells = static_cast<int>(std::lround(x_end / 0.1));
  for (int j = -15; j < 15; ++j)
    for (int k = 0; k < 20; ++k) {
      add(-1.05, (j + 0.5) * 0.1, (k + 0.5) * 0.1);
      add(x_end + 0.05, (j + 0.5) * 0.1, (k + 0.5) * 0.1);
    }
  for (int i = -10; i < x_cells; ++i)
    for (int k = 0; k < 20; ++k) {
      add((i + 0.5) * 0.1, -1.55, (k + 0.5) * 0.1);
      add((i + 0.5) * 0.1, 1.55, (k + 0.5) * 0.1);
    }
  return u;
}
}  // namespace

TEST(Planner, AGoalInUnobservedSpaceIsApproachedThroughObservedSpaceOnly) {
  // Observed space ends at x = 1.0; the goal at x = 2.5 is clear of every occupied voxel but lies in
  // unobserved space. The path ends at the observed point nearest the goal: 0.25 m (the clearance)
  // plus up to a voxel before the border cells' faces at x = 1.0, and every point of it keeps 0.25 m
  // from them.
  Planner p(disc_params());
  const std::vector<float> border = border_of_box(1.0);
  p.set_map({}, kRes, Vector3d(0, 0, 1), border, 0.1);
  const PlanResult r = p.plan(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1));
  ASSERT_EQ(r.reason, Reason::none) << r.detail;
  EXPECT_TRUE(r.toward_unobserved);
  EXPECT_FALSE(r.target_is_goal);
  EXPECT_NEAR(r.path.back().x(), 0.75, 0.06);
  EXPECT_NEAR(r.path.back().y(), 0.0, 0.06);
  std::vector<float> cells;  // the border cells as the voxels they hold, for the exact clearance
  for (std::size_t i = 0; i < border.size(); i += 3)
    for (int d = 0; d < 8; ++d)
      cells.insert(cells.end(), {float(border[i] - 0.025 + 0.05 * (d & 1)), float(border[i + 1] - 0.025 + 0.05 * ((d >> 1) & 1)),
                                 float(border[i + 2] - 0.025 + 0.05 * ((d >> 2) & 1))});
  expect_dense_clearance(r.path, cells, 0.25);
  // With the border left out (unknown_is_free), the same goal is planned to directly.
  Planner free(disc_params());
  free.set_map({}, kRes, Vector3d(0, 0, 1));
  const PlanResult f = free.plan(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1));
  ASSERT_EQ(f.reason, Reason::none);
  EXPECT_TRUE(f.target_is_goal);
  // A goal next to an observed obstacle is still refused at once.
  Planner occupied(disc_params());
  occupied.set_map(wall_with_gap(0.0, 0.0), kRes, Vector3d(0, 0, 1), border_of_box(3.0), 0.1);
  EXPECT_EQ(occupied.plan(Vector3d(0, 0, 1), Vector3d(1.55, 0.5, 1)).reason, Reason::goal_occupied);
}

TEST(Session, BackOnThePathAfterABypassItIsFollowedAgainEvenWhenTheReplanFails) {
  // Observed space ends at x = 1.0 and the goal lies beyond, so the path ends at the best observed
  // point and, from there, replanning fails until the map grows. The person pulls the drone off
  // (paused) and brings it back to the path's end: the session follows its path again, though the
  // replan from there still fails and the path stays.
  SessionParams sp;
  sp.replan_period_s = 0.5;
  Session s(disc_params(), sp);
  s.set_map({}, kRes, Vector3d(0, 0, 1), border_of_box(1.0), 0.1);
  s.set_goal(5, Vector3d(2.5, 0, 1));
  auto out = s.update(0.0, Vector3d(0, 0, 1));
  ASSERT_TRUE(out.path.has_value()) << s.status().detail;
  const Vector3d end = out.path->back();
  EXPECT_EQ(s.status().state, State::following);
  out = s.update(1.0, end + Vector3d(0, 0.8, 0));
  EXPECT_EQ(s.status().state, State::paused);
  out = s.update(2.0, end);
  EXPECT_EQ(s.status().state, State::following) << s.status().detail;
  EXPECT_FALSE(out.path.has_value());
  EXPECT_FALSE(out.kept_path_because.empty());  // the replan from the path's end failed: why is told
  EXPECT_EQ(s.path().back(), end);
}

TEST(Session, AGoalInUnobservedSpaceWaitsForTheMapAndIsReachedWhenItIsSeen) {
  Session s(disc_params(), SessionParams{});
  s.set_map({}, kRes, Vector3d(0, 0, 1), border_of_box(1.0), 0.1);
  s.set_goal(1, Vector3d(2.5, 0, 1));
  auto out = s.update(0.0, Vector3d(0, 0, 1));
  ASSERT_TRUE(out.status.has_value());
  EXPECT_EQ(out.status->state, State::following) << out.status->detail;
  ASSERT_TRUE(out.path.has_value());
  EXPECT_LT(out.path->back().x(), 1.0);
  // At the edge of what is observed, nothing nearer the goal: not a failure, the session waits.
  s.set_map({}, kRes, Vector3d(0.75, 0, 1), border_of_box(1.0), 0.1);
  out = s.update(1.0, Vector3d(0.75, 0, 1));
  EXPECT_NE(s.status().state, State::failed) << s.status().detail;
  out = s.update(2.0, Vector3d(0.75, 0, 1));
  EXPECT_NE(s.status().state, State::failed) << s.status().detail;
  // The camera sees on to x = 3.5: the goal is planned to and the new path ends on it.
  s.set_map({}, kRes, Vector3d(0.75, 0, 1), border_of_box(3.5), 0.1);
  out = s.update(3.0, Vector3d(0.75, 0, 1));
  EXPECT_EQ(s.status().state, State::following);
  ASSERT_FALSE(s.path().empty());
  EXPECT_NEAR((s.path().back() - Vector3d(2.5, 0, 1)).norm(), 0.0, 0.06);
  // A goal given while the drone is already at the edge of what is observed: planning, not failed.
  Session edge(disc_params(), SessionParams{});
  edge.set_map({}, kRes, Vector3d(0.75, 0, 1), border_of_box(1.0), 0.1);
  edge.set_goal(3, Vector3d(2.5, 0, 1));
  edge.update(0.0, Vector3d(0.75, 0, 1));
  EXPECT_EQ(edge.status().state, State::planning) << edge.status().detail;
  edge.set_map({}, kRes, Vector3d(0.75, 0, 1), border_of_box(3.5), 0.1);
  edge.update(1.0, Vector3d(0.75, 0, 1));
  EXPECT_EQ(edge.status().state, State::following) << edge.status().detail;
  // A goal the observed map rules out (a wall without a gap, all of it observed) still fails for good.
  Session walled(disc_params(), SessionParams{});
  walled.set_map(wall_with_gap(0.0, 0.0), kRes, Vector3d(0, 0, 1), border_of_box(3.5), 0.1);
  walled.set_goal(2, Vector3d(2.5, 0, 1));
  walled.update(4.0, Vector3d(0, 0, 1));
  EXPECT_EQ(walled.status().state, State::failed);
  EXPECT_EQ(walled.status().reason, Reason::unreachable);
}

TEST(Planner, AGoalInTheShadowOfAWallIsApproachedAroundItNotInFrontOfIt) {
  // A wall at x = 1.5 m, |y| < 1.3 m; observed space is the box [-1, 4] x [-2.5, 2.5] except the
  // wall's shadow (x > 1.55, |y| < 1.3), which nobody has seen; the goal (2.5, 0) lies in it. The
  // point nearest the goal is in front of the wall (x ~ 1.15, 1.35 m away), from where the way on
  // runs back round the wall; the target is instead beside the shadow, from where it is shortest.
  std::vector<float> wall;
  for (int iy = -26; iy < 26; ++iy)
    for (int iz = 0; iz < 40; ++iz) wall.insert(wall.end(), {float(centre(30)), float(centre(iy)), float(centre(iz))});
  auto observed = [](int i, int j) {  // 0.1 m cells (x, y), all heights
    const double x = (i + 0.5) * 0.1, y = (j + 0.5) * 0.1;
    if (x < -1 || x > 4 || y < -2.5 || y > 2.5) return false;
    return !(x > 1.55 && std::abs(y) < 1.3);
  };
  std::vector<float> border;
  for (int i = -12; i < 42; ++i)
    for (int j = -27; j < 27; ++j) {
      if (observed(i, j)) continue;
      if (!observed(i - 1, j) && !observed(i + 1, j) && !observed(i, j - 1) && !observed(i, j + 1)) continue;
      for (int k = 0; k < 20; ++k) border.insert(border.end(), {float((i + 0.5) * 0.1), float((j + 0.5) * 0.1), float((k + 0.5) * 0.1)});
    }
  PlannerParams params = disc_params();
  params.horizon_m = 4.0;
  Planner p(params);
  p.set_map(wall, kRes, Vector3d(0, 0, 1), border, 0.1);
  const PlanResult r = p.plan(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1));
  ASSERT_EQ(r.reason, Reason::none) << r.detail;
  EXPECT_TRUE(r.toward_unobserved);
  EXPECT_GT(r.path.back().x(), 1.6) << r.path.back().transpose();
  EXPECT_GT(std::abs(r.path.back().y()), 1.3) << r.path.back().transpose();
}

TEST(Planner, ADroneAtTheEdgeOfObservedSpacePlansFromJustInside) {
  // Observed space ends at x = 1.0 (border cells from x = 1.0); the drone is at x = 0.85, 0.15 m from
  // it, closer than the planner's 0.25 m (the safety filter lets it come that close). A goal back in
  // observed space is planned to from the nearest valid point, and the path starts at the drone.
  Planner p(disc_params());
  p.set_map({}, kRes, Vector3d(0, 0, 1), border_of_box(1.0), 0.1);
  const Vector3d drone(0.85, 0, 1);
  ASSERT_FALSE(p.state_valid(drone));
  const PlanResult r = p.plan(drone, Vector3d(-0.5, 0.5, 1));
  ASSERT_EQ(r.reason, Reason::none) << r.detail;
  EXPECT_TRUE(r.target_is_goal);
  EXPECT_TRUE(r.path.front().isApprox(drone));
  ASSERT_GE(r.path.size(), 3u);
  EXPECT_LE((r.path[1] - drone).norm(), 0.3 + 1e-9);
  EXPECT_TRUE(p.state_valid(r.path[1]));
  // Next to an occupied voxel instead, the drone is refused as before (start occupied).
  Planner q(disc_params());
  q.set_map(wall_with_gap(0.0, 0.0), kRes, Vector3d(0, 0, 1), border_of_box(3.0), 0.1);
  EXPECT_EQ(q.plan(Vector3d(1.3, 0, 1), Vector3d(-0.5, 0.5, 1)).reason, Reason::start_occupied);
}

namespace {
// Voxel centres of a box [lo, hi] on the 5 cm lattice.
std::vector<float> block(const Vector3d& lo, const Vector3d& hi) {
  std::vector<float> v;
  for (double x = lo.x(); x <= hi.x() + 1e-9; x += kRes)
    for (double y = lo.y(); y <= hi.y() + 1e-9; y += kRes)
      for (double z = lo.z(); z <= hi.z() + 1e-9; z += kRes) v.insert(v.end(), {float(x), float(y), float(z)});
  return v;
}
}  // namespace

TEST(Session, APathTheMapHasInvalidatedIsNotFollowedAfterAFailedReplan) {
  // Goal 1 straight ahead in open space. Then a wall (x = 1.2, y from -1.0 to 0.3) across the path
  // and a voxel 0.2 m from the drone: the replan fails (start occupied, not final). The drone moves
  // clear; with no new map the next plan's detour north, longer than what is left of the old path,
  // replaces it: the old one collides, so it is no path to keep.
  Session s(disc_params(), SessionParams{});
  s.set_map({}, kRes, Vector3d(0, 0, 1));
  s.set_goal(1, Vector3d(2.5, 0, 1));
  s.update(0.0, Vector3d(0, 0, 1));
  ASSERT_EQ(s.status().state, State::following);
  std::vector<float> blocked = block(Vector3d(1.175, -1.0, 0.5), Vector3d(1.225, 0.3, 1.5));
  blocked.insert(blocked.end(), {0.0f, 0.2f, 1.0f});
  s.set_map(blocked, kRes, Vector3d(0, 0, 1));
  s.update(0.1, Vector3d(0, 0, 1));
  EXPECT_EQ(s.status().state, State::planning);
  EXPECT_EQ(s.status().reason, Reason::start_occupied);
  s.update(1.0, Vector3d(0, -0.6, 1));
  EXPECT_EQ(s.status().state, State::following) << s.status().detail;
  ASSERT_GE(s.path().size(), 2u);
  EXPECT_TRUE(s.planner().path_clear(s.path()));
}

TEST(Session, EveryGoalGetsAStatusWithItsOwnIdAndAReachedGoalsPathEnds) {
  Session s(disc_params(), SessionParams{});
  s.set_map({}, kRes, Vector3d(0, 0, 1));
  s.set_goal(66, Vector3d(2.0, 0, 1));
  s.update(0.0, Vector3d(0, 0, 1));
  ASSERT_EQ(s.status().state, State::following);
  // A NaN goal and one 30 m outside the geofence, each while a path is held: each answered with its id.
  s.set_goal(67, Vector3d(std::nan(""), 0, 1));
  auto out = s.update(0.1, Vector3d(0, 0, 1));
  ASSERT_TRUE(out.status.has_value());
  EXPECT_EQ(out.status->goal_id, 67u);
  EXPECT_EQ(out.status->state, State::failed);
  EXPECT_EQ(out.status->reason, Reason::goal_invalid);
  ASSERT_TRUE(out.path.has_value());
  EXPECT_TRUE(out.path->empty());  // goal 66's path ended with it
  s.set_goal(68, Vector3d(50, 0, 1));
  out = s.update(0.2, Vector3d(0, 0, 1));
  ASSERT_TRUE(out.status.has_value());
  EXPECT_EQ(out.status->goal_id, 68u);
  EXPECT_EQ(out.status->reason, Reason::goal_invalid);
  // A cancel with nothing active changes nothing; a cancel of a named goal carries its id.
  EXPECT_FALSE(s.cancel(0));
  EXPECT_TRUE(s.cancel(69));
  out = s.update(0.3, Vector3d(0, 0, 1));
  ASSERT_TRUE(out.status.has_value());
  EXPECT_EQ(out.status->goal_id, 69u);
  EXPECT_EQ(out.status->reason, Reason::cancelled);
  // Goal 71 reached: its path is cleared at once. Moved 1 m to the side, goal 72 is planned, not
  // taken for a bypass of 71's path.
  s.set_goal(71, Vector3d(1.0, 0, 1));
  s.update(1.0, Vector3d(0, 0, 1));
  out = s.update(2.0, Vector3d(0.95, 0, 1));
  EXPECT_EQ(s.status().state, State::reached);
  ASSERT_TRUE(out.path.has_value());
  EXPECT_TRUE(out.path->empty());
  s.set_goal(72, Vector3d(1.0, -2.0, 1));
  s.update(3.0, Vector3d(0.95, 1.0, 1));
  EXPECT_EQ(s.status().goal_id, 72u);
  EXPECT_EQ(s.status().state, State::following) << s.status().detail;
}

namespace {
// The wall of tests/support/slanted_wall.hpp at 5 cm, z from 0.5 to 1.5 m.
std::vector<float> slanted_wall(double angle_rad, double gap_m, double offset_m) {
  return mri::test::slanted_wall_voxels(angle_rad, gap_m, offset_m, kRes, 10, 30);
}
}  // namespace

TEST(Planner, ThePapersGapIsPassableAtAnAngleAndANarrowerOneNever) {
  // The reachability check before RRT* may never refuse what the planner's own checks accept (with
  // 6 neighbours it refused the gap at 20 degrees, offset 0, and at 45 degrees, offsets 0.017 and
  // 0.031), and the field's old rule, centres less a voxel, left no corridor at 30 and 45). The 0.68 m
  // gap at 0, 20, 30 and 45 degrees: a path through it, every state keeping the
  // clearance; a 0.40 m gap is refused at every angle and offset.
  for (const double deg : {0.0, 20.0, 30.0, 45.0})
    for (const double offset : {0.0, 0.017, 0.031}) {
      const double a = deg * M_PI / 180;
      {
        Planner p(disc_params());
        p.set_map(slanted_wall(a, 0.68, offset), kRes, Vector3d(0, 0, 1));
        const PlanResult r = p.plan(Vector3d(0, 0, 1), Vector3d(2.8, 0, 1));
        EXPECT_EQ(r.reason, Reason::none) << deg << " deg, offset " << offset << ": " << r.detail;
        if (r.reason == Reason::none) {
          EXPECT_TRUE(p.path_valid(r.path));
        }
      }
      {
        Planner p(disc_params());
        p.set_map(slanted_wall(a, 0.40, offset), kRes, Vector3d(0, 0, 1));
        const PlanResult r = p.plan(Vector3d(0, 0, 1), Vector3d(2.8, 0, 1));
        EXPECT_NE(r.reason, Reason::none) << deg << " deg, offset " << offset;
      }
    }
}

TEST(Session, ADroneTakenOffItsPathKeepsThePathUntilItPauses) {
  // Goal behind a wall with two openings: the path takes the shorter. The person takes the drone
  // 0.45 m off it, toward the other: the replans that would now start from the hand's side do not
  // replace the path (the bypass would never be seen); at 0.7 m the session pauses.
  // Openings at y from -1.5 to -0.5 (1 m) and from 0.6 to 1.3 (0.7 m); the goal beyond the first.
  std::vector<float> wall = block(Vector3d(1.475, -3.025, 0.525), Vector3d(1.525, -1.525, 1.475));
  const std::vector<float> middle = block(Vector3d(1.475, -0.475, 0.525), Vector3d(1.525, 0.575, 1.475));
  const std::vector<float> north = block(Vector3d(1.475, 1.325, 0.525), Vector3d(1.525, 3.025, 1.475));
  wall.insert(wall.end(), middle.begin(), middle.end());
  wall.insert(wall.end(), north.begin(), north.end());
  Session s(disc_params(), SessionParams{});
  s.set_map(wall, kRes, Vector3d(0, 0, 1));
  s.set_goal(1, Vector3d(2.5, -1.0, 1));
  s.update(0.0, Vector3d(0, 0, 1));
  ASSERT_EQ(s.status().state, State::following);
  const std::vector<Vector3d> first = s.path();
  for (const Vector3d& q : first) ASSERT_LT(q.y(), 0.1) << "through the southern opening";
  for (int i = 1; i <= 10; ++i) {
    s.set_map(wall, kRes, Vector3d(0.3, 0.4, 1));
    s.update(0.5 * i, Vector3d(0.3, 0.45, 1));
  }
  EXPECT_EQ(s.path(), first);
  s.update(6.0, Vector3d(0.6, 0.9, 1));
  EXPECT_EQ(s.status().state, State::paused);
}

// RRT* with a budget too short to sample its way through a long zig-zag corridor finds nothing; the
// planner then flies the distance field's corridor, shortened, and every point of it keeps the
// clearance (checked here against every voxel cube). With the fallback off, the same plan fails.
TEST(Planner, WhenRrtStarRunsOutOfTimeTheCorridorOfTheDistanceFieldIsFlown) {
  // Three walls across x, alternately open at the top and the bottom (0.7 m openings): the straight
  // line is blocked and the way zig-zags.
  std::vector<float> v;
  auto wall = [&](double x, double open_lo, double open_hi) {  // voxel centres on the grid
    for (int jy = -50; jy < 50; ++jy) {
      const double y = (jy + 0.5) * kRes;
      if (y > open_lo && y < open_hi) continue;
      for (int kz = 12; kz < 28; ++kz) v.insert(v.end(), {float(x), float(y), float((kz + 0.5) * kRes)});
    }
  };
  wall(0.625, 1.3, 2.0);
  wall(1.225, -2.0, -1.3);
  wall(1.825, 1.3, 2.0);
  PlannerParams params = disc_params();
  params.time_budget_s = 1e-4;  // far too short for RRT* to get through
  params.stop_at_first_solution = false;
  {
    Planner p(params);
    p.set_map(v, kRes, Vector3d(1.2, 0, 1));
    const auto r = p.plan(Vector3d(0, 0, 1), Vector3d(2.4, 0, 1));
    ASSERT_EQ(r.reason, Reason::none) << r.detail;
    EXPECT_TRUE(r.corridor);
    EXPECT_NE(r.detail.find("corridor"), std::string::npos);
    EXPECT_TRUE((r.path.front() - Vector3d(0, 0, 1)).norm() < 1e-9);
    EXPECT_TRUE((r.path.back() - Vector3d(2.4, 0, 1)).norm() < 1e-9);
    // Edges are checked every quarter voxel; between two checks the clearance can dip by an eighth.
    expect_dense_clearance(r.path, v, 0.25 - kRes / 8);
    EXPECT_TRUE(p.path_valid(r.path));
    // Shortened: far fewer corners than corridor cells, and the way is not much longer than the
    // zig-zag it must take (about 2.4 m forward plus 3 x 1.65 m sideways).
    EXPECT_LT(r.cost_m, 9.0);
  }
  params.corridor_fallback = false;
  Planner off(params);
  off.set_map(v, kRes, Vector3d(1.2, 0, 1));
  const auto r = off.plan(Vector3d(0, 0, 1), Vector3d(2.4, 0, 1));
  EXPECT_EQ(r.reason, Reason::timeout) << r.detail;
}
