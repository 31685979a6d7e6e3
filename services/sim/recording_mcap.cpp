#include "recording_mcap.hpp"

#include <algorithm>
#include <deque>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "dds/topics.hpp"
#include "dds/types.hpp"
#include "mcap/mcap.hpp"
#include "msg/stamp.hpp"

namespace mri::sim {

static_assert(recorded::kGoalSet == mri_msgs::msg::Goal_Constants::ACTION_SET);
static_assert(recorded::kGoalCancel == mri_msgs::msg::Goal_Constants::ACTION_CANCEL);
static_assert(recorded::kPlannerFollowing == mri_msgs::msg::PlannerStatus_Constants::STATE_FOLLOWING);
static_assert(recorded::kPlannerReached == mri_msgs::msg::PlannerStatus_Constants::STATE_REACHED);
static_assert(recorded::kPlannerPaused == mri_msgs::msg::PlannerStatus_Constants::STATE_PAUSED);
static_assert(recorded::kModeFpvi == mri_msgs::msg::InteractionMode_Constants::MODE_FPVI);
static_assert(recorded::kModeApvi == mri_msgs::msg::InteractionMode_Constants::MODE_APVI);
static_assert(recorded::kHoldNone == mri_msgs::msg::AdmittanceState_Constants::HOLD_NONE);

namespace {

Eigen::Vector3d v3(const geometry_msgs::msg::Vector3& x) { return {x.x(), x.y(), x.z()}; }
Eigen::Vector3d v3(const geometry_msgs::msg::Point& x) { return {x.x(), x.y(), x.z()}; }

// The messages of one run, in the order they reached the recorder.
class Builder {
 public:
  Builder(Recording& rec, double pose_rate_hz, RecordingReadStats& stats) : rec_(rec), pose_period_ns_(static_cast<Nanoseconds>(1e9 / pose_rate_hz)), stats_(stats) {}

  double at(Nanoseconds log_ns) const { return (log_ns - rec_.start_ns) * 1e-9; }

  void pose(const nav_msgs::msg::Odometry& m, PoseSeries& series, Nanoseconds& last_ns) {
    const Nanoseconds stamp = msg::to_ns(m.header().stamp());
    if (stamp - last_ns < pose_period_ns_) return;
    last_ns = stamp;
    series.t.push_back((stamp - rec_.start_ns) * 1e-9);
    series.p.push_back(v3(m.pose().pose().position()));
  }
  void odometry(const nav_msgs::msg::Odometry& m, Nanoseconds) { pose(m, rec_.odometry, last_odometry_ns_); }
  void truth(const nav_msgs::msg::Odometry& m, Nanoseconds) { pose(m, rec_.truth, last_truth_ns_); }

  void state(const mri_msgs::msg::AdmittanceState& m, Nanoseconds) {
    StateSeries& s = rec_.state;
    s.t.push_back((msg::to_ns(m.header().stamp()) - rec_.start_ns) * 1e-9);
    s.reference.push_back(v3(m.reference_position()));
    s.commanded.push_back(v3(m.commanded_position()));
    s.commanded_velocity.push_back(v3(m.commanded_velocity()));
    s.user_force.push_back(v3(m.user_force()));
    s.repulsive_force.push_back(v3(m.repulsive_force()));
    s.damping.push_back(v3(m.damping()));
    s.theta.push_back(m.theta_rad());
    s.mode.push_back(m.mode());
    s.hold.push_back(m.hold_reason());
    s.safety.push_back(m.safety());
    s.vehicle_clearance_m.push_back(m.vehicle_clearance_m());
    // The first control step that used a force of a chain: force -> step, then the step's setpoint.
    const Nanoseconds used = msg::to_ns(m.force_stamp()), step = msg::to_ns(m.header().stamp());
    for (auto it = forces_.begin(); used > 0 && it != forces_.end(); ++it) {
      if (it->key_ns != used) continue;
      rec_.pull.force_to_step_s.push_back((step - used) * 1e-9);
      rec_.pull.steps.emplace_back(step, it->value_ns);
      forces_.erase(forces_.begin(), it + 1);
      break;
    }
  }

  // A pulling force that carries an input no force carried before starts a chain.
  void force(const mri_msgs::msg::VirtualForce& m, Nanoseconds) {
    const Nanoseconds input = msg::to_ns(m.input_stamp()), stamp = msg::to_ns(m.header().stamp());
    if (!m.active() || v3(m.force()).norm() == 0 || input <= 0 || input == last_input_ns_) return;
    last_input_ns_ = input;
    rec_.pull.input_to_force_s.push_back((stamp - input) * 1e-9);
    keep(forces_, {stamp, input});
  }

  void path(const nav_msgs::msg::Path& m, Nanoseconds log_ns) {
    RecordedPath p;
    p.t_s = at(log_ns);
    for (const auto& ps : m.poses()) p.points.push_back(v3(ps.pose().position()));
    rec_.paths.push_back(std::move(p));
  }
  void goal(const mri_msgs::msg::Goal& m, Nanoseconds log_ns) { rec_.goals.push_back({at(log_ns), m.goal_id(), m.action(), v3(m.position())}); }
  void status(const mri_msgs::msg::PlannerStatus& m, Nanoseconds log_ns) {
    rec_.statuses.push_back({at(log_ns), m.goal_id(), m.state(), m.reason(), m.detail()});
  }
  void mode(const mri_msgs::msg::InteractionMode& m, Nanoseconds log_ns) { rec_.modes.push_back({at(log_ns), m.mode(), m.damping_function()}); }

