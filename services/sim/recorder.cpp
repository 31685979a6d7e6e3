// The recorder: listens to the pipeline over DDS for the length of a run and, when stopped, writes
// what it heard to one JSON file (services/sim/recording.hpp is its format): the true and the
// estimated drone pose, the admittance state (p_r, p_c, F_usr, F_rep, D, theta, mode), paths, goals,
// planner status, mode changes, the last map, every service's status and counters, and two
// latencies measured on arrival: a cloud's capture to the map/local that holds it, and a user force
// to the control step that used it.
#include <deque>
#include <fstream>
#include <mutex>

#include "dds/reader.hpp"
#include "log/log.hpp"
#include "msg/stamp.hpp"
#include "recording.hpp"
#include "service/runner.hpp"
#include "sim_wire.hpp"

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

namespace topics = dds::topics;

struct RecorderConfig {
  std::string output = "recording.json";
  double pose_rate_hz = 50;  // odometry and ground truth are kept at most this often

  void load(config::Node n) {
    n.read("output", output);
    if (output.empty()) n.fail("output", "a file to write is required");
    n.read("pose_rate_hz", pose_rate_hz, 1.0, 1000.0);
  }
};

class Recorder final : public service::Service {
 public:
  Recorder(const RecorderConfig& config, service::Context& ctx) : config_(config), ctx_(ctx) {
    rec_.start_ns = ctx.clock.now_ns();
    auto& p = ctx.participant;
    readers_.push_back(std::make_shared<dds::Reader<nav_msgs::msg::Odometry>>(p, topics::robot_odometry, [this](const auto& m, const auto&) {
      pose(m, rec_.odometry, last_odometry_ns_);
    }));
    readers_.push_back(std::make_shared<dds::Reader<nav_msgs::msg::Odometry>>(p, topics::sim_ground_truth, [this](const auto& m, const auto&) {
      pose(m, rec_.truth, last_truth_ns_);
    }));
    readers_.push_back(std::make_shared<dds::Reader<mri_msgs::msg::AdmittanceState>>(p, topics::control_state, [this](const auto& m, const auto&) {
      on_state(m);
    }));
    readers_.push_back(std::make_shared<dds::Reader<mri_msgs::msg::VirtualForce>>(p, topics::headset_force, [this](const auto& m, const auto&) {
      std::lock_guard<std::mutex> lock(mutex_);
      const Eigen::Vector3d f(m.force().x(), m.force().y(), m.force().z());
      if (!m.active() || f.norm() == 0) return;
      forces_.push_back({msg::to_ns(m.header().stamp()), f});
      if (forces_.size() > 200) forces_.pop_front();
    }));
    readers_.push_back(std::make_shared<dds::Reader<nav_msgs::msg::Path>>(p, topics::planning_path, [this](const auto& m, const auto&) {
      std::lock_guard<std::mutex> lock(mutex_);
      RecordedPath path;
      path.t_s = now_s();
      for (const auto& ps : m.poses()) path.points.emplace_back(ps.pose().position().x(), ps.pose().position().y(), ps.pose().position().z());
      rec_.paths.push_back(std::move(path));
    }));
    readers_.push_back(std::make_shared<dds::Reader<mri_msgs::msg::Goal>>(p, topics::planning_goal, [this](const auto& m, const auto&) {
      std::lock_guard<std::mutex> lock(mutex_);
      rec_.goals.push_back({now_s(), m.goal_id(), m.action(), Eigen::Vector3d(m.position().x(), m.position().y(), m.position().z())});
    }));
    readers_.push_back(std::make_shared<dds::Reader<mri_msgs::msg::PlannerStatus>>(p, topics::planning_status, [this](const auto& m, const auto&) {
      std::lock_guard<std::mutex> lock(mutex_);
      rec_.statuses.push_back({now_s(), m.goal_id(), m.state(), m.reason(), m.detail()});
    }));
    readers_.push_back(std::make_shared<dds::Reader<mri_msgs::msg::InteractionMode>>(p, topics::control_mode, [this](const auto& m, const auto&) {
      std::lock_guard<std::mutex> lock(mutex_);
      rec_.modes.push_back({now_s(), m.mode(), m.damping_function()});
    }));
    readers_.push_back(std::make_shared<dds::Reader<mri_msgs::msg::LocalMap>>(p, topics::map_local, [this](const auto& m, const auto&) {
      std::lock_guard<std::mutex> lock(mutex_);
      rec_.resolution_m = m.resolution_m();
      const Nanoseconds stamp = msg::to_ns(m.header().stamp());
      // One figure per cloud: a map/local whose newest cloud is the one already counted adds nothing.
      if (stamp > 0 && stamp != last_local_stamp_) rec_.cloud_to_local_s.push_back((ctx_.clock.now_ns() - stamp) * 1e-9);
      last_local_stamp_ = stamp;
    }));
    readers_.push_back(std::make_shared<dds::Reader<sensor_msgs::msg::PointCloud2>>(p, topics::map_voxels, [this](const auto& m, const auto&) {
      on_voxels(m);
    }));
    readers_.push_back(std::make_shared<dds::Reader<mri_msgs::msg::SimEvent>>(p, topics::sim_events, [this](const auto& m, const auto&) {
      std::lock_guard<std::mutex> lock(mutex_);
      rec_.events.push_back({(msg::to_ns(m.header().stamp()) - rec_.start_ns) * 1e-9, m.kind(), m.text()});
    }));
    readers_.push_back(std::make_shared<dds::Reader<mri_msgs::msg::ServiceStatus>>(p, topics::diagnostics, [this](const auto& m, const auto&) {
      std::lock_guard<std::mutex> lock(mutex_);
      ServiceRecord& s = rec_.services[m.service()];
      if (s.pids.empty() || s.pids.back() != m.pid()) s.pids.push_back(m.pid());
      s.state = m.state();
      s.message = m.message();
      s.worst_state = std::max(s.worst_state, m.state() == mri_msgs::msg::ServiceStatus_Constants::STATE_STOPPING ? 0 : static_cast<int>(m.state()));  // stopping is not a fault
      for (const auto& c : m.counters()) s.counters[c.name()] = c.value();
    }));
    // The control path's own reliable stream, to count what it lost.
    setpoints_ = std::make_shared<dds::Reader<mri_msgs::msg::Setpoint>>(p, topics::control_setpoint, [this](const auto&, const auto&) {});
    log::info("recording to ", config_.output);
  }

