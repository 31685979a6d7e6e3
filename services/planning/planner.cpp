#include "planner.hpp"


#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/MotionValidator.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <array>
#include <atomic>
#include <deque>
#include <limits>
#include <optional>
#include <unordered_map>
#include <chrono>
#include <cmath>
#include <mutex>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace mri::planning {

namespace {
// An OMPL motion validator that asks the planner's own edge check.
class EdgeValidator final : public ob::MotionValidator {
 public:
  using Check = std::function<bool(const ob::State*, const ob::State*)>;
  EdgeValidator(const ob::SpaceInformationPtr& si, Check check) : ob::MotionValidator(si), check_(std::move(check)) {}
  bool checkMotion(const ob::State* a, const ob::State* b) const override {
    const bool ok = check_(a, b);
    if (ok) ++valid_;
    else ++invalid_;
    return ok;
  }
  bool checkMotion(const ob::State* a, const ob::State* b, std::pair<ob::State*, double>& last_valid) const override {
    // The last valid point along the edge, at the check's own quarter-voxel steps.
    if (check_(a, b)) {
      ++valid_;
      return true;
    }
    ++invalid_;
    const unsigned n = std::max(1u, si_->getStateSpace()->validSegmentCount(a, b));
    ob::State* probe = si_->allocState();
    double good = 0;
    for (unsigned i = 1; i <= n; ++i) {
      const double t = static_cast<double>(i) / n;
      si_->getStateSpace()->interpolate(a, b, t, probe);
      if (!check_(a, probe)) break;
      good = t;
    }
    if (last_valid.first) si_->getStateSpace()->interpolate(a, b, good, last_valid.first);
    last_valid.second = good;
    si_->freeState(probe);
    return false;
  }

 private:
  Check check_;
};

// RRT*'s sampler: with probability `bias` a point of the guide (a chain of free cells from the start
// to the target) with Gaussian noise of sigma per axis, clamped to the bounds; otherwise uniform. The
// uniform share keeps every region sampled, so the guide speeds up the first solution without
// taking RRT*'s asymptotic optimality.
class GuidedSampler final : public ob::StateSampler {
 public:
  GuidedSampler(const ob::StateSpace* space, std::vector<Eigen::Vector3d> guide, double bias, double sigma)
      : ob::StateSampler(space), uniform_(space), guide_(std::move(guide)), bias_(bias), sigma_(sigma) {}
  void sampleUniform(ob::State* state) override {
    if (guide_.empty() || rng_.uniform01() >= bias_) return uniform_.sampleUniform(state);
    const auto& g = guide_[static_cast<std::size_t>(rng_.uniformInt(0, static_cast<int>(guide_.size()) - 1))];
    const auto* rv = space_->as<ob::RealVectorStateSpace>();
    auto* v = state->as<ob::RealVectorStateSpace::StateType>()->values;
    for (unsigned a = 0; a < rv->getDimension(); ++a)
      v[a] = std::clamp(g[static_cast<int>(a)] + rng_.gaussian(0.0, sigma_), rv->getBounds().low[a], rv->getBounds().high[a]);
  }
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    uniform_.sampleUniformNear(state, near, distance);
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double stdDev) override { uniform_.sampleGaussian(state, mean, stdDev); }

 private:
  ob::RealVectorStateSampler uniform_;
  std::vector<Eigen::Vector3d> guide_;
  double bias_, sigma_;
};
}  // namespace

const char* to_string(Reason r) {
  switch (r) {
    case Reason::none: return "none";
    case Reason::no_map: return "no map";
    case Reason::start_occupied: return "start occupied";
    case Reason::goal_occupied: return "goal occupied";
    case Reason::unreachable: return "unreachable";
    case Reason::timeout: return "timeout";
    case Reason::goal_invalid: return "goal invalid";
    case Reason::cancelled: return "cancelled";
  }
  return "?";
}

Planner::Planner(PlannerParams params) : params_(params) {
  static std::once_flag once;
  std::call_once(once, [&] {
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    if (params_.seed > 0) ompl::RNG::setSeed(params_.seed);
  });
}