  void local_map(const mri_msgs::msg::LocalMap& m, Nanoseconds log_ns) {
    rec_.resolution_m = m.resolution_m();
    const Nanoseconds stamp = msg::to_ns(m.header().stamp());
    // One figure per cloud: a map/local whose newest cloud is the one already counted adds nothing.
    if (stamp > 0 && stamp != last_local_stamp_) rec_.cloud_to_local_s.push_back((log_ns - stamp) * 1e-9);
    last_local_stamp_ = stamp;
  }

  void voxels(const sensor_msgs::msg::PointCloud2& m, Nanoseconds log_ns) {
    int ox = -1, oy = -1, oz = -1, os = -1;
    for (const auto& f : m.fields()) {
      if (f.name() == "x" && f.datatype() == sensor_msgs::msg::PointField_Constants::FLOAT32) ox = static_cast<int>(f.offset());
      if (f.name() == "y" && f.datatype() == sensor_msgs::msg::PointField_Constants::FLOAT32) oy = static_cast<int>(f.offset());
      if (f.name() == "z" && f.datatype() == sensor_msgs::msg::PointField_Constants::FLOAT32) oz = static_cast<int>(f.offset());
      if (f.name() == "source" && f.datatype() == sensor_msgs::msg::PointField_Constants::UINT32) os = static_cast<int>(f.offset());
    }
    const std::size_t n = static_cast<std::size_t>(m.width()) * m.height();
    const int need = std::max({ox, oy, oz, os}) + 4;
    if (ox < 0 || oy < 0 || oz < 0 || os < 0 || static_cast<int>(m.point_step()) < need || m.data().size() < n * m.point_step()) {
      ++stats_.bad_voxels;
      return;
    }
    std::vector<RecordedVoxel> voxels(n);
    const std::uint8_t* d = m.data().data();
    std::size_t occupied = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t* p = d + i * m.point_step();
      std::memcpy(&voxels[i].x, p + ox, 4);
      std::memcpy(&voxels[i].y, p + oy, 4);
      std::memcpy(&voxels[i].z, p + oz, 4);
      std::memcpy(&voxels[i].source, p + os, 4);
      occupied += voxels[i].source != 0;
    }
    rec_.voxels = std::move(voxels);
    rec_.map_t.push_back(at(log_ns));
    rec_.map_occupied.push_back(occupied);
  }

  void event(const mri_msgs::msg::SimEvent& m, Nanoseconds) {
    rec_.events.push_back({(msg::to_ns(m.header().stamp()) - rec_.start_ns) * 1e-9, m.kind(), m.text()});
  }

  void diagnostics(const mri_msgs::msg::ServiceStatus& m, Nanoseconds) {
    ServiceRecord& s = rec_.services[m.service()];
    if (s.pids.empty() || s.pids.back() != m.pid()) s.pids.push_back(m.pid());
    s.state = m.state();
    s.message = m.message();
    // stopping is not a fault
    s.worst_state = std::max(s.worst_state, m.state() == mri_msgs::msg::ServiceStatus_Constants::STATE_STOPPING ? 0 : static_cast<int>(m.state()));
    for (const auto& c : m.counters()) s.counters[c.name()] = c.value();
  }

  void setpoint(const mri_msgs::msg::Setpoint&, Nanoseconds) { ++setpoints_; }
  std::uint64_t setpoints() const { return setpoints_; }

 private:
  Recording& rec_;
  Nanoseconds pose_period_ns_;
  RecordingReadStats& stats_;
  Nanoseconds last_odometry_ns_ = 0, last_truth_ns_ = 0, last_local_stamp_ = 0;
  // (force stamp, input stamp) of the forces no step has used yet, the newest kKept.
  struct Link {
    Nanoseconds key_ns, value_ns;
  };
  static constexpr std::size_t kKept = 400;
  static void keep(std::deque<Link>& links, Link l) {
    links.push_back(l);
    if (links.size() > kKept) links.pop_front();
  }

  std::deque<Link> forces_;
  Nanoseconds last_input_ns_ = 0;
  std::uint64_t setpoints_ = 0;
};

using Handler = std::function<bool(const std::vector<std::uint8_t>&, Nanoseconds)>;

template <class Msg>
Handler decode(Builder& b, void (Builder::*f)(const Msg&, Nanoseconds)) {
  return [&b, f](const std::vector<std::uint8_t>& bytes, Nanoseconds log_ns) {
    Msg m;
    if (!dds::from_cdr(bytes, m)) return false;
    (b.*f)(m, log_ns);
    return true;
  };
}

std::uint64_t number(const std::map<std::string, std::string>& values, const char* key, std::uint64_t fallback) {
  auto it = values.find(key);
  if (it == values.end()) return fallback;
  try {
    return std::stoull(it->second);
  } catch (...) {
    return fallback;
  }
}

}  // namespace

