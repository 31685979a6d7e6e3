// The planning service: goals in, RRT* paths in the local horizon and a status out. Planning runs on
// its own thread; DDS callbacks only store what arrived.
#include <atomic>
#include <mutex>
#include <thread>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "log/log.hpp"
#include "msg/stamp.hpp"
#include "planning_config.hpp"
#include "service/runner.hpp"

namespace mri::planning {
namespace {

namespace topics = dds::topics;

class PlanningService final : public service::Service {
 public:
  PlanningService(const PlanningConfig& config, service::Context& ctx)
      : config_(config),
        ctx_(ctx),
        session_(config.planner, config.session),
        path_writer_(ctx.participant, topics::planning_path),
        status_writer_(ctx.participant, topics::planning_status),
        map_reader_(ctx.participant, topics::map_local,
                    [this](const mri_msgs::msg::LocalMap& m, const auto&) { on_map(m); }),
        odometry_reader_(ctx.participant, topics::robot_odometry,
                         [this](const nav_msgs::msg::Odometry& m, const auto&) {
                           const auto& p = m.pose().pose().position();
                           const Eigen::Vector3d v(p.x(), p.y(), p.z());
                           if (!v.allFinite()) return ctx_.counters.increment("rejected.odometry_nonfinite");
                           std::lock_guard<std::mutex> lock(mutex_);
                           drone_ = v;
                           have_drone_ = true;
                         }),
        goal_reader_(ctx.participant, topics::planning_goal,
                     [this](const mri_msgs::msg::Goal& g, const auto&) { on_goal(g); }),
        mode_reader_(ctx.participant, topics::control_mode,
                     [this](const mri_msgs::msg::InteractionMode& m, const auto&) {
                       if (m.mode() > 1) return ctx_.counters.increment("rejected.mode_unknown");
                       // FPVI switches the planner off: the active goal ends.
                       if (m.mode() == 0) {
                         std::lock_guard<std::mutex> lock(mutex_);
                         pending_cancel_ = 0u;
                       }
                     }) {
    publish_status(session_.status());
    worker_ = std::thread([this] { run(); });
  }

  ~PlanningService() override {
    stop_.store(true);
    worker_.join();
  }

  bool alive() const override { return SteadyClock().now_ns() - heartbeat_ns_.load() < static_cast<Nanoseconds>(5e9); }
  service::Health health() const override {
    std::lock_guard<std::mutex> lock(status_mutex_);
    return {1, std::string(to_string(last_status_.state)) +
                   (last_status_.reason != Reason::none ? std::string(": ") + to_string(last_status_.reason) : "")};
  }

 private:
  void on_map(const mri_msgs::msg::LocalMap& m) {
    const auto& xyz = m.occupied_xyz();
    if (xyz.size() % 3 != 0 || m.unknown_xyz().size() % 3 != 0) return ctx_.counters.increment("rejected.map_ragged");
    if (!(m.resolution_m() > 0) || !std::isfinite(m.resolution_m()) || !(m.unknown_cell_m() >= 0) || !std::isfinite(m.unknown_cell_m()))
      return ctx_.counters.increment("rejected.map_resolution");
    if (!std::isfinite(m.center().x()) || !std::isfinite(m.center().y()) || !std::isfinite(m.center().z()))
      return ctx_.counters.increment("rejected.map_center_nonfinite");
    // Non-finite voxels are dropped and counted; the rest of the map stands.
    auto take = [this](const std::vector<float>& in, const char* counter) {
      std::vector<float> clean;
      clean.reserve(in.size());
      std::uint64_t dropped = 0;
      for (std::size_t i = 0; i + 2 < in.size(); i += 3) {
        if (std::isfinite(in[i]) && std::isfinite(in[i + 1]) && std::isfinite(in[i + 2]))
          clean.insert(clean.end(), {in[i], in[i + 1], in[i + 2]});
        else
          ++dropped;
      }
      if (dropped) ctx_.counters.increment(counter, dropped);
      return clean;
    };
    std::vector<float> clean = take(xyz, "rejected.map_nonfinite_voxels");
    // Unobserved space is not free: its border is kept out like an occupied voxel.
    std::vector<float> unknown;
    if (!config_.unknown_is_free && m.unknown_cell_m() > 0) unknown = take(m.unknown_xyz(), "rejected.map_nonfinite_unknown");
    std::lock_guard<std::mutex> lock(mutex_);
    map_ = std::move(clean);
    unknown_ = std::move(unknown);
    unknown_cell_m_ = m.unknown_cell_m();
    map_resolution_ = m.resolution_m();
    map_center_ = Eigen::Vector3d(m.center().x(), m.center().y(), m.center().z());
    map_fresh_ = true;
  }

  void on_goal(const mri_msgs::msg::Goal& g) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (g.action() == 2) {
      pending_cancel_ = g.goal_id();
      return;
    }
    if (g.action() != 1) return ctx_.counters.increment("rejected.goal_action");
    // A non-finite goal is counted, and still goes to the session, which answers it as invalid with
    // its id.
    if (!std::isfinite(g.position().x()) || !std::isfinite(g.position().y()) || !std::isfinite(g.position().z()))
      ctx_.counters.increment("rejected.goal_nonfinite");
    pending_goal_ = g;
  }