void Planner::set_map(const std::vector<float>& voxels, double res, const Eigen::Vector3d& center,
                      const std::vector<float>& unknown, double unknown_cell) {
  center_ = center;
  const double pad = params_.horizon_m + required_clearance() + 2 * res;
  Eigen::Vector3d lo = center - Eigen::Vector3d::Constant(pad), hi = center + Eigen::Vector3d::Constant(pad);
  if (params_.disc) {
    lo.z() = params_.altitude_m - required_clearance() - 2 * res;
    hi.z() = params_.altitude_m + required_clearance() + 2 * res;
  } else {
    lo.z() = std::max(lo.z(), params_.geofence_min_m.z() - required_clearance());
    hi.z() = std::min(hi.z(), params_.geofence_max_m.z() + required_clearance());
  }
  auto inside = [&](float x, float y, float z) {
    return x >= lo.x() && x <= hi.x() && y >= lo.y() && y <= hi.y() && z >= lo.z() && z <= hi.z();
  };
  occupied_.clear();
  for (std::size_t i = 0; i + 2 < voxels.size(); i += 3)
    if (inside(voxels[i], voxels[i + 1], voxels[i + 2])) occupied_.insert(occupied_.end(), {voxels[i], voxels[i + 1], voxels[i + 2]});
  // Each unobserved border cell enters the field as the voxels it holds, so its whole extent is kept out.
  std::vector<float> all = occupied_;
  has_unknown_ = false;
  const int per = unknown_cell > 0 ? std::max(1, static_cast<int>(std::lround(unknown_cell / res))) : 1;
  for (std::size_t i = 0; i + 2 < unknown.size(); i += 3) {
    if (!inside(unknown[i], unknown[i + 1], unknown[i + 2])) continue;
    has_unknown_ = true;
    const Eigen::Vector3d corner = Eigen::Vector3d(unknown[i], unknown[i + 1], unknown[i + 2]) - Eigen::Vector3d::Constant(0.5 * per * res);
    for (int z = 0; z < per; ++z)
      for (int y = 0; y < per; ++y)
        for (int x = 0; x < per; ++x) {
          const Eigen::Vector3d v = corner + Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5) * res;
          all.insert(all.end(), {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())});
        }
  }
  field_.build(all, res, lo, hi);
  field_lo_ = lo;
  field_hi_ = hi;
  has_map_ = true;
}

bool Planner::in_region(const Eigen::Vector3d& p) const {
  if (!p.allFinite()) return false;
  for (int a = 0; a < 3; ++a)
    if (p[a] < params_.geofence_min_m[a] || p[a] > params_.geofence_max_m[a]) return false;
  Eigen::Vector3d d = p - center_;
  if (params_.disc) d.z() = 0;
  return d.norm() <= params_.horizon_m + 1e-9;
}

std::function<bool(const Eigen::Vector3d&)> Planner::region_predicate() const {
  const double band = field_.resolution();
  return [this, band](const Eigen::Vector3d& p) {
    return in_region(p) && (!params_.disc || std::abs(p.z() - params_.altitude_m) <= band);
  };
}

bool Planner::state_valid(const Eigen::Vector3d& p) const {
  return in_region(p) && field_.clear(p, required_clearance());
}

bool Planner::edge_samples(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                           const std::function<bool(const Eigen::Vector3d&)>& ok) const {
  // At every multiple of a quarter voxel from a, and at b: a piece of an edge cut at such multiples
  // (densify does) is checked at the edge's own points, so what passed as one edge passes in pieces.
  const double step = field_.resolution() * 0.25;
  const double len = (b - a).norm();
  if (len <= 0) return ok(a);
  const Eigen::Vector3d dir = (b - a) / len;
  for (double s = 0; s < len; s += step)
    if (!ok(a + dir * s)) return false;
  return ok(b);
}

bool Planner::motion_valid(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  return edge_samples(a, b, [this](const Eigen::Vector3d& p) { return state_valid(p); });
}

bool Planner::path_valid(const std::vector<Eigen::Vector3d>& path) const {
  if (path.size() < 2) return false;
  for (std::size_t i = 1; i < path.size(); ++i)
    if (!motion_valid(path[i - 1], path[i])) return false;
  return true;
}

bool Planner::path_clear(const std::vector<Eigen::Vector3d>& path) const {
  auto ok = [this](const Eigen::Vector3d& p) {
    for (int ax = 0; ax < 3; ++ax)
      if (!(p[ax] >= params_.geofence_min_m[ax] && p[ax] <= params_.geofence_max_m[ax])) return false;
    return field_.clear(p, required_clearance());
  };
  for (std::size_t i = 1; i < path.size(); ++i)
    if (!edge_samples(path[i - 1], path[i], ok)) return false;
  return true;
}