Recording recording_from_mcap(const std::string& path, double pose_rate_hz, RecordingReadStats* out_stats) {
  RecordingReadStats stats;
  Recording rec;
  mcap::Reader reader(path);
  Builder b(rec, pose_rate_hz, stats);
  namespace t = dds::topics;
  // By the topic's name relative to the recorded namespace.
  const std::map<std::string, Handler> handlers{
      {t::robot_odometry.name, decode(b, &Builder::odometry)},
      {t::sim_ground_truth.name, decode(b, &Builder::truth)},
      {t::control_state.name, decode(b, &Builder::state)},
      {t::headset_force.name, decode(b, &Builder::force)},
      {t::planning_path.name, decode(b, &Builder::path)},
      {t::planning_goal.name, decode(b, &Builder::goal)},
      {t::planning_status.name, decode(b, &Builder::status)},
      {t::control_mode.name, decode(b, &Builder::mode)},
      {t::map_local.name, decode(b, &Builder::local_map)},
      {t::map_voxels.name, decode(b, &Builder::voxels)},
      {t::sim_events.name, decode(b, &Builder::event)},
      {t::diagnostics.name, decode(b, &Builder::diagnostics)},
      {t::control_setpoint.name, decode(b, &Builder::setpoint)},
  };
  std::map<std::uint16_t, const Handler*> by_channel;
  std::string ns;
  bool started = false;
  Nanoseconds last_log = 0;
  mcap::Message m;
  while (reader.next(m)) {
    if (!started) {
      // The recorder's metadata comes before its first message: where the run's time starts.
      for (const auto& md : reader.metadata())
        if (md.name == "mri.recording") {
          ns = md.values.count("namespace") ? md.values.at("namespace") : "";
          rec.start_ns = static_cast<Nanoseconds>(number(md.values, "start_ns", m.log_time_ns));
        }
      if (rec.start_ns == 0) rec.start_ns = static_cast<Nanoseconds>(m.log_time_ns);
      started = true;
    }
    auto ch = by_channel.find(m.channel_id);
    if (ch == by_channel.end()) {
      const Handler* h = nullptr;
      auto c = reader.channels().find(m.channel_id);
      if (c != reader.channels().end()) {
        const std::string& topic = c->second.topic;
        if (ns.size() > 1 && topic.rfind(ns + "/", 0) == 0) {
          auto it = handlers.find(topic.substr(ns.size() + 1));
          if (it != handlers.end()) h = &it->second;
        } else {
          // No namespace recorded: the longest topic name it ends with.
          std::size_t best = 0;
          for (const auto& [rel, handler] : handlers)
            if (rel.size() > best && topic.size() > rel.size() && topic.compare(topic.size() - rel.size(), rel.size(), rel) == 0 &&
                topic[topic.size() - rel.size() - 1] == '/') {
              best = rel.size();
              h = &handler;
            }
        }
      }
      ch = by_channel.emplace(m.channel_id, h).first;
    }
    ++stats.messages;
    last_log = std::max(last_log, static_cast<Nanoseconds>(m.log_time_ns));
    if (ch->second && !(*ch->second)(m.data, static_cast<Nanoseconds>(m.log_time_ns))) ++stats.undecodable;
  }
  if (!started && reader.metadata().empty()) throw std::runtime_error(path + " holds no recording (no message and no metadata)");
  rec.end_ns = last_log;
  rec.setpoints_received = b.setpoints();
  for (const auto& md : reader.metadata())
    if (md.name == "mri.recorder") {
      rec.end_ns = static_cast<Nanoseconds>(number(md.values, "end_ns", static_cast<std::uint64_t>(rec.end_ns)));
      rec.setpoints_received = number(md.values, "setpoints_received", rec.setpoints_received);
      rec.setpoints_lost = number(md.values, "setpoints_lost", 0);
    }
  stats.truncated = reader.truncated();
  if (out_stats) *out_stats = stats;
  return rec;
}

std::size_t join_setpoint_trace(Recording& rec, const std::string& path) {
  std::ifstream in(path);
  std::unordered_map<Nanoseconds, Nanoseconds> received;  // the first receipt of each setpoint stamp
  std::size_t bad = 0;
  std::string line;
  while (std::getline(in, line)) {
    long long stamp = 0, at = 0;
    char comma = 0;
    std::istringstream l(line);
    if (!(l >> stamp >> comma >> at) || comma != ',') {
      ++bad;
      continue;
    }
    received.emplace(stamp, at);
  }
  rec.pull.step_to_setpoint_s.clear();
  rec.pull.input_to_setpoint_s.clear();
  for (const auto& [step, input] : rec.pull.steps) {
    auto it = received.find(step);
    if (it == received.end()) continue;  // lost (counted apart) or after the trace ended
    rec.pull.step_to_setpoint_s.push_back((it->second - step) * 1e-9);
    rec.pull.input_to_setpoint_s.push_back((it->second - input) * 1e-9);
  }
  return bad;
}

}  // namespace mri::sim
