// Planning benchmarks: RRT* on the narrow-gap map and on an open map (time to the first solution,
// path cost at the time budget), validity from the distance field against OctoMap point queries on
// the same map (agreement and time), and the replan rate the planner sustains.
//   mri_bench_planning [--runs N]   (N plans per first-solution figure, 200 by default)
#include <octomap/OcTree.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>

#include "goal.hpp"
#include "planner.hpp"

using namespace mri::planning;
using Eigen::Vector3d;

namespace {
constexpr double kRes = 0.05;

std::vector<float> narrow_gap_map() {  // the wall x ~ 1.5 m with the paper's 0.68 m gap at y = 1 m
  std::vector<float> v;
  for (int ix = 30; ix <= 31; ++ix)
    for (int iy = -60; iy < 60; ++iy) {
      const double c = (iy + 0.5) * kRes;
      if (c + kRes / 2 > 1.0 - 0.34 && c - kRes / 2 < 1.0 + 0.34) continue;
      for (int iz = 0; iz < 40; ++iz) v.insert(v.end(), {float((ix + 0.5) * kRes), float(c), float((iz + 0.5) * kRes)});
    }
  return v;
}

std::vector<float> open_map() {  // a few pillars, one of them on the straight line to the goal
  std::vector<float> v;
  for (const auto& [px, py] : {std::pair{1.2, 0.1}, std::pair{2.0, -1.5}, std::pair{-1.0, 1.0}})
    for (int iz = 0; iz < 40; ++iz)
      for (int a = -3; a <= 3; ++a)
        for (int b = -3; b <= 3; ++b)
          if (a * a + b * b <= 9) v.insert(v.end(), {float(px + a * kRes), float(py + b * kRes), float((iz + 0.5) * kRes)});
  return v;
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[std::min(v.size() - 1, static_cast<std::size_t>(p * double(v.size())))];
}

struct RrtFigures {
  double p50_ms = 0, p90_ms = 0, p99_ms = 0, share_within_20ms = 0, cost_m = 0;
  int failures = 0;
};

// First-solution times of `runs` plans that stop at their first solution, and the cost at the
// 200 ms budget of `cost_runs` full ones; guide_bias as given (0: RRT*'s own uniform sampling).
RrtFigures rrt_runs(const char* name, const std::vector<float>& map, const Vector3d& goal, int runs, int cost_runs, double guide_bias) {
  std::vector<double> first, cost;
  RrtFigures f;
  PlannerParams pp;
  pp.disc = true;
  pp.altitude_m = 1.0;
  pp.time_budget_s = 0.2;
  pp.guide_bias = guide_bias;
  for (int i = 0; i < runs + cost_runs; ++i) {
    PlannerParams q = pp;
    q.stop_at_first_solution = i < runs;
    Planner planner(q);
    planner.set_map(map, kRes, Vector3d(0, 0, 1));
    const auto r = planner.plan(Vector3d(0, 0, 1), goal);
    if (r.reason != Reason::none || r.first_solution_s < 0) {
      ++f.failures;
      continue;
    }
    if (i < runs) first.push_back(r.first_solution_s * 1000);
    else cost.push_back(r.cost_m);
  }
  f.p50_ms = percentile(first, 0.5);
  f.p90_ms = percentile(first, 0.9);
  f.p99_ms = percentile(first, 0.99);
  f.share_within_20ms = first.empty() ? 0 : double(std::count_if(first.begin(), first.end(), [](double t) { return t <= 20; })) / double(runs);
  f.cost_m = percentile(cost, 0.5);
  std::printf("%-12s guide %.2f  %3d plans  first solution median %6.2f ms p90 %6.2f ms p99 %6.2f ms, %5.1f %% within 20 ms"
              "  |  cost at the 200 ms budget median %.3f m (%d plans)  failures %d\n",
              name, guide_bias, runs, f.p50_ms, f.p90_ms, f.p99_ms, 100 * f.share_within_20ms, f.cost_m, cost_runs, f.failures);
  return f;
}
}  // namespace

