// The report's spec: a scenario's world, thresholds and pass criteria, read from its YAML.
#include "report_util.hpp"

namespace mri::sim {

using Json = nlohmann::json;
using Eigen::Vector3d;
using namespace report_detail;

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
  r.read("pose_rate_hz", spec.pose_rate_hz, 1.0, 1000.0);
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
  p.read("vehicle_within_lag", c.vehicle_within_lag);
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

}  // namespace mri::sim
