// The planning service: goals in, RRT* paths in the local horizon and a status out. Planning runs on
// its own thread; DDS callbacks only store what arrived.
#include <atomic>
#include <mutex>
#include <thread>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "log/log.hpp"
#include "planning_config.hpp"
#include "planning_wire.hpp"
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
                           const auto in = wire::odometry_position(m);
                           if (!in.value) return ctx_.counters.increment(in.rejected);
                           std::lock_guard<std::mutex> lock(mutex_);
                           drone_ = *in.value;
                           have_drone_ = true;
                         }),
        goal_reader_(ctx.participant, topics::planning_goal,
                     [this](const mri_msgs::msg::Goal& g, const auto&) { on_goal(g); }),
        mode_reader_(ctx.participant, topics::control_mode,
                     [this](const mri_msgs::msg::InteractionMode& m, const auto&) {
                       const auto on = wire::planner_on(m);
                       if (!on.value) return ctx_.counters.increment(on.rejected);
                       // FPVI switches the planner off: the active goal ends.
                       if (!*on.value) {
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
    return service::Health::running(std::string(to_string(last_status_.state)) +
                                    (last_status_.reason != Reason::none ? std::string(": ") + to_string(last_status_.reason) : ""));
  }

 private:
  void on_map(const mri_msgs::msg::LocalMap& m) {
    auto in = wire::local_map(m, config_.unknown_is_free);
    if (!in.value) return ctx_.counters.increment(in.rejected);
    wire::MapInput& map = *in.value;
    if (map.nonfinite_voxels) ctx_.counters.increment(wire::rejected::map_nonfinite_voxels, map.nonfinite_voxels);
    if (map.nonfinite_unknown) ctx_.counters.increment(wire::rejected::map_nonfinite_unknown, map.nonfinite_unknown);
    std::lock_guard<std::mutex> lock(mutex_);
    map_ = std::move(map.occupied_xyz);
    unknown_ = std::move(map.unknown_xyz);
    unknown_cell_m_ = map.unknown_cell_m;
    map_resolution_ = map.resolution_m;
    map_center_ = map.center;
    map_fresh_ = true;
  }

  void on_goal(const mri_msgs::msg::Goal& g) {
    const auto in = wire::goal(g);
    if (!in.value) return ctx_.counters.increment(in.rejected);
    // A non-finite goal is counted, and still goes to the session, which answers it as invalid with
    // its id.
    if (in.value->nonfinite) ctx_.counters.increment(wire::rejected::goal_nonfinite);
    std::lock_guard<std::mutex> lock(mutex_);
    if (in.value->action == wire::GoalInput::Action::cancel) pending_cancel_ = in.value->id;
    else pending_goal_ = *in.value;
  }

  void run() {
    const auto period = std::chrono::duration<double>(1.0 / config_.update_rate_hz);
    SteadyClock steady;
    while (!stop_.load()) {
      const auto t0 = std::chrono::steady_clock::now();
      heartbeat_ns_.store(steady.now_ns());
      std::optional<wire::GoalInput> goal;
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
      if (cancel && !session_.cancel(*cancel) && *cancel != 0) ctx_.counters.increment(wire::rejected::cancel_not_active);
      if (goal) {
        const Eigen::Vector3d g = goal->position;
        log::info("goal ", goal->id, " at (", g.x(), ", ", g.y(), ", ", g.z(), ")");
        ctx_.counters.increment("goals");
        session_.set_goal(goal->id, g);
      }
      if (fresh) session_.set_map(std::move(map), res, have_drone ? drone : center, std::move(unknown), unknown_cell);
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
    path_writer_.write(wire::path(pts, ctx_.clock.now_ns()));
    ctx_.counters.increment("paths");
  }

  void publish_status(const Status& s) {
    {
      std::lock_guard<std::mutex> lock(status_mutex_);
      last_status_ = s;
    }
    status_writer_.write(wire::status(s, ctx_.clock.now_ns()));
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
  std::optional<wire::GoalInput> pending_goal_;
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