int main(int argc, char** argv) {
  int runs = 200;
  for (int i = 1; i + 1 < argc; i += 2)
    if (std::string(argv[i]) == "--runs") runs = std::stoi(argv[i + 1]);
  std::printf("RRT* in a 3 m disc horizon, robot radius 0.2 m + margin 0.05 m, 5 cm voxels; the shipped sampler\n"
              "(guide_bias %.2f: that share of the samples near the distance field's chain to the target) against RRT*'s own\n"
              "uniform sampling (0)\n",
              PlannerParams{}.guide_bias);
  const double shipped = PlannerParams{}.guide_bias;
  const RrtFigures gap = rrt_runs("narrow gap", narrow_gap_map(), Vector3d(2.5, 0, 1), runs, 20, shipped);
  const RrtFigures gap_uniform = rrt_runs("narrow gap", narrow_gap_map(), Vector3d(2.5, 0, 1), runs, 20, 0.0);
  const RrtFigures open = rrt_runs("open", open_map(), Vector3d(2.5, 0.3, 1), runs, 20, shipped);
  rrt_runs("open", open_map(), Vector3d(2.5, 0.3, 1), runs, 20, 0.0);
  const bool found = gap.failures == 0 && open.failures == 0;
  mri::bench::goal("planning", "first RRT* path through the 0.68 m gap, p90", mri::bench::fmt("%.1f ms", gap.p90_ms), "<= 10 ms",
                   mri::bench::fmt("uniform sampling %.1f ms", gap_uniform.p90_ms), found && gap.p90_ms <= 10);
  mri::bench::goal("planning", "first RRT* path through the 0.68 m gap within 20 ms", mri::bench::fmt("%.1f %% of plans", 100 * gap.share_within_20ms),
                   ">= 99 %", mri::bench::fmt("uniform sampling %.1f %%", 100 * gap_uniform.share_within_20ms),
                   found && gap.share_within_20ms >= 0.99);
  std::printf("\n");

  // Validity: the distance field against OctoMap point queries (is any voxel within the clearance?).
  const auto map = narrow_gap_map();
  PlannerParams pp;
  pp.disc = true;
  pp.altitude_m = 1.0;
  Planner planner(pp);
  const auto b0 = std::chrono::steady_clock::now();
  planner.set_map(map, kRes, Vector3d(0, 0, 1));
  const double build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - b0).count();
  octomap::OcTree tree(kRes);
  for (std::size_t i = 0; i + 2 < map.size(); i += 3) tree.updateNode(octomap::point3d(map[i], map[i + 1], map[i + 2]), true);
  const double need = pp.robot_radius_m + pp.margin_m;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-3, 3);
  std::vector<Vector3d> samples;
  for (int i = 0; i < 20000; ++i) samples.emplace_back(u(rng), u(rng), 1.0);
  std::vector<bool> edt_valid, octo_valid;
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& s : samples) edt_valid.push_back(planner.clear(s));
  const auto t1 = std::chrono::steady_clock::now();
  const int reach = static_cast<int>(std::ceil((need + kRes) / kRes));
  for (const auto& s : samples) {
    // A point is valid when no occupied voxel lies within `need` of it (box distance).
    bool ok = true;
    for (int a = -reach; a <= reach && ok; ++a)
      for (int b = -reach; b <= reach && ok; ++b)
        for (int c = -reach; c <= reach && ok; ++c) {
          const Vector3d q = s + Vector3d(a, b, c) * kRes;
          const auto* n = tree.search(q.x(), q.y(), q.z());
          if (!n || !tree.isNodeOccupied(n)) continue;
          const octomap::point3d vc = tree.keyToCoord(tree.coordToKey(q.x(), q.y(), q.z()));
          const Vector3d d = (s - Vector3d(vc.x(), vc.y(), vc.z())).cwiseAbs() - Vector3d::Constant(kRes / 2);
          if (d.cwiseMax(0.0).norm() < need) ok = false;
        }
    octo_valid.push_back(ok);
  }
  const auto t2 = std::chrono::steady_clock::now();
  int agree = 0, edt_stricter = 0, edt_looser = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    agree += edt_valid[i] == octo_valid[i];
    edt_stricter += !edt_valid[i] && octo_valid[i];
    edt_looser += edt_valid[i] && !octo_valid[i];
  }
  const double edt_us = std::chrono::duration<double, std::micro>(t1 - t0).count() / samples.size();
  const double octo_us = std::chrono::duration<double, std::micro>(t2 - t1).count() / samples.size();
  std::printf("validity of %zu states: distance field %.3f us/query (built in %.1f ms), OctoMap point queries %.1f us/query\n",
              samples.size(), edt_us, build_ms, octo_us);
  std::printf("agreement %.2f%%; field stricter %d, field looser %d (both 0: the field measures the voxels' cubes)\n",
              100.0 * agree / samples.size(), edt_stricter, edt_looser);
  mri::bench::goal("planning", "validity query, distance field", mri::bench::fmt("%.3f us", edt_us), "faster than OctoMap queries, 0 looser",
                   mri::bench::fmt("OctoMap point queries %.1f us", octo_us), edt_us < octo_us && edt_looser == 0);
  std::printf("\n");

  // Replan rate: map update + plan to a goal beyond the gap, back to back for 3 s.
  PlannerParams rp;
  rp.disc = true;
  rp.altitude_m = 1.0;
  rp.time_budget_s = 0.05;
  Planner replanner(rp);
  int plans = 0, ok = 0;
  const auto r0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - r0 < std::chrono::seconds(3)) {
    replanner.set_map(map, kRes, Vector3d(0, 0, 1));
    ok += replanner.plan(Vector3d(0, 0, 1), Vector3d(2.5, 0, 1)).reason == Reason::none;
    ++plans;
  }
  std::printf("replans (map rebuild + RRT* with a 50 ms budget) sustained: %.1f Hz, %d of %d found a path (goal >= 5 Hz)\n",
              plans / 3.0, ok, plans);
  mri::bench::goal("planning", "replans sustained (map rebuild + RRT*, 50 ms budget)", mri::bench::fmt("%.1f Hz", plans / 3.0), ">= 5 Hz",
                   "map/local's 10 Hz", plans / 3.0 >= 5 && ok == plans);
  return 0;
}