bool Planner::clear_of_occupied(const Eigen::Vector3d& p) const {
  // The field's rule, over every occupied voxel (the field covers only its box): the distance to
  // each voxel's cube.
  const double need2 = required_clearance() * required_clearance(), half = 0.5 * field_.resolution();
  for (std::size_t i = 0; i + 2 < occupied_.size(); i += 3) {
    const double dx = std::max(0.0, std::abs(occupied_[i] - p.x()) - half), dy = std::max(0.0, std::abs(occupied_[i + 1] - p.y()) - half),
                 dz = std::max(0.0, std::abs(occupied_[i + 2] - p.z()) - half);
    if (dx * dx + dy * dy + dz * dz < need2) return false;
  }
  return true;
}

bool Planner::approach(const Eigen::Vector3d& start, const Eigen::Vector3d& goal, PlanResult& r) const {
  r.reason = Reason::unreachable;
  // Were all unobserved space free, could the goal be reached? If not, waiting for the map is futile.
  // The target is the observed point from which the way on to the goal, through unobserved space taken
  // as free, is shortest (the straight distance when the goal lies outside the field): the nearest
  // point would stop in front of an obstacle whose far side nobody has seen.
  DistanceField optimistic;
  optimistic.build(occupied_, field_.resolution(), field_lo_, field_hi_);
  const std::vector<std::int32_t> on = optimistic.steps_from(goal, required_clearance(), region_predicate());
  const bool possible = on.empty() ? optimistic.connected(start, goal, required_clearance(), region_predicate())
                                   : optimistic.steps_at(on, start) >= 0;
  if (!possible) {
    r.detail = "no free corridor of " + std::to_string(2 * required_clearance()) +
               " m leads to the goal, even through unobserved space";
    return false;
  }
  const double res = field_.resolution();
  auto cost = [&](const Eigen::Vector3d& p) {
    if (on.empty()) return (p - goal).norm();
    const std::int32_t steps = optimistic.steps_at(on, p);
    return steps < 0 ? 1e9 + (p - goal).norm() : steps * res + 1e-3 * (p - goal).norm();
  };
  Eigen::Vector3d best;
  if (!field_.best_reachable(start, required_clearance(), region_predicate(), cost, best)) {
    r.detail = "the drone is not in free space";
    return false;
  }
  r.reason = Reason::none;
  if (params_.disc) best.z() = params_.altitude_m;
  if (!state_valid(best)) best = start;
  r.target = best;
  r.target_is_goal = false;
  r.toward_unobserved = true;
  return true;
}

bool Planner::choose_target(const Eigen::Vector3d& start, const Eigen::Vector3d& goal, PlanResult& r) const {
  Eigen::Vector3d g = goal;
  if (params_.disc) g.z() = params_.altitude_m;
  Eigen::Vector3d d = g - center_;
  if (params_.disc) d.z() = 0;
  if (d.norm() <= params_.horizon_m) {
    if (!field_.clear(g, required_clearance())) {
      if (has_unknown_ && clear_of_occupied(g)) return approach(start, g, r);
      r.reason = Reason::goal_occupied;
      r.detail = "the goal is within " + std::to_string(required_clearance()) + " m of an obstacle";
      return false;
    }
    r.target = g;
    r.target_is_goal = true;
    return true;
  }
  // Beyond the horizon: the valid point of the horizon region nearest to the goal, searched on rings
  // around the direction to it and pulled inward.
  const Eigen::Vector3d dir = d.normalized();
  double best = 1e18;
  bool found = false;
  for (double shrink : {0.95, 0.85, 0.7, 0.55, 0.4}) {
    for (int k = 0; k <= 12; ++k) {
      for (int sign : {1, -1}) {
        if (k == 0 && sign < 0) continue;
        const double ang = sign * k * (M_PI / 12);  // up to 180 deg around
        const Eigen::Vector3d rot(std::cos(ang) * dir.x() - std::sin(ang) * dir.y(),
                                  std::sin(ang) * dir.x() + std::cos(ang) * dir.y(), dir.z());
        Eigen::Vector3d c = center_ + rot * (params_.horizon_m * shrink);
        if (params_.disc) c.z() = params_.altitude_m;
        if (!state_valid(c)) continue;
        const double cost = (c - g).norm();
        if (cost < best && field_.connected(start, c, required_clearance(), region_predicate())) {
          best = cost;
          r.target = c;
          found = true;
        }
      }
    }
    if (found) break;
  }
  if (!found && has_unknown_) return approach(start, g, r);
  if (!found) {
    r.reason = Reason::unreachable;
    r.detail = "no reachable point of the horizon toward the goal";
    return false;
  }
  r.target_is_goal = false;
  return true;
}

