// The PX4 bridge: the pipeline's control/setpoint (ENU/FLU) to PX4's fmu/in/trajectory_setpoint
// (NED/FRD) with OffboardControlMode as proof of life while setpoints are fresh; PX4's
// VehicleOdometry to robot/odometry on the pipeline's clock; VehicleStatus to diagnostics. It
// talks to the DDS side of PX4's uXRCE-DDS agent directly. Arming and offboard stay with the pilot
// unless request_arm / request_offboard are set.
#include <atomic>
#include <mutex>
#include <thread>

#include "bridge_config.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "log/log.hpp"
#include "msg/stamp.hpp"
#include "px4_wire.hpp"
#include "service/runner.hpp"

namespace mri::px4 {
namespace {

namespace topics = dds::topics;
using Eigen::Vector3d;

class BridgeService final : public service::Service {
 public:
  BridgeService(const BridgeConfig& config, service::Context& ctx)
      : config_(config),
        ctx_(ctx),
        time_sync_(config.time_sync_window),
        proof_(config.setpoint_timeout_s, config.proof_of_life_period_s),
        offboard_requests_(config.request_after_s, config.request_period_s, config.max_requests),
        arm_requests_(config.request_after_s, config.request_period_s, config.max_requests),
        trajectory_writer_(ctx.participant, px4_topic(config.px4_namespace, dds::px4_topics::trajectory_setpoint.name),
                           dds::px4_topics::trajectory_setpoint.profile),
        mode_writer_(ctx.participant, px4_topic(config.px4_namespace, dds::px4_topics::offboard_control_mode.name),
                     dds::px4_topics::offboard_control_mode.profile),
        command_writer_(ctx.participant, px4_topic(config.px4_namespace, dds::px4_topics::vehicle_command.name),
                        dds::px4_topics::vehicle_command.profile),
        odometry_writer_(ctx.participant, topics::robot_odometry),
        setpoint_reader_(ctx.participant, topics::control_setpoint,
                         [this](const mri_msgs::msg::Setpoint& m, const auto&) { on_setpoint(m); }),
        px4_odometry_reader_(ctx.participant, px4_topic(config.px4_namespace, config.vehicle_odometry_topic),
                             dds::px4_topics::vehicle_odometry.profile,
                             [this](const px4_msgs::msg::VehicleOdometry& m, const auto&) { on_px4_odometry(m); }),
        status_reader_(ctx.participant, px4_topic(config.px4_namespace, config.vehicle_status_topic), dds::px4_topics::vehicle_status.profile,
                       [this](const px4_msgs::msg::VehicleStatus& m, const auto&) { on_status(m); }) {
    log::info("PX4 at ", trajectory_writer_.topic_name().substr(0, trajectory_writer_.topic_name().rfind("/fmu/")), "/fmu/..., status on ",
              status_reader_.topic_name(), "; offboard ", config.request_offboard ? "requested by the bridge" : "left to the pilot",
              ", arming ", config.request_arm ? "requested by the bridge" : "left to the pilot");
    loop_ = std::thread([this] { loop(); });
  }

  ~BridgeService() override {
    stop_.store(true);
    loop_.join();
  }

  bool alive() const override { return SteadyClock().now_ns() - heartbeat_ns_.load() < static_cast<Nanoseconds>(2e9); }

  service::Health health() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    const Nanoseconds now = steady_.now_ns();
    std::string setpoints = proof_.fresh(now) ? "forwarding setpoints" : "no fresh setpoint (no proof of life)";
    if (!status_) return service::Health::degraded(setpoints + "; no VehicleStatus from PX4 yet");
    if (now - status_ns_ > from_seconds(config_.status_timeout_s))
      return service::Health::degraded(setpoints + "; PX4 silent for " + std::to_string(static_cast<int>(to_seconds(now - status_ns_))) + " s");
    const auto& s = *status_;
    std::string text = setpoints + "; PX4 " + (s.arming_state() == kArmingStateArmed ? "armed" : "disarmed") + ", " +
                       nav_state_name(s.nav_state()) + (s.failsafe() ? ", FAILSAFE" : "");
    return s.failsafe() ? service::Health::degraded(text) : service::Health::running(text);
  }

