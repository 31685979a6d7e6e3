#include "report.hpp"

#include <algorithm>
#include <limits>
#include <cmath>
#include <sstream>
#include <unordered_set>

#include "geometry/segment.hpp"
#include "scenario.hpp"
#include "svg_plot.hpp"
#include "config/vector3.hpp"

namespace mri::sim {

using Json = nlohmann::json;
using Eigen::Vector3d;

namespace {
std::string fmt(double v, int digits = 3) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(digits);
  o << v;
  return o.str();
}

double distance_to_polyline(const Vector3d& q, const std::vector<Vector3d>& pts) {
  if (pts.empty()) return std::numeric_limits<double>::infinity();
  if (pts.size() == 1) return (q - pts[0]).norm();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < pts.size(); ++i) best = std::min(best, (q - geometry::project_onto_segment(q, pts[i - 1], pts[i]).point).norm());
  return best;
}

// The row of a time series at or before t (0 when t is before the first).
std::size_t row_at(const std::vector<double>& t, double at) {
  const auto it = std::upper_bound(t.begin(), t.end(), at);
  return it == t.begin() ? 0 : static_cast<std::size_t>(it - t.begin() - 1);
}

struct KeyHash {
  std::size_t operator()(const Eigen::Vector3i& k) const {
    return (static_cast<std::size_t>(k.x()) * 73856093u) ^ (static_cast<std::size_t>(k.y()) * 19349663u) ^
           (static_cast<std::size_t>(k.z()) * 83492791u);
  }
};
Eigen::Vector3i key_of(const Vector3d& p, double res) {
  return {static_cast<int>(std::floor(p.x() / res)), static_cast<int>(std::floor(p.y() / res)), static_cast<int>(std::floor(p.z() / res))};
}
}  // namespace

ReportSpec load_report_spec(config::Node root) {
  ReportSpec spec;
  root.read("name", spec.name);
  root.read("description", spec.description);
  config::Node w = root.child("world");
  load_world(w, spec.world);
  w.finish();
  config::Node r = root.child("report");
  r.read("clearance_radius_m", spec.clearance_radius_m, 0.0, 10.0);
  r.read("surface_tolerance_m", spec.surface_tolerance_m, 0.0, 1.0);
  r.read("goal_tolerance_m", spec.goal_tolerance_m, 0.01, 5.0);
  for (config::Node g : r.children("regions")) {
    Region region;
    g.read("name", region.name);
    if (region.name.empty()) g.fail("name", "every region needs a name");
    config::read_vector(g, "min_m", region.min);
    config::read_vector(g, "max_m", region.max);
    if (!(region.max.array() > region.min.array()).all()) g.fail("max_m", "must exceed min_m on every axis");
    spec.regions.push_back(region);
  }
  r.finish();
  config::Node p = root.child("pass");
  PassCriteria& c = spec.pass;
  p.read("no_collision", c.no_collision);
  p.read("goal_reached", c.goal_reached);
  p.read("no_restarts", c.no_restarts);
  p.read("planner_resumed", c.planner_resumed);
  auto optional = [&](const char* key, std::optional<double>& out) {
    if (!p.has(key)) return;
    double v = 0;
    p.read(key, v, 0.0, 1e3);
    out = v;
  };
  optional("max_fpvi_rmse_m", c.max_fpvi_rmse_m);
  optional("min_bypass_deviation_m", c.min_bypass_deviation_m);
  optional("min_clearance_m", c.min_clearance_m);
  optional("max_recovery_s", c.max_recovery_s);
  optional("max_hover_drift_m", c.max_hover_drift_m);
  optional("min_map_recovered", c.min_map_recovered);
  optional("max_work_resumed_s", c.max_work_resumed_s);
  optional("max_resume_step_m", c.max_resume_step_m);
  p.read("link_drop_smooth", c.link_drop_smooth);
  optional("max_memory_growth", c.max_memory_growth);
  p.read("memory_warmup_s", c.memory_warmup_s, 0.0, 86400.0);
  p.read("no_control_loss", c.no_control_loss);
  p.read("link_drop_holds", c.link_drop_holds);
  for (config::Node q : p.children("min_recall")) {
    RecallRequirement req;
    req.map = "merged";
    q.read_choice("map", req.map, {"robot", "device", "merged"});
    q.read("region", req.region);
    q.read("at_least", req.at_least, 0.0, 1.0);
    const bool known = std::any_of(spec.regions.begin(), spec.regions.end(), [&](const Region& x) { return x.name == req.region; });
    if (!known) q.fail("region", "'" + req.region + "' is not one of report.regions");
    c.min_recall.push_back(req);
  }
  auto known_region = [&](const std::string& name) {
    return std::any_of(spec.regions.begin(), spec.regions.end(), [&](const Region& x) { return x.name == name; });
  };
  for (config::Node q : p.children("min_fusion_gain")) {
    PassCriteria::FusionGain g;
    q.read("region", g.region);
    q.read("at_least", g.at_least, -1.0, 1.0);
    if (!known_region(g.region)) q.fail("region", "'" + g.region + "' is not one of report.regions");
    c.min_fusion_gain.push_back(g);
  }
  for (config::Node q : p.children("paths_around")) {
    PassCriteria::PathsAround a;
    q.read("name", a.name);
    q.read("at_least_m", a.at_least_m, 0.0, 10.0);
    if (!std::isfinite(spec.world.distance_to(a.name, Eigen::Vector3d::Zero())))
      q.fail("name", "no box or cylinder of the world is named '" + a.name + "'");
    c.paths_around.push_back(a);
  }
  p.finish();
  return spec;
}

Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  p.count = v.size();
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<std::size_t>(std::floor(q * (v.size() - 1) + 0.5)))]; };
  p.p50 = at(0.5);
  p.p95 = at(0.95);
  p.p99 = at(0.99);
  p.max = v.back();
  return p;
}

std::optional<double> rmse(const std::vector<Vector3d>& a, const std::vector<Vector3d>& b, const std::vector<bool>& select) {
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size() && i < b.size() && i < select.size(); ++i) {
    if (!select[i]) continue;
    sum += (a[i] - b[i]).squaredNorm();
    ++n;
  }
  if (n == 0) return std::nullopt;
  return std::sqrt(sum / static_cast<double>(n));
}

