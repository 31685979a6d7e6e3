// The admittance service: a fixed-rate loop on a steady clock that turns the user's virtual force, the
// obstacle field and the planner's path into setpoints. DDS in, controller call, DDS out.
#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <mutex>
#include <thread>

#include "admittance_config.hpp"
#include "admittance_wire.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "log/log.hpp"
#include "msg/stamp.hpp"
#include "service/runner.hpp"

namespace mri::admittance {
namespace {

namespace topics = dds::topics;
namespace rejected = wire::rejected;

class AdmittanceService final : public service::Service {
 public:
  AdmittanceService(const AdmittanceConfig& config, service::Context& ctx)
      : config_(config),
        ctx_(ctx),
        controller_(config.controller),
        setpoint_writer_(ctx.participant, topics::control_setpoint),
        state_writer_(ctx.participant, topics::control_state),
        odometry_reader_(ctx.participant, topics::robot_odometry,
                         [this](const nav_msgs::msg::Odometry& m, const auto&) { on_odometry(m); }),
        force_reader_(ctx.participant, topics::headset_force,
                      [this](const mri_msgs::msg::VirtualForce& m, const auto&) { on_force(m); }, force_events()),
        map_reader_(ctx.participant, topics::map_local,
                    [this](const mri_msgs::msg::LocalMap& m, const auto&) { on_map(m); }),
        path_reader_(ctx.participant, topics::planning_path,
                     [this](const nav_msgs::msg::Path& m, const auto&) { on_path(m); }),
        mode_reader_(ctx.participant, topics::control_mode,
                     [this](const mri_msgs::msg::InteractionMode& m, const auto&) { on_mode(m); }),
        status_reader_(ctx.participant, topics::planning_status,
                       [this](const mri_msgs::msg::PlannerStatus& m, const auto&) { on_status(m); }) {
    loop_ = std::thread([this] { run(); });
  }

  ~AdmittanceService() override {
    stop_.store(true);
    if (loop_.joinable()) loop_.join();
  }

  service::Health health() const override {
    const auto hold = static_cast<HoldReason>(hold_.load());
    if (hold == HoldReason::none) return service::Health::running();
    return service::Health::degraded(std::string("HOLD: ") + to_string(hold));
  }

  bool alive() const override {
    return steady_.now_ns() - heartbeat_ns_.load() < static_cast<Nanoseconds>(5e8 + 3e9 / config_.rate_hz);
  }

 private:
  dds::ReaderEvents force_events() {
    dds::ReaderEvents ev;
    ev.on_liveliness_changed = [this](bool alive, int) {
      std::lock_guard<std::mutex> lock(mutex_);
      controller_.on_force_liveliness(alive);
      if (!alive) log::warn("user force liveliness lost");
    };
    return ev;
  }

  // Counts a refused input under its counter; true when it was taken.
  template <class T>
  bool taken(const wire::Decoded<T>& d) {
    if (d.value) return true;
    ctx_.counters.increment(d.rejected);
    log::debug("refused (", d.rejected, ")", d.detail.empty() ? "" : ": ", d.detail);
    return false;
  }

  void on_odometry(const nav_msgs::msg::Odometry& m) {
    const auto o = wire::odometry(m, steady_.now_ns());
    if (!taken(o)) return;
    std::lock_guard<std::mutex> lock(mutex_);
    controller_.on_odometry(*o.value);
  }

  void on_force(const mri_msgs::msg::VirtualForce& m) {
    const auto f = wire::force(m, steady_.now_ns());
    if (!taken(f)) return;
    if (f.value->force_n.norm() > config_.controller.max_user_force_n) ctx_.counters.increment("saturated.force");
    std::lock_guard<std::mutex> lock(mutex_);
    controller_.on_force(*f.value);
  }

  void on_map(const mri_msgs::msg::LocalMap& m) {
    auto d = wire::local_map(m);
    if (!taken(d)) return;
    wire::MapInput& in = *d.value;
    if (in.ragged) ctx_.counters.increment(rejected::map_ragged);
    if (in.nonfinite_voxels) ctx_.counters.increment(rejected::map_nonfinite_voxels, in.nonfinite_voxels);
    if (in.nonfinite_unknown) ctx_.counters.increment(rejected::map_nonfinite_unknown, in.nonfinite_unknown);
    std::lock_guard<std::mutex> lock(mutex_);
    controller_.on_local_map(std::move(in.occupied_xyz), in.resolution_m, std::move(in.unknown_xyz), in.unknown_cell_m);
  }