 private:
  void on_setpoint(const mri_msgs::msg::Setpoint& m) {
    EnuSetpoint s;
    s.position_m = Vector3d(m.position().x(), m.position().y(), m.position().z());
    s.velocity_m_s = Vector3d(m.velocity().x(), m.velocity().y(), m.velocity().z());
    s.acceleration_m_s2 = Vector3d(m.acceleration().x(), m.acceleration().y(), m.acceleration().z());
    s.yaw_rad = m.yaw_rad();
    s.yaw_rate_rad_s = m.yaw_rate_rad_s();
    if (!s.position_m.allFinite() || !s.velocity_m_s.allFinite() || !s.acceleration_m_s2.allFinite() ||
        !std::isfinite(s.yaw_rad) || !std::isfinite(s.yaw_rate_rad_s)) {
      ctx_.counters.increment(rejected::setpoint_nonfinite);
      unsigned long long more = 0;
      if (setpoint_warnings_.allow(&more)) log::warn("setpoint with a non-finite field dropped (and ", more, " more since the last warning)");
      return;
    }
    std::uint64_t px4_now;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      proof_.on_setpoint(steady_.now_ns());
      px4_now = time_sync_.to_px4_us(ctx_.clock.now_ns());
    }
    trajectory_writer_.write(trajectory_setpoint(to_ned(s), px4_now));
  }