std::vector<Eigen::Vector3d> Planner::densify(const std::vector<Eigen::Vector3d>& path) const {
  std::vector<Eigen::Vector3d> out;
  if (path.empty()) return out;
  out.push_back(path.front());
  // Pieces of at most max_spacing_m, cut at multiples of the edge check's quarter-voxel step.
  const double step = field_.resolution() * 0.25;
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector3d a = path[i - 1], b = path[i];
    const double len = (b - a).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(len / params_.max_spacing_m)));
    const double piece = std::max(step, std::floor(len / n / step) * step);
    const Eigen::Vector3d dir = len > 0 ? Eigen::Vector3d((b - a) / len) : Eigen::Vector3d::Zero();
    for (double s = piece; s < len - 1e-9; s += piece) out.push_back(a + dir * s);
    out.push_back(b);
  }
  return out;
}

PlanResult Planner::plan(const Eigen::Vector3d& start_in, const Eigen::Vector3d& goal) {
  const auto t0 = std::chrono::steady_clock::now();
  PlanResult r;
  bool moved_start = false;
  Eigen::Vector3d drone = start_in;
  auto done = [&](Reason reason, std::string detail) {
    r.reason = reason;
    if (reason == Reason::none && moved_start && !r.path.empty()) {
      r.cost_m += (r.path.front() - drone).norm();
      r.path.insert(r.path.begin(), drone);
    }
    if (!detail.empty()) r.detail = std::move(detail);
    r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  };
  if (!goal.allFinite()) return done(Reason::goal_invalid, "the goal is not finite");
  for (int a = 0; a < 3; ++a)
    if (goal[a] < params_.geofence_min_m[a] || goal[a] > params_.geofence_max_m[a])
      return done(Reason::goal_invalid, "the goal is outside the geofence");
  if (!has_map_) return done(Reason::no_map, "no local map yet");
  Eigen::Vector3d start = start_in;
  if (params_.disc) start.z() = params_.altitude_m;
  // A drone at the edge of observed space (the safety filter lets it come that close) plans from the
  // nearest valid point within 0.3 m when nothing occupied is near; the path starts where it is.
  drone = start;
  if (!state_valid(start) && has_unknown_ && clear_of_occupied(start)) {
    const double res = field_.resolution();
    const int n = static_cast<int>(std::ceil(0.3 / res));
    double best = 0.09 + 1e-9;
    for (int k = params_.disc ? 0 : -n; k <= (params_.disc ? 0 : n); ++k)
      for (int j = -n; j <= n; ++j)
        for (int i = -n; i <= n; ++i) {
          const Eigen::Vector3d q = drone + Eigen::Vector3d(i, j, k) * res;
          const double d = (q - drone).squaredNorm();
          if (d < best && state_valid(q)) {
            best = d;
            start = q;
            moved_start = true;
          }
        }
  }
  if (!state_valid(start))
    return done(Reason::start_occupied, "the drone is within " + std::to_string(required_clearance()) +
                                            " m of an obstacle (clearance " + std::to_string(field_.clearance(start)) + " m)");
  if (!choose_target(start, goal, r)) return done(r.reason, "");
  if (!r.toward_unobserved && has_unknown_ && !field_.connected(start, r.target, required_clearance(), region_predicate())) {
    Eigen::Vector3d g = goal;
    if (params_.disc) g.z() = params_.altitude_m;
    if (!approach(start, g, r)) return done(r.reason, "");
  }
  if (r.toward_unobserved && (r.target - start).norm() < params_.goal_tolerance_m)
    return done(Reason::unreachable, "the way to the goal lies in unobserved space; waiting for the map to grow");
  if ((r.target - start).norm() < params_.goal_tolerance_m) {
    r.path = {start, r.target};
    r.cost_m = (r.target - start).norm();
    return done(Reason::none, "");
  }
  if (motion_valid(start, r.target)) {  // a straight line is the optimum: no sampling needed
    r.path = densify({start, r.target});
    r.cost_m = (r.target - start).norm();
    r.first_solution_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return done(Reason::none, "");
  }
  // connected()'s answer, with the chain of cells it found: RRT*'s guide. Outside the field nothing
  // can be proved, and nothing guides.
  std::vector<Eigen::Vector3d> guide;
  if (Eigen::Vector3d c; field_.cell_centre(start, c) && field_.cell_centre(r.target, c)) {
    guide = field_.chain(start, r.target, required_clearance(), region_predicate(),
                         params_.guide_bias > 0 ? params_.guide_clearance_m : 0.0);
    if (guide.empty())
      return done(Reason::unreachable, "no free corridor of " + std::to_string(2 * required_clearance()) +
                                           " m leads from the drone to the target");
  }

  const int dim = params_.disc ? 2 : 3;
  auto space = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned>(dim));
  ob::RealVectorBounds bounds(static_cast<unsigned>(dim));
  for (int a = 0; a < dim; ++a) {
    bounds.setLow(static_cast<unsigned>(a), std::max(params_.geofence_min_m[a], center_[a] - params_.horizon_m));
    bounds.setHigh(static_cast<unsigned>(a), std::min(params_.geofence_max_m[a], center_[a] + params_.horizon_m));
  }
  space->setBounds(bounds);
  const bool guided = params_.guide_bias > 0 && !guide.empty() && !guide_failed_;
  guide_failed_ = false;
  r.guided = guided;
  if (guided) {
    space->setStateSamplerAllocator([guide, bias = params_.guide_bias, sigma = params_.guide_sigma_m](const ob::StateSpace* sp) {
      return std::make_shared<GuidedSampler>(sp, guide, bias, sigma);
    });
  }
  auto si = std::make_shared<ob::SpaceInformation>(space);
  const double z = params_.altitude_m;
  const bool disc = params_.disc;
  auto to_point = [disc, z](const ob::State* s) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    return Eigen::Vector3d(v[0], v[1], disc ? z : v[2]);
  };
  si->setStateValidityChecker([this, to_point](const ob::State* s) { return state_valid(to_point(s)); });
  // Edges are checked every quarter voxel, by the same check the result is held to (OMPL's own
  // discrete validator samples other points of the segment and let through edges that failed it).
  si->setStateValidityCheckingResolution(field_.resolution() * 0.25 / space->getMaximumExtent());
  si->setMotionValidator(std::make_shared<EdgeValidator>(si, [this, to_point](const ob::State* a, const ob::State* b) {
    return motion_valid(to_point(a), to_point(b));
  }));
  si->setup();
  ob::ScopedState<> s(space), g(space);
  for (int a = 0; a < dim; ++a) {
    s[static_cast<unsigned>(a)] = start[a];
    g[static_cast<unsigned>(a)] = r.target[a];
  }
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(s, g, params_.goal_tolerance_m);
  pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si));
  og::RRTstar planner(si);
  planner.setRange(params_.range_m);
  planner.setProblemDefinition(pdef);
  planner.setup();
  // RRT* reports each better solution as it finds it; the first one's time is recorded.
  std::atomic<double> first{-1};
  pdef->setIntermediateSolutionCallback([&](const ob::Planner*, const std::vector<const ob::State*>&, const ob::Cost) {
    if (first.load() < 0) first.store(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  });
  auto timed = ob::timedPlannerTerminationCondition(params_.time_budget_s);
  ob::PlannerTerminationCondition ptc([&] { return timed() || (params_.stop_at_first_solution && first.load() >= 0); });
  planner.solve(ptc);
  if (!pdef->hasExactSolution()) {
    guide_failed_ = guided;
    r.first_solution_s = first.load();
    std::vector<Eigen::Vector3d> corridor;
    if (params_.corridor_fallback && corridor_path(start, r.target, corridor)) {
      r.path = densify(corridor);
      r.cost_m = 0;
      for (std::size_t i = 1; i < r.path.size(); ++i) r.cost_m += (r.path[i] - r.path[i - 1]).norm();
      if (path_valid(r.path)) {
        r.corridor = true;
        return done(Reason::none, "RRT* found no path within " + std::to_string(params_.time_budget_s) +
                                      " s; the path follows the distance field's corridor");
      }
      r.path.clear();
    }
    return done(Reason::timeout, "no path within the time budget of " + std::to_string(params_.time_budget_s) + " s");
  }
  r.first_solution_s = first.load();
  auto* path = pdef->getSolutionPath()->as<og::PathGeometric>();
  std::vector<Eigen::Vector3d> raw;
  for (std::size_t i = 0; i < path->getStateCount(); ++i) raw.push_back(to_point(path->getState(i)));
  og::PathSimplifier simplifier(si);
  simplifier.shortcutPath(*path);
  simplifier.reduceVertices(*path);
  std::vector<Eigen::Vector3d> simple;
  for (std::size_t i = 0; i < path->getStateCount(); ++i) simple.push_back(to_point(path->getState(i)));
  const std::vector<Eigen::Vector3d>& chosen = path_valid(simple) ? simple : raw;
  r.path = densify(chosen);
  r.cost_m = 0;
  for (std::size_t i = 1; i < r.path.size(); ++i) r.cost_m += (r.path[i] - r.path[i - 1]).norm();
  if (!path_valid(r.path)) return done(Reason::timeout, "the solution failed the dense edge check");
  return done(Reason::none, "");
}

