#include "recording.hpp"

#include <stdexcept>

namespace mri::sim {

using Json = nlohmann::json;

namespace {
Json vectors(const std::vector<Eigen::Vector3d>& v) {
  Json a = Json::array();
  for (const auto& p : v) a.push_back({p.x(), p.y(), p.z()});
  return a;
}
std::vector<Eigen::Vector3d> vectors_from(const Json& a, const char* what) {
  if (!a.is_array()) throw std::runtime_error(std::string(what) + " is not a list");
  std::vector<Eigen::Vector3d> out;
  out.reserve(a.size());
  for (const auto& p : a) {
    if (!p.is_array() || p.size() != 3) throw std::runtime_error(std::string(what) + ": every entry must be [x, y, z]");
    out.emplace_back(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
  }
  return out;
}
Json pose_series(const PoseSeries& s) { return Json{{"t", s.t}, {"p", vectors(s.p)}}; }
PoseSeries pose_series_from(const Json& j, const char* what) {
  PoseSeries s;
  s.t = j.at("t").get<std::vector<double>>();
  s.p = vectors_from(j.at("p"), what);
  if (s.t.size() != s.p.size()) throw std::runtime_error(std::string(what) + ": t and p differ in length");
  return s;
}
}  // namespace

Json to_json(const Recording& r) {
  Json j;
  j["format"] = "mri-recording-1";
  j["start_ns"] = r.start_ns;
  j["end_ns"] = r.end_ns;
  j["odometry"] = pose_series(r.odometry);
  j["truth"] = pose_series(r.truth);
  const StateSeries& s = r.state;
  j["state"] = {{"t", s.t},
                {"reference", vectors(s.reference)},
                {"commanded", vectors(s.commanded)},
                {"commanded_velocity", vectors(s.commanded_velocity)},
                {"user_force", vectors(s.user_force)},
                {"repulsive_force", vectors(s.repulsive_force)},
                {"damping", vectors(s.damping)},
                {"theta", s.theta},
                {"mode", s.mode},
                {"hold", s.hold},
                {"safety", s.safety},
                {"vehicle_clearance_m", s.vehicle_clearance_m}};
  j["paths"] = Json::array();
  for (const auto& p : r.paths) j["paths"].push_back({{"t", p.t_s}, {"points", vectors(p.points)}});
  j["goals"] = Json::array();
  for (const auto& g : r.goals)
    j["goals"].push_back({{"t", g.t_s}, {"id", g.id}, {"action", g.action}, {"position", {g.position.x(), g.position.y(), g.position.z()}}});
  j["statuses"] = Json::array();
  for (const auto& st : r.statuses)
    j["statuses"].push_back({{"t", st.t_s}, {"goal_id", st.goal_id}, {"state", st.state}, {"reason", st.reason}, {"detail", st.detail}});
  j["events"] = Json::array();
  for (const auto& e : r.events) j["events"].push_back({{"t", e.t_s}, {"kind", e.kind}, {"text", e.text}});
  j["map_sizes"] = {{"t", r.map_t}, {"occupied", r.map_occupied}};
  j["control"] = {{"setpoints_received", r.setpoints_received}, {"setpoints_lost", r.setpoints_lost}};
  j["modes"] = Json::array();
  for (const auto& m : r.modes) j["modes"].push_back({{"t", m.t_s}, {"mode", m.mode}, {"damping_function", m.damping_function}});
  Json vx = Json::array(), vy = Json::array(), vz = Json::array(), vs = Json::array();
  for (const auto& v : r.voxels) {
    vx.push_back(v.x);
    vy.push_back(v.y);
    vz.push_back(v.z);
    vs.push_back(v.source);
  }
  j["voxels"] = {{"resolution_m", r.resolution_m}, {"x", vx}, {"y", vy}, {"z", vz}, {"source", vs}};
  j["latency"] = {{"cloud_to_local_s", r.cloud_to_local_s}, {"force_to_setpoint_s", r.force_to_setpoint_s}};
  j["services"] = Json::object();
  for (const auto& [name, sv] : r.services)
    j["services"][name] = {{"pids", sv.pids}, {"state", sv.state}, {"worst_state", sv.worst_state}, {"message", sv.message}, {"counters", sv.counters}};
  return j;
}

Recording recording_from_json(const Json& j) {
  try {
    if (j.value("format", "") != "mri-recording-1") throw std::runtime_error("not an mri recording (format)");
    Recording r;
    r.start_ns = j.at("start_ns").get<Nanoseconds>();
    r.end_ns = j.at("end_ns").get<Nanoseconds>();
    r.odometry = pose_series_from(j.at("odometry"), "odometry");
    r.truth = pose_series_from(j.at("truth"), "truth");
    const Json& s = j.at("state");
    StateSeries& st = r.state;
    st.t = s.at("t").get<std::vector<double>>();
    st.reference = vectors_from(s.at("reference"), "state.reference");
    st.commanded = vectors_from(s.at("commanded"), "state.commanded");
    if (s.contains("commanded_velocity")) st.commanded_velocity = vectors_from(s.at("commanded_velocity"), "state.commanded_velocity");
    st.user_force = vectors_from(s.at("user_force"), "state.user_force");
    st.repulsive_force = vectors_from(s.at("repulsive_force"), "state.repulsive_force");
    st.damping = vectors_from(s.at("damping"), "state.damping");
    st.theta = s.at("theta").get<std::vector<double>>();
    st.mode = s.at("mode").get<std::vector<int>>();
    st.hold = s.at("hold").get<std::vector<int>>();
    if (s.contains("safety")) st.safety = s.at("safety").get<std::vector<int>>();
    if (s.contains("vehicle_clearance_m")) st.vehicle_clearance_m = s.at("vehicle_clearance_m").get<std::vector<double>>();
    const std::size_t n = st.t.size();
    for (std::size_t len : {st.reference.size(), st.commanded.size(), st.user_force.size(), st.repulsive_force.size(),
                            st.damping.size(), st.theta.size(), st.mode.size(), st.hold.size()})
      if (len != n) throw std::runtime_error("state: the columns differ in length");
    if ((!st.safety.empty() && st.safety.size() != n) || (!st.vehicle_clearance_m.empty() && st.vehicle_clearance_m.size() != n))
      throw std::runtime_error("state: the columns differ in length");
    if (!st.commanded_velocity.empty() && st.commanded_velocity.size() != n)
      throw std::runtime_error("state: the columns differ in length");
    for (const auto& p : j.at("paths")) r.paths.push_back({p.at("t").get<double>(), vectors_from(p.at("points"), "paths.points")});
    for (const auto& g : j.at("goals")) {
      const auto pos = g.at("position").get<std::vector<double>>();
      if (pos.size() != 3) throw std::runtime_error("goals.position must be [x, y, z]");
      r.goals.push_back({g.at("t").get<double>(), g.at("id").get<std::uint32_t>(), g.at("action").get<int>(), {pos[0], pos[1], pos[2]}});
    }
    for (const auto& x : j.at("statuses"))
      r.statuses.push_back({x.at("t").get<double>(), x.at("goal_id").get<std::uint32_t>(), x.at("state").get<int>(),
                            x.at("reason").get<int>(), x.at("detail").get<std::string>()});
    for (const auto& m : j.at("modes")) r.modes.push_back({m.at("t").get<double>(), m.at("mode").get<int>(), m.at("damping_function").get<int>()});
    if (j.contains("events"))  // recordings from before events and map sizes were recorded have neither
      for (const auto& e : j.at("events")) r.events.push_back({e.at("t").get<double>(), e.at("kind").get<std::string>(), e.at("text").get<std::string>()});
    if (j.contains("map_sizes")) {
      r.map_t = j.at("map_sizes").at("t").get<std::vector<double>>();
      r.map_occupied = j.at("map_sizes").at("occupied").get<std::vector<std::size_t>>();
      if (r.map_t.size() != r.map_occupied.size()) throw std::runtime_error("map_sizes: the columns differ in length");
    }
    if (j.contains("control")) {
      r.setpoints_received = j.at("control").at("setpoints_received").get<std::uint64_t>();
      r.setpoints_lost = j.at("control").at("setpoints_lost").get<std::uint64_t>();
    }
    const Json& v = j.at("voxels");
    r.resolution_m = v.at("resolution_m").get<double>();
    const auto x = v.at("x").get<std::vector<float>>(), y = v.at("y").get<std::vector<float>>(), z = v.at("z").get<std::vector<float>>();
    const auto src = v.at("source").get<std::vector<std::uint32_t>>();
    if (y.size() != x.size() || z.size() != x.size() || src.size() != x.size()) throw std::runtime_error("voxels: the columns differ in length");
    for (std::size_t i = 0; i < x.size(); ++i) r.voxels.push_back({x[i], y[i], z[i], src[i]});
    r.cloud_to_local_s = j.at("latency").at("cloud_to_local_s").get<std::vector<double>>();
    r.force_to_setpoint_s = j.at("latency").at("force_to_setpoint_s").get<std::vector<double>>();
    for (const auto& [name, sv] : j.at("services").items()) {
      ServiceRecord rec;
      rec.pids = sv.at("pids").get<std::vector<std::uint32_t>>();
      rec.state = sv.at("state").get<int>();
      rec.worst_state = sv.at("worst_state").get<int>();
      rec.message = sv.at("message").get<std::string>();
      rec.counters = sv.at("counters").get<std::map<std::string, std::uint64_t>>();
      r.services[name] = rec;
    }
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("malformed recording: ") + e.what());
  }
}

}  // namespace mri::sim