  void on_px4_odometry(const px4_msgs::msg::VehicleOdometry& m) {
    const Nanoseconds arrival = ctx_.clock.now_ns();
    std::string why;
    bool velocity_unknown = false;
    const auto e = to_enu(px4_odometry(m), &why, &velocity_unknown);
    if (!e) {
      ctx_.counters.increment(rejected::px4_odometry);
      unsigned long long more = 0;
      if (odometry_warnings_.allow(&more)) log::warn("PX4 odometry dropped: ", why, " (and ", more, " more since the last warning)");
      return;
    }
    if (velocity_unknown) ctx_.counters.increment("px4.odometry_velocity_unknown");
    Nanoseconds stamp;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const int resets = time_sync_.resets();
      time_sync_.update(m.timestamp(), arrival);
      if (time_sync_.resets() != resets) {
        ctx_.counters.increment("px4.clock_resets");
        log::warn("PX4's clock went back (a reboot?): time sync starts again");
      }
      stamp = time_sync_.to_local_ns(m.timestamp_sample() ? m.timestamp_sample() : m.timestamp());
    }
    nav_msgs::msg::Odometry o;
    o.header(msg::header(stamp, "world"));
    o.child_frame_id("body");
    auto& p = o.pose().pose();
    p.position().x(e->position_m.x());
    p.position().y(e->position_m.y());
    p.position().z(e->position_m.z());
    p.orientation().x(e->attitude.x());
    p.orientation().y(e->attitude.y());
    p.orientation().z(e->attitude.z());
    p.orientation().w(e->attitude.w());
    auto& t = o.twist().twist();
    t.linear().x(e->velocity_body_m_s.x());
    t.linear().y(e->velocity_body_m_s.y());
    t.linear().z(e->velocity_body_m_s.z());
    t.angular().x(e->angular_velocity_body_rad_s.x());
    t.angular().y(e->angular_velocity_body_rad_s.y());
    t.angular().z(e->angular_velocity_body_rad_s.z());
    odometry_writer_.write(o);
  }

  void on_status(const px4_msgs::msg::VehicleStatus& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!status_ || status_->arming_state() != m.arming_state()) {
      log::info("PX4 ", m.arming_state() == kArmingStateArmed ? "armed" : "disarmed");
      if (status_) ctx_.counters.increment("px4.arming_changes");
    }
    if (!status_ || status_->nav_state() != m.nav_state()) {
      log::info("PX4 mode ", nav_state_name(m.nav_state()), " (", static_cast<int>(m.nav_state()), ")");
      if (status_) ctx_.counters.increment("px4.mode_changes");
    }
    if (m.failsafe() && (!status_ || !status_->failsafe())) {
      log::warn("PX4 reports a fail-safe");
      ctx_.counters.increment("px4.failsafes");
    }
    status_ = m;
    status_ns_ = steady_.now_ns();
  }

  void loop() {
    const auto period = std::chrono::milliseconds(5);
    bool was_fresh = false;
    while (!stop_.load()) {
      const Nanoseconds now = steady_.now_ns();
      heartbeat_ns_.store(now);
      bool send_mode = false, send_offboard = false, send_arm = false, fresh = false;
      std::uint64_t px4_now = 0;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        fresh = proof_.fresh(now);
        send_mode = proof_.due(now);
        const auto since = proof_.fresh_since(now);
        const bool status_ok = status_ && now - status_ns_ < from_seconds(config_.status_timeout_s);
        const bool offboard = status_ok && status_->nav_state() == kNavStateOffboard;
        const bool armed = status_ok && status_->arming_state() == kArmingStateArmed;
        send_offboard = offboard_requests_.due(config_.request_offboard && !offboard, since, now);
        send_arm = arm_requests_.due(config_.request_arm && !armed, since, now);
        px4_now = time_sync_.to_px4_us(ctx_.clock.now_ns());
      }
      if (fresh != was_fresh) {
        if (fresh) log::info("setpoints flowing: proof of life on");
        else {
          log::warn("setpoints stopped: proof of life off, PX4's offboard fail-safe takes over");
          ctx_.counters.increment("px4.proof_of_life_stops");
        }
        was_fresh = fresh;
      }
      if (send_mode) mode_writer_.write(position_control_mode(px4_now));
      const CommandIds ids{config_.target_system, config_.target_component, config_.source_system, config_.source_component};
      if (send_offboard) {
        log::info("asking PX4 for offboard (DO_SET_MODE)");
        ctx_.counters.increment("px4.offboard_requests");
        command_writer_.write(vehicle_command(kCmdDoSetMode, 1, kPx4MainModeOffboard, px4_now, ids));
      }
      if (send_arm) {
        log::info("asking PX4 to arm (COMPONENT_ARM_DISARM)");
        ctx_.counters.increment("px4.arm_requests");
        command_writer_.write(vehicle_command(kCmdArmDisarm, 1, 0, px4_now, ids));
      }
      std::this_thread::sleep_for(period);
    }
  }

  BridgeConfig config_;
  service::Context& ctx_;
  SteadyClock steady_;
  mutable std::mutex mutex_;
  TimeSync time_sync_;
  ProofOfLife proof_;
  CommandScheduler offboard_requests_, arm_requests_;
  log::Throttle setpoint_warnings_, odometry_warnings_;
  std::optional<px4_msgs::msg::VehicleStatus> status_;
  Nanoseconds status_ns_ = 0;
  dds::Writer<px4_msgs::msg::TrajectorySetpoint> trajectory_writer_;
  dds::Writer<px4_msgs::msg::OffboardControlMode> mode_writer_;
  dds::Writer<px4_msgs::msg::VehicleCommand> command_writer_;
  dds::Writer<nav_msgs::msg::Odometry> odometry_writer_;
  dds::Reader<mri_msgs::msg::Setpoint> setpoint_reader_;
  dds::Reader<px4_msgs::msg::VehicleOdometry> px4_odometry_reader_;
  dds::Reader<px4_msgs::msg::VehicleStatus> status_reader_;
  std::atomic<bool> stop_{false};
  std::atomic<Nanoseconds> heartbeat_ns_{SteadyClock().now_ns()};
  std::thread loop_;
};

}  // namespace
}  // namespace mri::px4

int main(int argc, char** argv) {
  return mri::service::run<mri::px4::BridgeConfig, mri::px4::BridgeService>(argc, argv, "px4_bridge");
}
