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
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "input_checks.hpp"
#include "log/log.hpp"
#include "msg/stamp.hpp"
#include "service/runner.hpp"

namespace mri::admittance {
namespace {

namespace state_k = mri_msgs::msg::AdmittanceState_Constants;
static_assert(static_cast<std::uint8_t>(HoldReason::none) == state_k::HOLD_NONE);
static_assert(static_cast<std::uint8_t>(HoldReason::odometry_stale) == state_k::HOLD_ODOMETRY_STALE);
static_assert(static_cast<std::uint8_t>(HoldReason::force_liveliness_lost) == state_k::HOLD_FORCE_LIVELINESS_LOST);
static_assert(static_cast<std::uint8_t>(HoldReason::force_deadline_missed) == state_k::HOLD_FORCE_DEADLINE_MISSED);
static_assert(static_cast<std::uint8_t>(HoldReason::no_odometry) == state_k::HOLD_NO_ODOMETRY);
static_assert(static_cast<std::uint8_t>(HoldReason::no_force) == state_k::HOLD_NO_FORCE);

namespace topics = dds::topics;
using Eigen::Vector3d;

Vector3d vec(const geometry_msgs::msg::Point& p) { return {p.x(), p.y(), p.z()}; }
Vector3d vec(const geometry_msgs::msg::Vector3& p) { return {p.x(), p.y(), p.z()}; }
geometry_msgs::msg::Point point(const Vector3d& v) {
  geometry_msgs::msg::Point p;
  p.x(v.x());
  p.y(v.y());
  p.z(v.z());
  return p;
}
geometry_msgs::msg::Vector3 vector3(const Vector3d& v) {
  geometry_msgs::msg::Vector3 p;
  p.x(v.x());
  p.y(v.y());
  p.z(v.z());
  return p;
}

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

  void reject(const char* counter, const char* what) {
    ctx_.counters.increment(counter);
    log::debug("rejected: ", what);
  }

  void on_odometry(const nav_msgs::msg::Odometry& m) {
    const auto& pose = m.pose().pose();
    const auto& q = pose.orientation();
    const Vector3d p = vec(pose.position());
    // Twist is in the body frame (ROS convention): rotate into W.
    const Eigen::Quaterniond rot(q.w(), q.x(), q.y(), q.z());
    if (!finite(p) || !finite(vec(m.twist().twist().linear()))) return reject("rejected.odometry_nonfinite", "odometry");
    if (!valid_rotation(q.x(), q.y(), q.z(), q.w())) return reject("rejected.odometry_bad_quaternion", "quaternion");
    OdometryInput o;
    o.position = p;
    o.velocity = rot.normalized() * vec(m.twist().twist().linear());
    o.yaw_rad = yaw_of(q.x(), q.y(), q.z(), q.w());
    o.received_ns = steady_.now_ns();
    std::lock_guard<std::mutex> lock(mutex_);
    controller_.on_odometry(o);
  }

  void on_force(const mri_msgs::msg::VirtualForce& m) {
    ForceInput f;
    f.force_n = vec(m.force());
    f.marker_position = vec(m.marker_position());
    f.marker_velocity = vec(m.marker_velocity());
    f.active = m.active();
    if (!finite(f.force_n) || !finite(f.marker_position) || !finite(f.marker_velocity))
      return reject("rejected.force_nonfinite", "force");
    if (f.force_n.norm() > config_.controller.max_user_force_n) ctx_.counters.increment("saturated.force");
    f.received_ns = steady_.now_ns();
    std::lock_guard<std::mutex> lock(mutex_);
    controller_.on_force(f);
  }

  // Finite triples of in; the rest is counted under the given counter prefix.
  std::shared_ptr<std::vector<float>> finite_points(const std::vector<float>& in, const std::string& what) {
    auto out = std::make_shared<std::vector<float>>();
    out->reserve(in.size());
    std::size_t dropped = 0;
    for (std::size_t i = 0; i + 2 < in.size(); i += 3) {
      if (std::isfinite(in[i]) && std::isfinite(in[i + 1]) && std::isfinite(in[i + 2])) {
        out->insert(out->end(), {in[i], in[i + 1], in[i + 2]});
      } else {
        ++dropped;
      }
    }
    if (in.size() % 3 != 0) ctx_.counters.increment("rejected.map_ragged");
    if (dropped) ctx_.counters.increment("rejected.map_nonfinite_" + what, dropped);
    return out;
  }

