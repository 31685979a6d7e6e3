// The report's pass checks: each criterion of the scenario against the metrics, with its value, limit
// and a sentence saying why it passed or failed.
#include "report_util.hpp"

namespace mri::sim {

using Json = nlohmann::json;
using Eigen::Vector3d;
using namespace report_detail;

std::vector<Check> evaluate_checks(const Recording& rec, const ReportSpec& spec, const Metrics& m, const std::vector<ProcessStats>& processes) {
  std::vector<Check> checks;
  auto check = [&](const std::string& name, double value, double limit, bool pass, const std::string& text) {
    checks.push_back({name, value, limit, pass, text});
  };
  const PassCriteria& c = spec.pass;
  if (c.no_collision) {
    const bool ok = m.collisions_known && m.collisions == 0;
    check("no collision", static_cast<double>(m.collisions), 0, ok,
          m.collisions_known ? std::to_string(m.collisions) + " collisions" : "the simulator never reported");
  }
  if (c.goal_reached) {
    std::string text = !m.goal_placed_t_s ? "no goal placed" : !m.goal_reported_reached ? "placed, not reached" : "";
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
  // Judged when the run moved enough to tell (5 windows); a run that hovers has nothing to show.
  if (c.vehicle_within_lag && m.vehicle_delay_s.count >= 5) {
    const Percentiles& d = m.vehicle_delay_s;
    const std::size_t windows = d.count + m.vehicle_response.not_following;
    const bool lag_known = spec.vehicle_lag_s > 0;
    check("the vehicle followed within the safety filter's lag", d.p95, spec.vehicle_lag_s, lag_known && d.p95 <= spec.vehicle_lag_s,
          !lag_known ? "admittance.safety.vehicle_lag_s unknown"
                     : "delay behind the command p95 " + fmt(d.p95, 2) + " s (max " + fmt(d.max, 2) + " s) <= vehicle_lag_s " +
                           fmt(spec.vehicle_lag_s, 2) + " s, over " + std::to_string(d.count) + " of " + std::to_string(windows) +
                           " windows (in the others no delay lined the two up within 0.1 m)");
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
  return checks;
}

}  // namespace mri::sim