std::vector<Vector3d> surface_samples(const World& world, double spacing) {
  std::vector<Vector3d> out;
  auto keep = [&](const Vector3d& p, const Vector3d& normal) {
    // Exposed: just outside the face is free space (not inside a neighbouring obstacle) above the floor.
    const Vector3d outside = p + normal * (0.5 * spacing);
    if (outside.z() <= 0.0) return;
    if (world.distance(outside) <= 0.25 * spacing) return;
    out.push_back(p);
  };
  for (const Box& b : world.boxes()) {
    const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
    const Eigen::Matrix3d rot = (Eigen::Matrix3d() << c, -s, 0, s, c, 0, 0, 0, 1).finished();
    const Vector3d h = 0.5 * b.size;
    for (int axis = 0; axis < 3; ++axis) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const int nu = std::max(1, static_cast<int>(std::ceil(b.size[u] / spacing))), nv = std::max(1, static_cast<int>(std::ceil(b.size[v] / spacing)));
      for (int sign : {-1, 1}) {
        Vector3d normal = Vector3d::Zero();
        normal[axis] = sign;
        for (int i = 0; i < nu; ++i)
          for (int j = 0; j < nv; ++j) {
            Vector3d local;
            local[axis] = sign * h[axis];
            local[u] = -h[u] + (i + 0.5) * b.size[u] / nu;
            local[v] = -h[v] + (j + 0.5) * b.size[v] / nv;
            keep(b.center + rot * local, rot * normal);
          }
      }
    }
  }
  for (const Cylinder& cy : world.cylinders()) {
    const int na = std::max(8, static_cast<int>(std::ceil(2 * M_PI * cy.radius_m / spacing)));
    const int nz = std::max(1, static_cast<int>(std::ceil((cy.z_max_m - cy.z_min_m) / spacing)));
    for (int i = 0; i < na; ++i)
      for (int k = 0; k < nz; ++k) {
        const double a = 2 * M_PI * (i + 0.5) / na;
        const Vector3d n(std::cos(a), std::sin(a), 0);
        keep(Vector3d(cy.center.x(), cy.center.y(), cy.z_min_m + (k + 0.5) * (cy.z_max_m - cy.z_min_m) / nz) + cy.radius_m * n, n);
      }
  }
  return out;
}

MapQuality map_quality(const std::vector<RecordedVoxel>& voxels, std::uint32_t mask, double res, const World& world,
                       const std::vector<Region>& regions, double tolerance) {
  MapQuality q;
  if (tolerance <= 0) tolerance = res;
  std::unordered_set<Eigen::Vector3i, KeyHash> keys;
  std::size_t right = 0;
  for (const auto& v : voxels) {
    if (!(v.source & mask)) continue;
    const Vector3d c(v.x, v.y, v.z);
    ++q.voxels;
    if (world.distance(c) <= tolerance) ++right;
    keys.insert(key_of(c, res));
  }
  q.precision = q.voxels ? static_cast<double>(right) / static_cast<double>(q.voxels) : 0.0;
  const std::vector<Vector3d> truth = surface_samples(world, res);
  for (const Region& r : regions) {
    std::size_t total = 0, seen = 0;
    for (const Vector3d& s : truth) {
      if (!r.contains(s)) continue;
      ++total;
      const Eigen::Vector3i k = key_of(s, res);
      bool hit = false;
      for (int dx = -1; dx <= 1 && !hit; ++dx)
        for (int dy = -1; dy <= 1 && !hit; ++dy)
          for (int dz = -1; dz <= 1 && !hit; ++dz) hit = keys.count(k + Eigen::Vector3i(dx, dy, dz)) > 0;
      seen += hit;
    }
    q.recall.emplace_back(r.name, total ? static_cast<double>(seen) / static_cast<double>(total) : 0.0);
  }
  return q;
}