  void run() {
    const auto period = std::chrono::duration<double>(1.0 / config_.update_rate_hz);
    SteadyClock steady;
    while (!stop_.load()) {
      const auto t0 = std::chrono::steady_clock::now();
      heartbeat_ns_.store(steady.now_ns());
      std::optional<mri_msgs::msg::Goal> goal;
      std::vector<float> map, unknown;
      double unknown_cell = 0;
      std::optional<std::uint32_t> cancel;
      bool fresh = false, have_drone;
      double res;
      Eigen::Vector3d drone, center;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        goal.swap(pending_goal_);
        cancel.swap(pending_cancel_);
        if (map_fresh_) {
          map.swap(map_);
          unknown.swap(unknown_);
          unknown_cell = unknown_cell_m_;
          fresh = true;
          map_fresh_ = false;
        }
        res = map_resolution_;
        center = map_center_;
        drone = drone_;
        have_drone = have_drone_;
      }
      if (cancel && !session_.cancel(*cancel) && *cancel != 0) ctx_.counters.increment("rejected.cancel_not_active");
      if (goal) {
        const Eigen::Vector3d g(goal->position().x(), goal->position().y(), goal->position().z());
        log::info("goal ", goal->goal_id(), " at (", g.x(), ", ", g.y(), ", ", g.z(), ")");
        ctx_.counters.increment("goals");
        session_.set_goal(goal->goal_id(), g);
      }
      if (fresh) session_.set_map(map, res, have_drone ? drone : center, unknown, unknown_cell);
      if (have_drone) {
        const SessionOutput out = session_.update(steady.now_ns() * 1e-9, drone);
        if (out.path) publish_path(*out.path);
        if (out.path) kept_path_because_.clear();
        if (!out.kept_path_because.empty() && out.kept_path_because != kept_path_because_) {
          log::info("replanning failed, the current path stays: ", out.kept_path_because);
          kept_path_because_ = out.kept_path_because;
        }
        if (out.status) {
          publish_status(*out.status);
          if (out.status->reason != Reason::none)
            log::info("goal ", out.status->goal_id, ": ", to_string(out.status->state), " (", out.status->detail, ")");
        }
      }
      std::this_thread::sleep_until(t0 + period);
    }
  }

  void publish_path(const std::vector<Eigen::Vector3d>& pts) {
    nav_msgs::msg::Path path;
    path.header().stamp(msg::to_time(ctx_.clock.now_ns()));
    path.header().frame_id("world");
    for (const auto& p : pts) {
      geometry_msgs::msg::PoseStamped ps;
      ps.header(path.header());
      ps.pose().position().x(p.x());
      ps.pose().position().y(p.y());
      ps.pose().position().z(p.z());
      ps.pose().orientation().w(1.0);
      path.poses().push_back(ps);
    }
    path_writer_.write(path);
    ctx_.counters.increment("paths");
  }

  void publish_status(const Status& s) {
    {
      std::lock_guard<std::mutex> lock(status_mutex_);
      last_status_ = s;
    }
    mri_msgs::msg::PlannerStatus m;
    m.header().stamp(msg::to_time(ctx_.clock.now_ns()));
    m.header().frame_id("world");
    m.goal_id(s.goal_id);
    m.state(static_cast<uint8_t>(s.state));
    m.reason(static_cast<uint8_t>(s.reason));
    m.detail(s.detail);
    m.goal().x(s.goal.x());
    m.goal().y(s.goal.y());
    m.goal().z(s.goal.z());
    m.planning_time_s(s.planning_time_s);
    status_writer_.write(m);
  }

  PlanningConfig config_;
  service::Context& ctx_;
  Session session_;
  dds::Writer<nav_msgs::msg::Path> path_writer_;
  dds::Writer<mri_msgs::msg::PlannerStatus> status_writer_;
  std::mutex mutex_;
  std::vector<float> map_;
  std::vector<float> unknown_;
  double unknown_cell_m_ = 0;
  double map_resolution_ = 0.05;
  Eigen::Vector3d map_center_ = Eigen::Vector3d::Zero();
  bool map_fresh_ = false;
  Eigen::Vector3d drone_ = Eigen::Vector3d::Zero();
  bool have_drone_ = false;
  std::optional<mri_msgs::msg::Goal> pending_goal_;
  std::optional<std::uint32_t> pending_cancel_;  // a cancel's goal id (0: whichever is active)
  mutable std::mutex status_mutex_;
  Status last_status_;
  std::string kept_path_because_;  // the last reason logged for keeping the path
  std::atomic<bool> stop_{false};
  std::atomic<Nanoseconds> heartbeat_ns_{SteadyClock().now_ns()};
  dds::Reader<mri_msgs::msg::LocalMap> map_reader_;
  dds::Reader<nav_msgs::msg::Odometry> odometry_reader_;
  dds::Reader<mri_msgs::msg::Goal> goal_reader_;
  dds::Reader<mri_msgs::msg::InteractionMode> mode_reader_;
  std::thread worker_;
};

}  // namespace
}  // namespace mri::planning

int main(int argc, char** argv) {
  return mri::service::run<mri::planning::PlanningConfig, mri::planning::PlanningService>(argc, argv, "planning");
}