  void on_map(const mri_msgs::msg::LocalMap& m) {
    // The voxel size sets the safety layer's margins: a map without a sound one is not used, and the
    // last good map stands.
    if (!(m.resolution_m() > 0) || !std::isfinite(m.resolution_m()) || !(m.unknown_cell_m() >= 0) ||
        !std::isfinite(m.unknown_cell_m()))
      return reject("rejected.map_resolution", "map resolution");
    auto voxels = finite_points(m.occupied_xyz(), "voxels");
    auto unknown = finite_points(m.unknown_xyz(), "unknown");
    std::lock_guard<std::mutex> lock(mutex_);
    controller_.on_local_map(std::move(voxels), m.resolution_m(), std::move(unknown), m.unknown_cell_m());
  }

  void on_path(const nav_msgs::msg::Path& m) {
    std::vector<Vector3d> pts;
    pts.reserve(m.poses().size());
    for (const auto& p : m.poses()) pts.push_back(vec(p.pose().position()));
    PathCheck check = check_path(pts, config_.max_path_points);
    if (!check.error.empty()) return reject("rejected.path", check.error.c_str());
    if (check.repeated_removed) ctx_.counters.increment("path.repeated_points_removed", check.repeated_removed);
    if (!pts.empty() && check.points.size() < 2) ctx_.counters.increment("rejected.path_too_short");
    std::lock_guard<std::mutex> lock(mutex_);
    controller_.on_path(std::move(check.points), msg::to_ns(m.header().stamp()));
  }

  void on_mode(const mri_msgs::msg::InteractionMode& m) {
    namespace k = mri_msgs::msg::InteractionMode_Constants;
    static_assert(k::DAMPING_LINEAR == static_cast<unsigned>(DampingFunction::linear) &&
                  k::DAMPING_SQUARED == static_cast<unsigned>(DampingFunction::squared) &&
                  k::DAMPING_EXPONENTIAL == static_cast<unsigned>(DampingFunction::exponential) &&
                  k::DAMPING_CONFIGURED == kDampingConfigured);
    static_assert(k::MODE_FPVI == static_cast<unsigned>(Mode::fpvi) && k::MODE_APVI == static_cast<unsigned>(Mode::apvi));
    std::optional<DampingFunction> fn;
    if ((m.mode() != k::MODE_FPVI && m.mode() != k::MODE_APVI) || !damping_from_wire(m.damping_function(), fn)) return reject("rejected.mode_unknown", "mode");
    std::lock_guard<std::mutex> lock(mutex_);
    controller_.on_mode(static_cast<Mode>(m.mode()), fn);  // none: the configured function
  }

  void on_status(const mri_msgs::msg::PlannerStatus& m) {
    // REACHED, FAILED (unreachable, cancelled, ...) and IDLE end the goal.
    const auto s = m.state();
    if (s == 0 || s == 3 || s == 4) {
      std::lock_guard<std::mutex> lock(mutex_);
      controller_.on_goal_finished(msg::to_ns(m.header().stamp()));
    }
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
    const auto stamp = msg::to_time(ctx_.clock.now_ns());
    if (out.publish_setpoint) {
      mri_msgs::msg::Setpoint sp;
      sp.header().stamp(stamp);
      sp.header().frame_id("world");
      sp.position(point(out.position));
      sp.velocity(vector3(out.velocity));
      sp.acceleration(vector3(out.acceleration));
      sp.yaw_rad(out.yaw_rad);
      sp.yaw_rate_rad_s(out.yaw_rate_rad_s);
      setpoint_writer_.write(sp);
    }
    mri_msgs::msg::AdmittanceState st;
    st.header().stamp(stamp);
    st.header().frame_id("world");
    st.reference_position(point(out.reference));
    st.commanded_position(point(out.position));
    st.commanded_velocity(vector3(out.velocity));
    st.user_force(vector3(out.user_force));
    st.repulsive_force(vector3(out.repulsive_force));
    st.virtual_force(vector3(out.virtual_force));
    st.damping(vector3(out.damping));
    st.theta_rad(out.theta_rad);
    st.mode(static_cast<std::uint8_t>(out.mode));
    st.segment_index(static_cast<std::uint32_t>(out.segment_index));
    st.hold_reason(static_cast<std::uint8_t>(out.hold));
    namespace SC = mri_msgs::msg::AdmittanceState_Constants;
    st.safety(static_cast<std::uint8_t>((out.safety_limited ? SC::SAFETY_LIMITED : 0) | (out.safety_governed ? SC::SAFETY_GOVERNED : 0) |
                                        (out.unmapped ? SC::SAFETY_UNMAPPED : 0)));
    st.vehicle_clearance_m(std::isfinite(out.vehicle_clearance_m) ? out.vehicle_clearance_m : 1e9);
    state_writer_.write(st);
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