bool Planner::corridor_path(const Eigen::Vector3d& start, const Eigen::Vector3d& target, std::vector<Eigen::Vector3d>& out) const {
  out.clear();
  const double res = field_.resolution();
  Eigen::Vector3d origin;
  if (!field_.cell_centre(start, origin)) return false;
  if (params_.disc) origin.z() = start.z();  // the disc's layer, at the altitude
  // Breadth-first over the cell centres that are valid states (the exact check the path is held
  // to), 26-connected (8 on a disc), from the centres next to the start.
  const int dz = params_.disc ? 0 : 1;
  using Key = std::int64_t;
  auto key = [](int i, int j, int k) { return (static_cast<Key>(i + 4096) << 26) | (static_cast<Key>(j + 4096) << 13) | (k + 4096); };
  auto point = [&](int i, int j, int k) { return Eigen::Vector3d(origin + Eigen::Vector3d(i, j, k) * res); };
  std::unordered_map<Key, Key> parent;  // cell -> the cell it was reached from (itself for a seed)
  std::deque<std::array<int, 3>> queue;
  for (int k = -dz; k <= dz; ++k)
    for (int j = -1; j <= 1; ++j)
      for (int i = -1; i <= 1; ++i) {
        const Eigen::Vector3d q = point(i, j, k);
        if (state_valid(q) && motion_valid(start, q)) {
          parent[key(i, j, k)] = key(i, j, k);
          queue.push_back({i, j, k});
        }
      }
  const int limit = static_cast<int>(std::ceil((params_.horizon_m + 1.0) / res));
  std::optional<std::array<int, 3>> end;
  while (!queue.empty() && !end) {
    const auto c = queue.front();
    queue.pop_front();
    const Eigen::Vector3d p = point(c[0], c[1], c[2]);
    if ((p - target).norm() <= 2 * res && motion_valid(p, target)) {
      end = c;
      break;
    }
    for (int k = -dz; k <= dz; ++k)
      for (int j = -1; j <= 1; ++j)
        for (int i = -1; i <= 1; ++i) {
          const int ni = c[0] + i, nj = c[1] + j, nk = c[2] + k;
          if (std::abs(ni) > limit || std::abs(nj) > limit || std::abs(nk) > limit) continue;
          const Key nkey = key(ni, nj, nk);
          if (parent.count(nkey)) continue;
          const Eigen::Vector3d q = point(ni, nj, nk);
          if (!state_valid(q) || !motion_valid(p, q)) {
            parent[nkey] = -1;  // seen, not valid
            continue;
          }
          parent[nkey] = key(c[0], c[1], c[2]);
          queue.push_back({ni, nj, nk});
        }
  }
  if (!end) return false;
  // The chain back to the start, then shortened: from each kept point, the farthest later point a
  // valid straight edge reaches.
  std::vector<Eigen::Vector3d> chain{target};
  for (Key k = key((*end)[0], (*end)[1], (*end)[2]);;) {
    const int i = static_cast<int>((k >> 26) & 8191) - 4096, j = static_cast<int>((k >> 13) & 8191) - 4096,
              kk = static_cast<int>(k & 8191) - 4096;
    chain.push_back(point(i, j, kk));
    const Key up = parent.at(k);
    if (up == k) break;
    k = up;
  }
  chain.push_back(start);
  std::reverse(chain.begin(), chain.end());
  out.push_back(chain.front());
  std::size_t i = 0;
  while (i + 1 < chain.size()) {
    std::size_t j = chain.size() - 1;
    while (j > i + 1 && !motion_valid(chain[i], chain[j])) --j;
    if (!motion_valid(chain[i], chain[j])) return false;
    out.push_back(chain[j]);
    i = j;
  }
  return true;
}

}  // namespace mri::planning