Metrics compute_metrics(const Recording& rec, const ReportSpec& spec, const std::vector<ProcessStats>& processes) {
  Metrics m;
  m.duration_s = (rec.end_ns - rec.start_ns) * 1e-9;
  // The goal: the last one set, whether the planner reported it reached, and whether the simulator's
  // true pose was at the goal then (the planner judges from odometry, which may be wrong).
  std::optional<RecordedGoal> goal;
  for (const auto& g : rec.goals)
    if (g.action == recorded::kGoalSet) goal = g;
  if (goal) {
    m.goal_placed_t_s = goal->t_s;
    for (const auto& st : rec.statuses)
      if (st.goal_id == goal->id && st.state == recorded::kPlannerReached && st.t_s >= goal->t_s) {
        m.goal_reported_reached = true;
        m.goal_reached_t_s = st.t_s;
        break;
      }
    if (m.goal_reached_t_s) {
      // The true pose nearest in time to the report.
      const auto& t = rec.truth.t;
      const auto it = std::lower_bound(t.begin(), t.end(), *m.goal_reached_t_s);
      std::optional<std::size_t> best;
      if (it != t.end()) best = static_cast<std::size_t>(it - t.begin());
      if (it != t.begin() && (!best || *m.goal_reached_t_s - *(it - 1) < t[*best] - *m.goal_reached_t_s))
        best = static_cast<std::size_t>(it - t.begin() - 1);
      if (best && std::abs(t[*best] - *m.goal_reached_t_s) < 0.5)
        m.goal_true_distance_m = (rec.truth.p[*best] - goal->position).norm();
    }
    m.goal_reached = m.goal_reported_reached && m.goal_true_distance_m && *m.goal_true_distance_m <= spec.goal_tolerance_m;
  }

  const double end_t = m.goal_reached_t_s.value_or(std::numeric_limits<double>::infinity());
  const StateSeries& s = rec.state;
  std::vector<bool> fpvi(s.t.size()), apvi(s.t.size());
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    // The experiment ends when the goal is reached: what the admittance does after it is not counted.
    const bool counted = s.hold[i] == recorded::kHoldNone && s.t[i] <= end_t;
    fpvi[i] = counted && s.mode[i] == recorded::kModeFpvi;
    apvi[i] = counted && s.mode[i] == recorded::kModeApvi;
    m.fpvi_steps += fpvi[i];
    m.apvi_steps += apvi[i];
    if (i > 0 && s.mode[i] != s.mode[i - 1]) m.mode_switch_t_s.push_back(s.t[i]);
  }
  m.rmse_fpvi_m = rmse(s.reference, s.commanded, fpvi);
  m.rmse_apvi_m = rmse(s.reference, s.commanded, apvi);

  // PAUSED while the person bypasses; the planner has resumed when it follows a path again (or has
  // reached the goal). Planning, failed or idle after a pause is not a resumption.
  bool paused = false;
  for (const auto& st : rec.statuses) {
    if (st.state == recorded::kPlannerPaused && !paused) {
      paused = true;
      m.planner_paused_t_s.push_back(st.t_s);
    } else if (paused && (st.state == recorded::kPlannerFollowing || st.state == recorded::kPlannerReached)) {
      paused = false;
      m.planner_resumed_t_s.push_back(st.t_s);
    }
  }

  const PoseSeries& truth = rec.truth.t.empty() ? rec.odometry : rec.truth;
  for (const auto& p : truth.p) {
    const double c = spec.world.distance(p) - spec.clearance_radius_m;
    if (!m.min_clearance_m || c < *m.min_clearance_m) m.min_clearance_m = c;
  }
  if (auto it = rec.services.find("sim"); it != rec.services.end()) {
    m.collisions_known = true;
    if (auto c = it->second.counters.find("collisions"); c != it->second.counters.end()) m.collisions = c->second;
  }

  // Deviation from the planner's path while in APVI.
  const RecordedPath* first_apvi_path = nullptr;
  for (std::size_t i = 0; i < truth.t.size(); ++i) {
    if (s.t.empty()) break;
    const std::size_t row = row_at(s.t, truth.t[i]);
    if (!apvi[row]) continue;
    const RecordedPath* current = nullptr;
    for (const auto& path : rec.paths)
      if (path.t_s <= truth.t[i] && path.points.size() >= 2) current = &path;
    if (!current) continue;
    if (!first_apvi_path) first_apvi_path = current;
    const double d = distance_to_polyline(truth.p[i], current->points);
    const double d0 = distance_to_polyline(truth.p[i], first_apvi_path->points);
    m.max_path_deviation_m = std::max(m.max_path_deviation_m.value_or(0.0), d);
    m.max_first_path_deviation_m = std::max(m.max_first_path_deviation_m.value_or(0.0), d0);
  }

  const double res = rec.resolution_m > 0 ? rec.resolution_m : 0.05;
  m.robot = map_quality(rec.voxels, 1u, res, spec.world, spec.regions, spec.surface_tolerance_m);
  m.device = map_quality(rec.voxels, 2u, res, spec.world, spec.regions, spec.surface_tolerance_m);
  m.merged = map_quality(rec.voxels, 3u, res, spec.world, spec.regions, spec.surface_tolerance_m);
  m.cloud_to_local_s = percentiles(rec.cloud_to_local_s);
  m.force_to_setpoint_s = percentiles(rec.force_to_setpoint_s);

  for (const auto& [name, sv] : rec.services) {
    Metrics::ServiceSummary sum;
    sum.name = name;
    sum.restarts = sv.pids.empty() ? 0 : static_cast<unsigned>(sv.pids.size() - 1);
    for (const auto& [counter, value] : sv.counters)
      if (counter.rfind("rejected.", 0) == 0) sum.rejected += value;
    sum.worst_state = sv.worst_state;
    sum.message = sv.message;
    m.services.push_back(sum);
  }

  // Outages: when each process was down, how far the drone drifted meanwhile, and what mapping
  // came back with.
  for (const ProcessStats& p : processes)
    for (const Outage& o : p.outages) {
      Metrics::Outage out;
      out.process = p.name;
      out.fault = o.fault;
      out.down_s = (o.down_ns - rec.start_ns) * 1e-9;
      if (o.up_ns) out.up_s = (o.up_ns - rec.start_ns) * 1e-9;
      const double end = out.up_s.value_or(m.duration_s);
      std::optional<Eigen::Vector3d> at_down;
      for (std::size_t i = 0; i < truth.t.size(); ++i) {
        if (truth.t[i] < out.down_s || truth.t[i] > end) continue;
        if (!at_down) at_down = truth.p[i];
        out.drift_m = std::max(out.drift_m, (truth.p[i] - *at_down).norm());
      }
      // The first sign that the process works again, after it said it was ready.
      if (out.up_s) {
        const double up = *out.up_s;
        auto first_after = [&](const std::vector<double>& times, auto&& accept) -> std::optional<double> {
          for (std::size_t i = 0; i < times.size(); ++i)
            if (times[i] >= up && accept(i)) return times[i] - up;
          return std::nullopt;
        };
        if (out.process == "admittance") {
          out.work_observable = true;
          out.work_resumed_s = first_after(rec.state.t, [&](std::size_t i) { return rec.state.hold[i] == recorded::kHoldNone; });
        } else if (out.process == "mapping") {
          out.work_observable = true;
          out.work_resumed_s = first_after(rec.map_t, [](std::size_t) { return true; });
        } else if (out.process == "headset_gateway") {
          out.work_observable = true;
          for (const auto& e : rec.events)
            if (e.kind == "link_up" && e.t_s >= out.down_s) {
              out.work_resumed_s = std::max(0.0, e.t_s - up);
              break;
            }
        }
      }
      if (out.process == "mapping" && out.up_s) {
        std::optional<std::size_t> before, after;
        for (std::size_t i = 0; i < rec.map_t.size(); ++i) {
          if (rec.map_t[i] <= out.down_s - spec.map_save_period_s) before = rec.map_occupied[i];
          else if (rec.map_t[i] > *out.up_s && !after) after = rec.map_occupied[i];
        }
        if (before && after && *before > 0) out.map_recovered = static_cast<double>(*after) / static_cast<double>(*before);
      }
      m.outages.push_back(out);
    }
  // Link drops: F_usr and the hold from spec.link_drop_hold_s after the drop (the gateway's marker
  // timeout, the admittance's force timeout and one control step) to the reconnect, and the command's
  // steps after it.
  for (std::size_t i = 0; i < rec.events.size(); ++i) {
    if (rec.events[i].kind != "link_down") continue;
    Metrics::LinkDrop d;
    d.down_s = rec.events[i].t_s;
    for (std::size_t k = i + 1; k < rec.events.size(); ++k)
      if (rec.events[k].kind == "link_up") {
        d.up_s = rec.events[k].t_s;
        break;
      }
    const double end = d.up_s.value_or(m.duration_s);
    const auto& st = rec.state;
    // The hold ends at the first step out of HOLD after the link is back; the return is the second
    // after it.
    double smooth_end = end;
    if (d.up_s) {
      smooth_end = m.duration_s;
      for (std::size_t k = 0; k < st.t.size(); ++k)
        if (st.t[k] > *d.up_s && st.hold[k] == 0) {
          smooth_end = st.t[k] + 1.0;
          break;
        }
    }
    for (std::size_t k = 0; k < st.t.size(); ++k) {
      if (st.t[k] >= d.down_s + spec.link_drop_hold_s && st.t[k] <= end) {
        d.max_user_force_n = std::max(d.max_user_force_n, st.user_force[k].norm());
        d.held = d.held && st.hold[k] != 0;
      }
      if (d.up_s && k > 0 && st.t[k] > *d.up_s && st.t[k] <= *d.up_s + 3.0)
        d.max_resume_step_m = std::max(d.max_resume_step_m, (st.commanded[k] - st.commanded[k - 1]).norm());
      // What the person feels as a jump is a step in the command's velocity: its acceleration from
      // one control step to the next, from the drop until 1 s after the hold ends (steps closer than
      // 2 ms, a repeated sample, are skipped).
      if (!st.commanded_velocity.empty() && k > 0 && st.t[k] >= d.down_s && st.t[k] <= smooth_end) {
        const double dt = st.t[k] - st.t[k - 1];
        if (dt >= 0.002) {
          // A step covers at least one control period, whatever its stamp (taken after the step)
          // says: two stamps closer than that are jitter, not a faster change.
          const double a = (st.commanded_velocity[k] - st.commanded_velocity[k - 1]).norm() / std::max(dt, spec.control_period_s);
          d.max_command_accel_m_s2 = std::max(d.max_command_accel_m_s2.value_or(0.0), a);
        }
      }
    }
    m.link_drops.push_back(d);
  }

  // Memory after warm-up, per process, from the launcher's samples.
  for (const ProcessStats& p : processes) {
    const std::vector<std::pair<double, double>>& s = p.rss_mib;
    // The recorder keeps the whole recording in memory until the run ends: it grows by design and is
    // the instrument, not part of the pipeline.
    if (p.name == "recorder") continue;
    const auto warm = std::find_if(s.begin(), s.end(), [&](const auto& x) { return x.first >= spec.pass.memory_warmup_s; });
    if (warm == s.end() || s.end() - warm < 4) continue;  // too short a run to tell
    Metrics::MemoryGrowth g;
    g.process = p.name;
    g.at_warmup_mib = warm->second;
    g.at_end_mib = (s[s.size() - 1].second + s[s.size() - 2].second + s[s.size() - 3].second) / 3;
    g.growth = g.at_warmup_mib > 0 ? g.at_end_mib / g.at_warmup_mib - 1 : 0;
    m.memory.push_back(g);
  }

  // The pass criteria.
  auto check = [&](const std::string& name, double value, double limit, bool pass, const std::string& text) {
    m.checks.push_back({name, value, limit, pass, text});
  };
  const PassCriteria& c = spec.pass;
  if (c.no_collision) {
    const bool ok = m.collisions_known && m.collisions == 0;
    check("no collision", static_cast<double>(m.collisions), 0, ok,
          m.collisions_known ? std::to_string(m.collisions) + " collisions" : "the simulator never reported");
  }
  if (c.goal_reached) {
    std::string text = !goal ? "no goal placed" : !m.goal_reported_reached ? "placed, not reached" : "";
    if (m.goal_reported_reached)
      text = "the planner said reached at t = " + fmt(*m.goal_reached_t_s, 1) + " s; the true pose was " +
             (m.goal_true_distance_m ? fmt(*m.goal_true_distance_m, 3) + " m from the goal" : "not recorded then") +
             " (tolerance " + fmt(spec.goal_tolerance_m, 2) + " m)";
    check("goal reached", m.goal_reached ? 1 : 0, 1, m.goal_reached, text);
  }
  if (c.max_fpvi_rmse_m)
    check("FPVI RMSE of p_r - p_c", m.rmse_fpvi_m.value_or(-1), *c.max_fpvi_rmse_m, m.rmse_fpvi_m && *m.rmse_fpvi_m <= *c.max_fpvi_rmse_m,
          m.rmse_fpvi_m ? fmt(*m.rmse_fpvi_m, 4) + " m <= " + fmt(*c.max_fpvi_rmse_m, 3) + " m" : "no FPVI steps");
  if (c.min_bypass_deviation_m) {
    const double d = m.max_first_path_deviation_m.value_or(0.0);
    check("the bypass left the path", d, *c.min_bypass_deviation_m, d >= *c.min_bypass_deviation_m,
          fmt(d, 2) + " m from the first APVI path >= " + fmt(*c.min_bypass_deviation_m, 2) + " m");
  }
  if (c.min_clearance_m)
    check("minimum clearance", m.min_clearance_m.value_or(-1), *c.min_clearance_m,
          m.min_clearance_m && *m.min_clearance_m >= *c.min_clearance_m,
          m.min_clearance_m ? fmt(*m.min_clearance_m, 3) + " m >= " + fmt(*c.min_clearance_m, 3) + " m" : "no pose recorded");
  if (c.planner_resumed) {
    const bool ok = !m.planner_resumed_t_s.empty();
    check("the planner paused and resumed", static_cast<double>(m.planner_resumed_t_s.size()), 1, ok,
          ok ? "paused at " + fmt(m.planner_paused_t_s.front(), 1) + " s, resumed at " + fmt(m.planner_resumed_t_s.front(), 1) + " s"
             : m.planner_paused_t_s.empty() ? "never paused" : "paused at " + fmt(m.planner_paused_t_s.front(), 1) + " s, never resumed");
  }
  for (const auto& req : c.min_recall) {
    const MapQuality& q = req.map == "robot" ? m.robot : req.map == "device" ? m.device : m.merged;
    double r = 0;
    for (const auto& [name, value] : q.recall)
      if (name == req.region) r = value;
    check(req.map + " map recall in " + req.region, r, req.at_least, r >= req.at_least, fmt(r * 100, 1) + " % >= " + fmt(req.at_least * 100, 1) + " %");
  }
  auto recall_of = [](const MapQuality& q, const std::string& region) {
    for (const auto& [name, value] : q.recall)
      if (name == region) return value;
    return 0.0;
  };
  for (const auto& g : c.min_fusion_gain) {
    const double merged = recall_of(m.merged, g.region), robot = recall_of(m.robot, g.region), device = recall_of(m.device, g.region);
    const double gain = merged - std::max(robot, device);
    check("fusion adds to the better source in " + g.region, gain, g.at_least, gain >= g.at_least,
          "merged " + fmt(merged * 100, 1) + " % - max(drone " + fmt(robot * 100, 1) + " %, headset " + fmt(device * 100, 1) +
              " %) = " + fmt(gain * 100, 1) + " points >= " + fmt(g.at_least * 100, 1));
  }
  for (const auto& a : c.paths_around) {
    // Every path published for the last goal, sampled every 2 cm, against the named object's true
    // geometry; and the object must be in the way of the straight line from the first path's start.
    std::optional<RecordedGoal> last;
    for (const auto& g : rec.goals)
      if (g.action == recorded::kGoalSet) last = g;
    double nearest = std::numeric_limits<double>::infinity();
    std::size_t paths = 0;
    std::optional<double> straight;
    auto along = [&](const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
      double best = std::numeric_limits<double>::infinity();
      const int n = std::max(1, static_cast<int>(std::ceil((to - from).norm() / 0.02)));
      for (int k = 0; k <= n; ++k) best = std::min(best, spec.world.distance_to(a.name, from + (to - from) * (double(k) / n)));
      return best;
    };
    if (last)
      for (const auto& path : rec.paths) {
        if (path.t_s < last->t_s || path.points.size() < 2) continue;
        if (!straight) straight = along(path.points.front(), last->position);
        ++paths;
        for (std::size_t i = 1; i < path.points.size(); ++i) nearest = std::min(nearest, along(path.points[i - 1], path.points[i]));
      }
    const bool in_the_way = straight && *straight < a.at_least_m;
    const bool ok = paths > 0 && in_the_way && nearest >= a.at_least_m;
    check("the planner went around the " + a.name, paths ? nearest : 0, a.at_least_m, ok,
          paths == 0 ? "no path for the goal"
          : !in_the_way ? "the " + a.name + " is not in the way: the straight line keeps " + fmt(*straight, 2) + " m from it"
                        : std::to_string(paths) + " paths keep " + fmt(nearest, 3) + " m from it >= " + fmt(a.at_least_m, 2) +
                              " m (the straight line: " + fmt(*straight, 2) + " m)");
  }
  if (c.no_restarts) {
    unsigned restarts = 0;
    for (const auto& sv : m.services) restarts += sv.restarts;
    for (const ProcessStats& p : processes) restarts = std::max(restarts, p.restarts);
    check("no service restarted", restarts, 0, restarts == 0, std::to_string(restarts) + " restarts");
  }
  if (c.max_recovery_s) {
    double worst = 0;
    bool ok = !m.outages.empty();
    std::string text;
    for (const auto& o : m.outages) {
      const double took = o.up_s ? *o.up_s - o.down_s : std::numeric_limits<double>::infinity();
      worst = std::max(worst, took);
      ok = ok && o.up_s && took <= *c.max_recovery_s;
      text += (text.empty() ? "" : ", ") + o.process + (o.up_s ? " " + fmt(took, 2) + " s" : " never came back");
    }
    check("every killed process came back", worst, *c.max_recovery_s, ok,
          m.outages.empty() ? "no process went down" : text + " (limit " + fmt(*c.max_recovery_s, 1) + " s)");
  }
  if (c.max_hover_drift_m) {
    double worst = 0;
    bool any = false;
    for (const auto& o : m.outages)
      if (o.process == "admittance") worst = std::max(worst, o.drift_m), any = true;
    check("the drone hovered while admittance was down", worst, *c.max_hover_drift_m, any && worst <= *c.max_hover_drift_m,
          any ? "moved " + fmt(worst, 3) + " m <= " + fmt(*c.max_hover_drift_m, 2) + " m" : "admittance never went down");
  }
  if (c.max_work_resumed_s) {
    double worst = 0;
    bool ok = !m.outages.empty();
    std::string text;
    for (const auto& o : m.outages) {
      if (!o.work_observable) continue;
      const double took = o.work_resumed_s.value_or(std::numeric_limits<double>::infinity());
      worst = std::max(worst, took);
      ok = ok && o.work_resumed_s && took <= *c.max_work_resumed_s;
      text += (text.empty() ? "" : ", ") + o.process + (o.work_resumed_s ? " " + fmt(took, 2) + " s" : " never");
    }
    check("every killed process worked again", worst, *c.max_work_resumed_s, ok,
          m.outages.empty() ? "no process went down"
                            : text + " after it was ready (limit " + fmt(*c.max_work_resumed_s, 1) +
                                  " s; admittance: out of HOLD, mapping: a map, gateway: the headset back)");
  }
  if (c.min_map_recovered) {
    double worst = 1e9;
    bool any = false;
    for (const auto& o : m.outages)
      if (o.process == "mapping") worst = std::min(worst, o.map_recovered.value_or(0.0)), any = true;
    check("mapping came back with its map", any ? worst : 0, *c.min_map_recovered, any && worst >= *c.min_map_recovered,
          any ? fmt(worst * 100, 1) + " % of the voxels it had one save period (" + fmt(spec.map_save_period_s, 1) +
                    " s) before the kill >= " + fmt(*c.min_map_recovered * 100, 0) + " %"
              : "mapping never went down");
  }
  if (c.link_drop_holds) {
    bool ok = !m.link_drops.empty();
    double worst = 0;
    for (const auto& d : m.link_drops) {
      ok = ok && d.up_s && d.held && d.max_user_force_n == 0;
      worst = std::max(worst, d.max_user_force_n);
    }
    check("a dropped headset link zeroes F_usr and holds", worst, 0, ok,
          m.link_drops.empty() ? "the link never dropped"
                               : std::to_string(m.link_drops.size()) + " drops: |F_usr| at most " + fmt(worst, 3) + " N from " + fmt(spec.link_drop_hold_s, 2) + " s after the drop, " +
                                     (ok ? "HOLD throughout, then reconnected" : "not held throughout or never reconnected"));
  }
  if (c.max_resume_step_m) {
    double worst = 0;
    for (const auto& d : m.link_drops) worst = std::max(worst, d.max_resume_step_m);
    check("control resumes without a jump in p_c", worst, *c.max_resume_step_m, !m.link_drops.empty() && worst <= *c.max_resume_step_m,
          "largest p_c step " + fmt(worst * 1000, 1) + " mm <= " + fmt(*c.max_resume_step_m * 1000, 0) + " mm");
  }
  if (c.link_drop_smooth) {
    // The safety layer limits the command's acceleration to the configured value; over a drop the
    // person must feel no more. 10 % for a late step whose stamp is earlier than its own time
    // (a stamp is taken after its step: about 1 ms in 10).
    const double limit = spec.command_max_acceleration_m_s2 * 1.10;
    std::optional<double> worst;
    for (const auto& d : m.link_drops)
      if (d.max_command_accel_m_s2) worst = std::max(worst.value_or(0.0), *d.max_command_accel_m_s2);
    const bool ok = !m.link_drops.empty() && worst && spec.command_max_acceleration_m_s2 > 0 && *worst <= limit;
    check("control holds and resumes without a jump in p_c", worst.value_or(-1), limit, ok,
          m.link_drops.empty() ? "no link drop"
          : !worst             ? "the recording has no commanded velocity"
          : spec.command_max_acceleration_m_s2 <= 0
              ? "the run's admittance.safety.max_acceleration_m_s2 is not known"
              : "largest acceleration of p_c " + fmt(*worst, 2) + " m/s^2 <= " + fmt(limit, 2) +
                    " m/s^2 (admittance.safety.max_acceleration_m_s2 " + fmt(spec.command_max_acceleration_m_s2, 2) + ", +10 %)");
  }
  if (c.max_memory_growth) {
    double worst = -1;
    std::string who;
    for (const auto& g : m.memory)
      if (g.growth > worst) worst = g.growth, who = g.process;
    check("memory stays flat after warm-up", worst, *c.max_memory_growth, !m.memory.empty() && worst <= *c.max_memory_growth,
          m.memory.empty() ? "the run was too short to tell"
                           : "largest growth " + fmt(worst * 100, 1) + " % (" + who + ") <= " + fmt(*c.max_memory_growth * 100, 0) + " %");
  }
  if (c.no_control_loss) {
    // At the recorder, and at the vehicle: the simulated drone's own reader of control/setpoint, as
    // it last reported on diagnostics.
    std::optional<std::uint64_t> at_vehicle_received, at_vehicle_lost;
    if (auto sv = rec.services.find("sim"); sv != rec.services.end()) {
      if (auto r = sv->second.counters.find("control.setpoints_received"); r != sv->second.counters.end()) at_vehicle_received = r->second;
      auto l = sv->second.counters.find("control.setpoints_lost");
      at_vehicle_lost = l == sv->second.counters.end() ? 0 : l->second;
    }
    const bool vehicle_ok = at_vehicle_received && *at_vehicle_received > 0 && *at_vehicle_lost == 0;
    const std::uint64_t lost = rec.setpoints_lost + at_vehicle_lost.value_or(0);
    check("no control sample lost", static_cast<double>(lost), 0, rec.setpoints_received > 0 && rec.setpoints_lost == 0 && vehicle_ok,
          "recorder: " + std::to_string(rec.setpoints_lost) + " of " + std::to_string(rec.setpoints_received + rec.setpoints_lost) +
              " setpoints lost; vehicle: " +
              (at_vehicle_received ? std::to_string(*at_vehicle_lost) + " of " + std::to_string(*at_vehicle_received + *at_vehicle_lost) + " lost"
                                   : std::string("never reported what it received")));
  }
  m.pass = std::all_of(m.checks.begin(), m.checks.end(), [](const Check& k) { return k.pass; });
  return m;
}

