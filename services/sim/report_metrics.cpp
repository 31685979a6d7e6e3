// The report's metrics: what a run did, measured from its recording against the true world.
#include "report_util.hpp"

namespace mri::sim {

using Json = nlohmann::json;
using Eigen::Vector3d;
using namespace report_detail;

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

ResponseDelays response_delays(const std::vector<double>& ct, const std::vector<Vector3d>& c, const std::vector<double>& tt,
                               const std::vector<Vector3d>& p, const ResponseParams& P) {
  ResponseDelays out;
  const std::size_t nc = std::min(ct.size(), c.size()), np = std::min(tt.size(), p.size());
  if (nc < 2 || np < 2 || !(P.window_s > 0) || !(P.step_s > 0) || !(P.resolution_s > 0)) return out;
  // The command at time t, linear between its samples; nothing before its first.
  auto command_at = [&](double t, Vector3d& at) {
    if (t < ct[0] || t > ct[nc - 1]) return false;
    const std::size_t i = static_cast<std::size_t>(std::upper_bound(ct.begin(), ct.begin() + static_cast<std::ptrdiff_t>(nc), t) - ct.begin());
    if (i >= nc) {
      at = c[nc - 1];
      return true;
    }
    const double span = ct[i] - ct[i - 1];
    const double u = span > 0 ? (t - ct[i - 1]) / span : 0.0;
    at = c[i - 1] + u * (c[i] - c[i - 1]);
    return true;
  };
  const int delays = static_cast<int>(std::floor(P.max_delay_s / P.resolution_s + 1e-9)) + 1;
  for (double w0 = std::max(ct[0] + P.max_delay_s, tt[0]); w0 + P.window_s <= std::min(ct[nc - 1], tt[np - 1]); w0 += P.step_s) {
    const double w1 = w0 + P.window_s;
    const auto first = std::lower_bound(tt.begin(), tt.begin() + static_cast<std::ptrdiff_t>(np), w0) - tt.begin();
    const auto last = std::upper_bound(tt.begin(), tt.begin() + static_cast<std::ptrdiff_t>(np), w1) - tt.begin();
    if (last - first < 10) continue;
    // Did the command move enough to tell a delay?
    Vector3d c0, c1, ci;
    if (!command_at(w0 - P.max_delay_s, c0)) continue;
    double moved = 0;
    for (double t = w0 - P.max_delay_s; t <= w1; t += P.resolution_s)
      if (command_at(t, c1)) moved = std::max(moved, (c1 - c0).norm());
    if (moved < P.min_motion_m) continue;
    double best = std::numeric_limits<double>::infinity(), best_d = 0;
    for (int k = 0; k < delays; ++k) {
      const double d = k * P.resolution_s;
      double sum = 0;
      for (auto i = first; i < last; ++i) {
        if (!command_at(tt[static_cast<std::size_t>(i)] - d, ci)) {
          sum = std::numeric_limits<double>::infinity();
          break;
        }
        sum += (p[static_cast<std::size_t>(i)] - ci).squaredNorm();
      }
      if (sum < best) best = sum, best_d = d;
    }
    if (std::sqrt(best / static_cast<double>(last - first)) > P.max_rms_m) {
      ++out.not_following;
      continue;
    }
    out.delay_s.push_back(best_d);
    out.window_s.push_back(w0);
  }
  return out;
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
  m.input_to_force_s = percentiles(rec.pull.input_to_force_s);
  m.force_to_step_s = percentiles(rec.pull.force_to_step_s);
  m.step_to_setpoint_s = percentiles(rec.pull.step_to_setpoint_s);
  m.input_to_setpoint_s = percentiles(rec.pull.input_to_setpoint_s);
  if (!rec.truth.t.empty()) {
    m.vehicle_response = response_delays(s.t, s.commanded, rec.truth.t, rec.truth.p);
    m.vehicle_delay_s = percentiles(m.vehicle_response.delay_s);
  }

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
    // Every process, the recorder too: it writes as it goes, through a bounded queue.
    const auto warm = std::find_if(s.begin(), s.end(), [&](const auto& x) { return x.first >= spec.pass.memory_warmup_s; });
    if (warm == s.end() || s.end() - warm < 4) continue;  // too short a run to tell
    Metrics::MemoryGrowth g;
    g.process = p.name;
    g.at_warmup_mib = warm->second;
    g.at_end_mib = (s[s.size() - 1].second + s[s.size() - 2].second + s[s.size() - 3].second) / 3;
    g.growth = g.at_warmup_mib > 0 ? g.at_end_mib / g.at_warmup_mib - 1 : 0;
    m.memory.push_back(g);
  }

  m.checks = evaluate_checks(rec, spec, m, processes);
  m.pass = std::all_of(m.checks.begin(), m.checks.end(), [](const Check& k) { return k.pass; });
  return m;
}

}  // namespace mri::sim