  void on_path(const nav_msgs::msg::Path& m) {
    auto d = wire::path(m, config_.max_path_points);
    if (!taken(d)) return;
    wire::PathInput& in = *d.value;
    if (in.repeated_removed) ctx_.counters.increment("path.repeated_points_removed", in.repeated_removed);
    if (in.too_short) ctx_.counters.increment(rejected::path_too_short);
    std::lock_guard<std::mutex> lock(mutex_);
    controller_.on_path(std::move(in.points), in.stamp_ns);
  }

  void on_mode(const mri_msgs::msg::InteractionMode& m) {
    const auto d = wire::mode(m);
    if (!taken(d)) return;
    std::lock_guard<std::mutex> lock(mutex_);
    controller_.on_mode(d.value->mode, d.value->damping);  // none: the configured function
  }

  void on_status(const mri_msgs::msg::PlannerStatus& m) {
    if (!wire::ends_goal(m)) return;
    std::lock_guard<std::mutex> lock(mutex_);
    controller_.on_goal_finished(msg::to_ns(m.header().stamp()));
  }

  void run() {
    if (config_.loop_priority > 0) {
      sched_param sp{};
      sp.sched_priority = config_.loop_priority;
      if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0)
        log::warn("cannot run the control loop at SCHED_FIFO ", config_.loop_priority, " (needs CAP_SYS_NICE); normal priority");
    }
    const Nanoseconds period = static_cast<Nanoseconds>(1e9 / config_.rate_hz);
    Nanoseconds next = steady_.now_ns();
    Nanoseconds last = next - period;
    HoldReason last_hold = HoldReason::no_odometry;
    while (!stop_.load()) {
      next += period;
      const Nanoseconds now = steady_.now_ns();
      // The step integrates the time that really passed (it is exact for any dt), so a late step loses
      // no time; a step more than half a period late counts as an overrun.
      const Nanoseconds elapsed = std::clamp<Nanoseconds>(now - last, 1, 20 * period);
      if (elapsed > period + period / 2) ctx_.counters.increment("loop.overrun");
      last = now;
      ControllerOutput out;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        out = controller_.step(now, static_cast<double>(elapsed) * 1e-9);
      }
      heartbeat_ns_.store(now);
      hold_.store(static_cast<std::uint8_t>(out.hold));
      if (out.hold != last_hold) {
        if (out.hold == HoldReason::none) log::info("control active");
        else log::warn("HOLD: ", to_string(out.hold));
        ctx_.counters.increment(std::string("hold.") + to_string(out.hold));
        last_hold = out.hold;
      }
      publish(out);
      const Nanoseconds wait = next - steady_.now_ns();
      if (wait > 0) {
        // Absolute wake-up on CLOCK_MONOTONIC (the steady clock): no drift, no accumulated lateness.
        const timespec at{static_cast<time_t>(next / 1000000000), static_cast<long>(next % 1000000000)};
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, nullptr) == EINTR) {
        }
      } else if (wait < -period) {
        next = steady_.now_ns();  // behind by a whole period: start the schedule again from now
      }
    }
  }

  void publish(const ControllerOutput& out) {
    const Nanoseconds stamp = ctx_.clock.now_ns();
    if (out.publish_setpoint) setpoint_writer_.write(wire::setpoint(out, stamp));
    state_writer_.write(wire::state(out, stamp));
  }

  AdmittanceConfig config_;
  service::Context& ctx_;
  SteadyClock steady_;
  std::mutex mutex_;
  Controller controller_;
  dds::Writer<mri_msgs::msg::Setpoint> setpoint_writer_;
  dds::Writer<mri_msgs::msg::AdmittanceState> state_writer_;
  dds::Reader<nav_msgs::msg::Odometry> odometry_reader_;
  dds::Reader<mri_msgs::msg::VirtualForce> force_reader_;
  dds::Reader<mri_msgs::msg::LocalMap> map_reader_;
  dds::Reader<nav_msgs::msg::Path> path_reader_;
  dds::Reader<mri_msgs::msg::InteractionMode> mode_reader_;
  dds::Reader<mri_msgs::msg::PlannerStatus> status_reader_;
  std::atomic<bool> stop_{false};
  std::atomic<Nanoseconds> heartbeat_ns_{SteadyClock().now_ns()};
  std::atomic<std::uint8_t> hold_{static_cast<std::uint8_t>(HoldReason::no_odometry)};
  std::thread loop_;
};

}  // namespace
}  // namespace mri::admittance

int main(int argc, char** argv) {
  return mri::service::run<mri::admittance::AdmittanceConfig, mri::admittance::AdmittanceService>(argc, argv,
                                                                                                  "admittance");
}