namespace {
Json optional_json(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }
Json percentiles_json(const Percentiles& p) {
  return Json{{"count", p.count}, {"p50_s", p.p50}, {"p95_s", p.p95}, {"p99_s", p.p99}, {"max_s", p.max}};
}
Json quality_json(const MapQuality& q) {
  Json r = Json::object();
  for (const auto& [name, value] : q.recall) r[name] = value;
  return Json{{"voxels", q.voxels}, {"precision", q.precision}, {"recall", r}};
}
}  // namespace

Json report_json(const ReportSpec& spec, const Metrics& m, const std::vector<ProcessStats>& processes) {
  Json j;
  j["scenario"] = spec.name;
  j["description"] = spec.description;
  j["pass"] = m.pass;
  j["duration_s"] = m.duration_s;
  j["checks"] = Json::array();
  for (const auto& c : m.checks) j["checks"].push_back({{"name", c.name}, {"value", c.value}, {"limit", c.limit}, {"pass", c.pass}, {"text", c.text}});
  j["rmse_m"] = {{"fpvi", optional_json(m.rmse_fpvi_m)}, {"apvi", optional_json(m.rmse_apvi_m)}, {"fpvi_steps", m.fpvi_steps},
                 {"apvi_steps", m.apvi_steps}, {"paper_fpvi", 0.0373}, {"paper_apvi", 2.0142}};
  j["mode_switch_t_s"] = m.mode_switch_t_s;
  j["goal"] = {{"placed_t_s", optional_json(m.goal_placed_t_s)}, {"reached", m.goal_reached}, {"reached_t_s", optional_json(m.goal_reached_t_s)},
               {"planner_said_reached", m.goal_reported_reached}, {"true_distance_m", optional_json(m.goal_true_distance_m)}};
  j["safety"] = {{"min_clearance_m", optional_json(m.min_clearance_m)}, {"collisions", m.collisions}, {"clearance_radius_m", spec.clearance_radius_m}};
  j["planner"] = {{"paused_t_s", m.planner_paused_t_s}, {"resumed_t_s", m.planner_resumed_t_s}};
  j["outages"] = Json::array();
  for (const auto& o : m.outages)
    j["outages"].push_back({{"process", o.process}, {"down_s", o.down_s}, {"up_s", optional_json(o.up_s)}, {"fault", o.fault},
                            {"drift_m", o.drift_m}, {"map_recovered", optional_json(o.map_recovered)},
                            {"work_resumed_s", optional_json(o.work_resumed_s)}});
  j["memory"] = Json::array();
  for (const auto& g : m.memory)
    j["memory"].push_back({{"process", g.process}, {"at_warmup_mib", g.at_warmup_mib}, {"at_end_mib", g.at_end_mib}, {"growth", g.growth}});
  j["link_drops"] = Json::array();
  for (const auto& d : m.link_drops)
    j["link_drops"].push_back({{"down_s", d.down_s}, {"up_s", optional_json(d.up_s)}, {"max_user_force_n", d.max_user_force_n},
                               {"held", d.held}, {"max_resume_step_m", d.max_resume_step_m},
                               {"max_command_accel_m_s2", d.max_command_accel_m_s2 ? Json(*d.max_command_accel_m_s2) : Json()}});
  j["path_deviation_m"] = {{"max_from_current_path", optional_json(m.max_path_deviation_m)},
                           {"max_from_first_path", optional_json(m.max_first_path_deviation_m)}};
  j["map"] = {{"robot", quality_json(m.robot)}, {"device", quality_json(m.device)}, {"merged", quality_json(m.merged)}};
  j["latency"] = {{"cloud_to_local", percentiles_json(m.cloud_to_local_s)}, {"force_to_setpoint", percentiles_json(m.force_to_setpoint_s)}};
  j["services"] = Json::object();
  for (const auto& s : m.services)
    j["services"][s.name] = {{"restarts", s.restarts}, {"rejected", s.rejected}, {"worst_state", s.worst_state}, {"message", s.message}};
  j["processes"] = to_json(processes);
  return j;
}

