// The report rendered: report.json, the figures (SVG) and report.html.
#include <algorithm>

#include "report_util.hpp"

namespace mri::sim {

using Json = nlohmann::json;
using Eigen::Vector3d;
using namespace report_detail;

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
  j["latency"] = {{"cloud_to_local", percentiles_json(m.cloud_to_local_s)},
                  {"input_to_force", percentiles_json(m.input_to_force_s)},
                  {"force_to_step", percentiles_json(m.force_to_step_s)},
                  {"step_to_setpoint", percentiles_json(m.step_to_setpoint_s)},
                  {"input_to_setpoint", percentiles_json(m.input_to_setpoint_s)},
                  {"vehicle_response", percentiles_json(m.vehicle_delay_s)},
                  {"vehicle_not_following_windows", m.vehicle_response.not_following}};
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

  // The pull's chain: the share of inputs whose hop took at most t, one line per hop.
  if (!rec.pull.input_to_setpoint_s.empty()) {
    SvgPlot chain("Headset input to setpoint: each hop's distribution", "latency (ms)", "share of inputs", 900, 260);
    auto cdf = [&](std::vector<double> v, const std::string& color, const std::string& label) {
      std::sort(v.begin(), v.end());
      std::vector<double> x, y;
      for (std::size_t i = 0; i < v.size(); ++i) {
        x.push_back(v[i] * 1e3);
        y.push_back(static_cast<double>(i + 1) / static_cast<double>(v.size()));
      }
      chain.line(x, y, color, label);
    };
    cdf(rec.pull.input_to_force_s, "#1f77b4", "input -> force (gateway)");
    cdf(rec.pull.force_to_step_s, "#ff7f0e", "force -> control step");
    cdf(rec.pull.step_to_setpoint_s, "#2ca02c", "step -> setpoint at the vehicle");
    cdf(rec.pull.input_to_setpoint_s, "#000000", "input -> setpoint (end to end)");
    chain.y_range(0, 1);
    f.pull_chain = chain.svg();
  }
  // The vehicle's delay behind its command, beside the lag the safety filter assumes.
  {
    std::vector<double> d = m.vehicle_response.delay_s;
    if (!d.empty()) {
      std::sort(d.begin(), d.end());
      SvgPlot response("The vehicle's delay behind its command, per 2 s window", "delay (ms)", "share of windows", 900, 240);
      std::vector<double> x, y;
      for (std::size_t i = 0; i < d.size(); ++i) {
        x.push_back(d[i] * 1e3);
        y.push_back(static_cast<double>(i + 1) / static_cast<double>(d.size()));
      }
      response.line(x, y, "#1f77b4", "true pose behind the command");
      if (spec.vehicle_lag_s > 0)
        response.line({spec.vehicle_lag_s * 1e3, spec.vehicle_lag_s * 1e3}, {0, 1}, "#d62728", "the safety filter's vehicle_lag_s", true, 1.2);
      response.y_range(0, 1);
      f.vehicle_response = response.svg();
    }
  }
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
  row("headset input -> force, gateway (p50 / p95 / p99 / max)", ms(m.input_to_force_s));
  row("force -> control step that used it (p50 / p95 / p99 / max)", ms(m.force_to_step_s));
  row("control step -> setpoint at the vehicle (p50 / p95 / p99 / max)", ms(m.step_to_setpoint_s));
  row("headset input -> setpoint at the vehicle (p50 / p95 / p99 / max)", ms(m.input_to_setpoint_s));
  row("the vehicle's delay behind its command, per 2 s window (p50 / p95 / p99 / max)",
      ms(m.vehicle_delay_s) + " (" + std::to_string(m.vehicle_delay_s.count) + " windows; " + std::to_string(m.vehicle_response.not_following) +
          " that no delay described)");
  h << "</table>\n";

  const ReportFigures f = report_figures(rec, spec, m);
  h << "<h2>Interaction over time (Fig. 4)</h2><figure>" << f.forces << f.positions
    << "<figcaption>Dashed black lines: mode switches (FPVI / APVI). Dashed coloured lines: the reference.</figcaption></figure>\n";
  if (!f.damping.empty()) h << "<figure>" << f.damping << "</figure>\n";
  if (!f.vehicle_response.empty())
    h << "<h2>How the vehicle follows its command</h2><figure>" << f.vehicle_response
      << "<figcaption>In each 2 s window in which the command moved at least 0.2 m, the delay that best lines the true "
         "position up with the commanded one; the safety filter's stopping curves assume the vehicle follows within "
         "admittance.safety.vehicle_lag_s.</figcaption></figure>\n";
  if (!f.pull_chain.empty())
    h << "<h2>From the person's pull to the vehicle</h2><figure>" << f.pull_chain
      << "<figcaption>Each headset input (marker or pinch) that a pulling force carried: its arrival at the gateway, the force, "
         "the first control step that used the force, and that step's setpoint reaching the simulated vehicle's process.</figcaption></figure>\n";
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