  ~Recorder() override {
    const dds::ReaderStats control = setpoints_->stats();
    readers_.clear();  // no callback runs past here
    setpoints_.reset();
    std::lock_guard<std::mutex> lock(mutex_);
    rec_.setpoints_received = control.received;
    rec_.setpoints_lost = control.sample_lost;
    rec_.end_ns = ctx_.clock.now_ns();
    const std::string tmp = config_.output + ".tmp";
    {
      std::ofstream out(tmp);
      out << to_json(rec_).dump() << "\n";
      if (!out) {
        log::error("cannot write ", tmp);
        return;
      }
    }
    if (std::rename(tmp.c_str(), config_.output.c_str()) != 0) log::error("cannot rename ", tmp, " to ", config_.output);
    else
      log::info("wrote ", config_.output, ": ", rec_.state.t.size(), " control steps, ", rec_.paths.size(), " paths, ",
                rec_.voxels.size(), " voxels");
  }

  service::Health health() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return service::Health::running(std::to_string(rec_.state.t.size()) + " control steps recorded");
  }

 private:
  double now_s() const { return (ctx_.clock.now_ns() - rec_.start_ns) * 1e-9; }

  void pose(const nav_msgs::msg::Odometry& m, PoseSeries& series, Nanoseconds& last_ns) {
    const Nanoseconds stamp = msg::to_ns(m.header().stamp());
    std::lock_guard<std::mutex> lock(mutex_);
    if (stamp - last_ns < static_cast<Nanoseconds>(1e9 / config_.pose_rate_hz)) return;
    last_ns = stamp;
    const auto& p = m.pose().pose().position();
    series.t.push_back((stamp - rec_.start_ns) * 1e-9);
    series.p.emplace_back(p.x(), p.y(), p.z());
  }

  void on_state(const mri_msgs::msg::AdmittanceState& m) {
    auto v = [](const auto& x) { return Eigen::Vector3d(x.x(), x.y(), x.z()); };
    std::lock_guard<std::mutex> lock(mutex_);
    const Nanoseconds now = ctx_.clock.now_ns();
    StateSeries& s = rec_.state;
    s.t.push_back((msg::to_ns(m.header().stamp()) - rec_.start_ns) * 1e-9);
    s.reference.push_back(v(m.reference_position()));
    s.commanded.push_back(v(m.commanded_position()));
    s.commanded_velocity.push_back(v(m.commanded_velocity()));
    s.user_force.push_back(v(m.user_force()));
    s.repulsive_force.push_back(v(m.repulsive_force()));
    s.damping.push_back(v(m.damping()));
    s.theta.push_back(m.theta_rad());
    s.mode.push_back(m.mode());
    s.hold.push_back(m.hold_reason());
    s.safety.push_back(m.safety());
    s.vehicle_clearance_m.push_back(m.vehicle_clearance_m());
    // The first control step that used a force: the force's latency to the control output.
    const Eigen::Vector3d f = v(m.user_force());
    for (auto it = forces_.begin(); it != forces_.end(); ++it) {
      if (it->force == f) {
        rec_.force_to_setpoint_s.push_back((now - it->stamp_ns) * 1e-9);
        forces_.erase(forces_.begin(), it + 1);
        break;
      }
    }
  }

  void on_voxels(const sensor_msgs::msg::PointCloud2& m) {
    int ox = -1, oy = -1, oz = -1, os = -1;
    for (const auto& f : m.fields()) {
      if (f.name() == "x" && f.datatype() == sensor_msgs::msg::PointField_Constants::FLOAT32) ox = static_cast<int>(f.offset());
      if (f.name() == "y" && f.datatype() == sensor_msgs::msg::PointField_Constants::FLOAT32) oy = static_cast<int>(f.offset());
      if (f.name() == "z" && f.datatype() == sensor_msgs::msg::PointField_Constants::FLOAT32) oz = static_cast<int>(f.offset());
      if (f.name() == "source" && f.datatype() == sensor_msgs::msg::PointField_Constants::UINT32) os = static_cast<int>(f.offset());
    }
    const std::size_t n = static_cast<std::size_t>(m.width()) * m.height();
    if (ox < 0 || oy < 0 || oz < 0 || os < 0 || m.point_step() < 16 || m.data().size() < n * m.point_step()) {
      ctx_.counters.increment(wire::rejected::voxels_layout);
      return;
    }
    std::vector<RecordedVoxel> voxels(n);
    const std::uint8_t* d = m.data().data();
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t* p = d + i * m.point_step();
      std::memcpy(&voxels[i].x, p + ox, 4);
      std::memcpy(&voxels[i].y, p + oy, 4);
      std::memcpy(&voxels[i].z, p + oz, 4);
      std::memcpy(&voxels[i].source, p + os, 4);
    }
    std::size_t occupied = 0;
    for (const auto& v : voxels) occupied += v.source != 0;
    std::lock_guard<std::mutex> lock(mutex_);
    rec_.voxels = std::move(voxels);
    rec_.map_t.push_back(now_s());
    rec_.map_occupied.push_back(occupied);
  }

  struct TimedForce {
    Nanoseconds stamp_ns;
    Eigen::Vector3d force;
  };

  RecorderConfig config_;
  service::Context& ctx_;
  mutable std::mutex mutex_;
  Recording rec_;
  Nanoseconds last_odometry_ns_ = 0, last_truth_ns_ = 0, last_local_stamp_ = 0;
  std::deque<TimedForce> forces_;
  std::vector<std::shared_ptr<void>> readers_;
  std::shared_ptr<dds::Reader<mri_msgs::msg::Setpoint>> setpoints_;
};

}  // namespace
}  // namespace mri::sim

int main(int argc, char** argv) { return mri::service::run<mri::sim::RecorderConfig, mri::sim::Recorder>(argc, argv, "recorder"); }