namespace {
const char* kColorX = "#1f77b4";
const char* kColorY = "#d62728";

void add_obstacles(SvgPlot& plot, const World& world) {
  bool first = true;
  for (const Box& b : world.boxes()) {
    const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad);
    std::vector<double> xs, ys;
    for (auto [u, v] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
      const double lx = 0.5 * u * b.size.x(), ly = 0.5 * v * b.size.y();
      xs.push_back(b.center.x() + c * lx - s * ly);
      ys.push_back(b.center.y() + s * lx + c * ly);
    }
    plot.polygon(xs, ys, "#bbbbbb", first ? "obstacles" : "");
    first = false;
  }
  for (const Cylinder& cy : world.cylinders()) {
    std::vector<double> xs, ys;
    for (int i = 0; i < 32; ++i) {
      xs.push_back(cy.center.x() + cy.radius_m * std::cos(2 * M_PI * i / 32));
      ys.push_back(cy.center.y() + cy.radius_m * std::sin(2 * M_PI * i / 32));
    }
    plot.polygon(xs, ys, "#bbbbbb", first ? "obstacles" : "");
    first = false;
  }
}

std::vector<double> component(const std::vector<Vector3d>& v, int axis) {
  std::vector<double> out;
  out.reserve(v.size());
  for (const auto& p : v) out.push_back(p[axis]);
  return out;
}

std::string pct(double v) { return fmt(v * 100, 1) + " %"; }
std::string ms(const Percentiles& p) {
  if (!p.count) return "no samples";
  return fmt(p.p50 * 1e3, 1) + " / " + fmt(p.p95 * 1e3, 1) + " / " + fmt(p.p99 * 1e3, 1) + " / " + fmt(p.max * 1e3, 1) + " ms (" +
         std::to_string(p.count) + ")";
}
}  // namespace

ReportFigures report_figures(const Recording& rec, const ReportSpec& spec, const Metrics& m) {
  ReportFigures f;
  const StateSeries& s = rec.state;
  const PoseSeries& truth = rec.truth.t.empty() ? rec.odometry : rec.truth;
  // Fig. 4: forces and positions over time, with the mode switches.
  SvgPlot forces("Virtual force F_v = F_usr + F_rep", "t (s)", "N", 900, 260);
  SvgPlot positions("Reference p_r, command p_c and drone p", "t (s)", "m", 900, 300);
  std::vector<double> fx, fy, rx, ry;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    fx.push_back(s.user_force[i].x() + s.repulsive_force[i].x());
    fy.push_back(s.user_force[i].y() + s.repulsive_force[i].y());
    rx.push_back(s.repulsive_force[i].x());
    ry.push_back(s.repulsive_force[i].y());
  }
  forces.line(s.t, fx, kColorX, "F_v,x");
  forces.line(s.t, fy, kColorY, "F_v,y");
  forces.line(s.t, rx, "#2ca02c", "F_rep,x", true, 1);
  forces.line(s.t, ry, "#9467bd", "F_rep,y", true, 1);
  positions.line(s.t, component(s.reference, 0), kColorX, "p_r,x", true);
  positions.line(s.t, component(s.commanded, 0), kColorX, "p_c,x");
  positions.line(truth.t, component(truth.p, 0), "#7fb8e0", "p_x", false, 3);
  positions.line(s.t, component(s.reference, 1), kColorY, "p_r,y", true);
  positions.line(s.t, component(s.commanded, 1), kColorY, "p_c,y");
  positions.line(truth.t, component(truth.p, 1), "#f0a0a0", "p_y", false, 3);
  for (double t : m.mode_switch_t_s) {
    forces.vertical(t, "#000", "");
    positions.vertical(t, "#000", "");
  }
  if (!m.mode_switch_t_s.empty()) forces.vertical(m.mode_switch_t_s.front(), "#000", "mode switch");
  f.forces = forces.svg();
  f.positions = positions.svg();

  if (m.apvi_steps > 0) {
    SvgPlot damping("Variable damping in APVI", "t (s)", "kg/s | rad x 10", 900, 220);
    std::vector<double> dx, th;
    for (std::size_t i = 0; i < s.t.size(); ++i) {
      dx.push_back(s.damping[i].x());
      th.push_back(s.theta[i] * 10);
    }
    damping.line(s.t, dx, kColorX, "D_x");
    damping.line(s.t, th, "#ff7f0e", "theta x 10");
    f.damping = damping.svg();
  }

  // Fig. 5: the x-y plane with obstacles, the map, the planner's paths and the three trajectories.
  SvgPlot xy("Trajectories in the x-y plane", "x (m)", "y (m)", 900, 560);
  xy.equal_aspect();
  add_obstacles(xy, spec.world);
  // One dot per x-y cell and source, from the slice where the drone flies (0.2 to 2 m).
  std::vector<double> vrx, vry, vdx, vdy;
  std::unordered_set<Eigen::Vector3i, KeyHash> drawn;
  const double cell = rec.resolution_m > 0 ? rec.resolution_m : 0.05;
  for (const auto& v : rec.voxels) {
    if (v.z < 0.2 || v.z > 2.0) continue;
    const bool robot = v.source & 1u;
    const Eigen::Vector3i key(static_cast<int>(std::floor(v.x / cell)), static_cast<int>(std::floor(v.y / cell)), robot ? 1 : 0);
    if (!drawn.insert(key).second) continue;
    (robot ? vrx : vdx).push_back(v.x);
    (robot ? vry : vdy).push_back(v.y);
  }
  xy.dots(vrx, vry, "#2ca02c", "V_robot voxels", 1.0, 0.35);
  xy.dots(vdx, vdy, "#ff7f0e", "V_dev voxels", 1.0, 0.35);
  const RecordedPath* first_path = nullptr;
  for (const auto& p : rec.paths)
    if (p.points.size() >= 2) {
      first_path = &p;
      break;
    }
  if (first_path) xy.line(component(first_path->points, 0), component(first_path->points, 1), "#8c564b", "first RRT* path", false, 1);
  if (!rec.paths.empty() && rec.paths.back().points.size() >= 2 && &rec.paths.back() != first_path)
    xy.line(component(rec.paths.back().points, 0), component(rec.paths.back().points, 1), "#e377c2", "last RRT* path", false, 1);
  xy.line(component(s.reference, 0), component(s.reference, 1), "#555", "Δr (p_r)", true, 1.2);
  xy.line(component(s.commanded, 0), component(s.commanded, 1), "#1f77b4", "Δc (p_c)", false, 1.5);
  xy.line(component(truth.p, 0), component(truth.p, 1), "#d62728", "p (drone)", false, 1.2);
  for (const auto& g : rec.goals)
    if (g.action == recorded::kGoalSet) xy.marker(g.position.x(), g.position.y(), "#d62728", "goal");
  f.xy = xy.svg();
  return f;
}

std::string report_html(const Recording& rec, const ReportSpec& spec, const Metrics& m, const std::vector<ProcessStats>& processes) {
  std::ostringstream h;
  h << "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>mri sim: " << html_escape(spec.name) << "</title>\n"
    << "<style>body{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}table{border-collapse:collapse;margin:1em 0}"
       "td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}.pass{color:#080;font-weight:bold}.fail{color:#b00;font-weight:bold}"
       "figure{margin:1em 0}figcaption{font-size:90%;color:#555}</style></head><body>\n";
  h << "<h1>" << html_escape(spec.name) << " <span class=\"" << (m.pass ? "pass\">PASS" : "fail\">FAIL") << "</span></h1>\n";
  h << "<p>" << html_escape(spec.description) << "</p>\n<p>Run of " << fmt(m.duration_s, 1) << " s.</p>\n";
  h << "<h2>Pass criteria</h2><table><tr><th>check</th><th>result</th><th></th></tr>\n";
  for (const auto& c : m.checks)
    h << "<tr><td>" << html_escape(c.name) << "</td><td>" << html_escape(c.text) << "</td><td class=\"" << (c.pass ? "pass\">pass" : "fail\">fail")
      << "</td></tr>\n";
  h << "</table>\n";

  h << "<h2>Metrics</h2><table><tr><th>metric</th><th>this run</th><th>paper</th></tr>\n";
  auto row = [&](const std::string& k, const std::string& v, const std::string& paper = "") {
    h << "<tr><td>" << html_escape(k) << "</td><td>" << html_escape(v) << "</td><td>" << html_escape(paper) << "</td></tr>\n";
  };
  row("RMSE p_r - p_c, FPVI", m.rmse_fpvi_m ? fmt(*m.rmse_fpvi_m, 4) + " m (" + std::to_string(m.fpvi_steps) + " steps)" : "no FPVI", "0.0373 m");
  row("RMSE p_r - p_c, APVI", m.rmse_apvi_m ? fmt(*m.rmse_apvi_m, 4) + " m (" + std::to_string(m.apvi_steps) + " steps)" : "no APVI", "2.0142 m");
  row("goal", m.goal_reached ? "reached at " + fmt(*m.goal_reached_t_s, 1) + " s (placed at " + fmt(*m.goal_placed_t_s, 1) + " s)"
                             : m.goal_placed_t_s ? "placed at " + fmt(*m.goal_placed_t_s, 1) + " s, not reached" : "none");
  row("minimum clearance (true pose, body radius " + fmt(spec.clearance_radius_m, 2) + " m)", m.min_clearance_m ? fmt(*m.min_clearance_m, 3) + " m" : "-");
  row("collisions", std::to_string(m.collisions));
  row("largest deviation from the first APVI path", m.max_first_path_deviation_m ? fmt(*m.max_first_path_deviation_m, 2) + " m" : "-");
  {
    std::string pr;
    for (std::size_t i = 0; i < m.planner_paused_t_s.size(); ++i)
      pr += (pr.empty() ? "" : "; ") + std::string("paused at ") + fmt(m.planner_paused_t_s[i], 1) + " s" +
            (i < m.planner_resumed_t_s.size() ? ", resumed at " + fmt(m.planner_resumed_t_s[i], 1) + " s" : "");
    row("planner during the bypass", pr.empty() ? "never paused" : pr);
    if (!m.link_drops.empty()) {
      std::string ld;
      for (const auto& d : m.link_drops)
        ld += (ld.empty() ? "" : "; ") + std::string("at ") + fmt(d.down_s, 1) + " s: largest p_c acceleration " +
              (d.max_command_accel_m_s2 ? fmt(*d.max_command_accel_m_s2, 2) + " m/s^2" : std::string("not recorded")) +
              ", largest p_c step " + fmt(d.max_resume_step_m * 1000, 1) + " mm";
      row("headset link drops", ld);
    }
  }
  row("largest deviation from the path in effect", m.max_path_deviation_m ? fmt(*m.max_path_deviation_m, 2) + " m" : "-");
  for (const auto& [label, q] : {std::pair<std::string, const MapQuality*>{"V_robot", &m.robot}, {"V_dev", &m.device}, {"merged", &m.merged}}) {
    std::string recall;
    for (const auto& [name, value] : q->recall) recall += (recall.empty() ? "" : ", ") + name + " " + pct(value);
    row("map " + label, std::to_string(q->voxels) + " voxels, precision " + pct(q->precision) + (recall.empty() ? "" : ", recall " + recall));
  }
  row("cloud stamp -> map/local (p50 / p95 / p99 / max)", ms(m.cloud_to_local_s));
  row("user force -> control step (p50 / p95 / p99 / max)", ms(m.force_to_setpoint_s));
  h << "</table>\n";

  const ReportFigures f = report_figures(rec, spec, m);
  h << "<h2>Interaction over time (Fig. 4)</h2><figure>" << f.forces << f.positions
    << "<figcaption>Dashed black lines: mode switches (FPVI / APVI). Dashed coloured lines: the reference.</figcaption></figure>\n";
  if (!f.damping.empty()) h << "<figure>" << f.damping << "</figure>\n";
  h << "<h2>Trajectories and map (Fig. 5)</h2><figure>" << f.xy
    << "<figcaption>Grey: the true obstacles. Dots: occupied voxels between 0.2 and 2 m, green seen by the drone, orange by the "
       "headset only.</figcaption></figure>\n";

  h << "<h2>Services</h2><table><tr><th>service</th><th>restarts</th><th>rejected inputs</th><th>worst state</th><th>last message</th></tr>\n";
  for (const auto& sv : m.services)
    h << "<tr><td>" << html_escape(sv.name) << "</td><td>" << sv.restarts << "</td><td>" << sv.rejected << "</td><td>" << sv.worst_state
      << "</td><td>" << html_escape(sv.message) << "</td></tr>\n";
  h << "</table>\n";
  if (!processes.empty()) {
    h << "<h2>Processes</h2><table><tr><th>process</th><th>CPU (mean of one core)</th><th>CPU time</th><th>peak memory</th><th>restarts</th></tr>\n";
    for (const ProcessStats& p : processes)
      h << "<tr><td>" << html_escape(p.name) << "</td><td>" << fmt(p.cpu_percent(), 1) << " %</td><td>" << fmt(p.cpu_s, 1) << " s</td><td>"
        << fmt(p.max_rss_mib, 1) << " MiB</td><td>" << p.restarts << "</td></tr>\n";
    h << "</table>\n";
  }
  h << "</body></html>\n";
  return h.str();
}

}  // namespace mri::sim
