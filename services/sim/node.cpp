// The simulated drone: quadrotor dynamics at the physics rate following control/setpoint, odometry
// at 100 Hz (optionally noisy; the true pose goes to sim/ground_truth), and a depth camera ray-cast
// against the scenario's world. When setpoints stop (deadline or liveliness), it hovers where it is,
// as a flight stack's offboard fail-safe does.
//
// With `autopilot: px4` it stands in for a PX4 autopilot instead, on PX4's own topics and layouts
// (v1.16): it takes fmu/in/trajectory_setpoint (NED) only in OFFBOARD, which it enters on a
// DO_SET_MODE command while fmu/in/offboard_control_mode keeps coming, and leaves for AUTO_LOITER
// (hold) with a fail-safe when that proof of life stops for offboard_loss_s (PX4's COM_OF_LOSS_T).
// It publishes fmu/out/vehicle_odometry (NED/FRD, PX4's clock: microseconds since it started) and
// fmu/out/vehicle_status_v1. robot/odometry then comes from the PX4 bridge.
#include <atomic>
#include <fstream>
#include <mutex>
#include <random>
#include <thread>

#include "bridge_config.hpp"
#include "config/vector3.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "log/log.hpp"
#include "msg/stamp.hpp"
#include "px4_stand_in.hpp"
#include "px4_wire.hpp"
#include "quadrotor.hpp"
#include "scenario.hpp"
#include "service/runner.hpp"
#include "sim_wire.hpp"

namespace mri::sim {
namespace {

namespace topics = dds::topics;
using Eigen::Vector3d;

struct SimConfig {
  std::string scenario;
  World world;
  DroneStart start;
  double physics_rate_hz = 500;
  double odometry_rate_hz = 100;
  double camera_rate_hz = 15;
  // A stereo camera returns depth out to about 10 m; the mapping service marks hits to its own
  // max_range_m (4 m) and clears free space along the rest, so open space ahead is observed too.
  DepthCameraParams camera = [] {
    DepthCameraParams c;
    c.max_range_m = 10.0;
    return c;
  }();
  Vector3d camera_offset_m{0.1, 0, 0};
  double camera_pitch_rad = 0.1;  // down
  double setpoint_timeout_s = 0.2;
  // A file the vehicle writes a line "setpoint stamp ns,received ns" to for each control/setpoint it
  // takes (the shared clock): the last hop of the report's pull chain. Empty: none.
  std::string setpoint_trace;
  double robot_radius_m = 0.2;
  double odometry_noise_m = 0;      // sigma of white noise on robot/odometry's position (sim/ground_truth has none)
  double odometry_noise_m_s = 0;    // ... and on its velocity
  QuadrotorParams quadrotor;
  // mri: the pipeline's topics; px4: a stand-in PX4 autopilot on PX4's topics (see the top).
  std::string autopilot = "mri";
  std::string px4_namespace;
  double px4_offboard_loss_s = 1.0;  // PX4's COM_OF_LOSS_T
  bool px4_start_armed = true;       // the pilot armed and took off; the drone holds (AUTO_LOITER).
                                     // false: disarmed, motors off (start it on the ground)

  void load(config::Node n) {
    n.read("scenario", scenario);
    if (!scenario.empty()) {
      // A scenario has sections for other processes too; only `world` and `drone` are read (and
      // checked key by key) here.
      config::Node file = config::Node::load_file(scenario);
      config::Node w = file.child("world");
      load_world(w, world);
      w.finish();
      config::Node d = file.child("drone");
      load_drone(d, start);
      d.finish();
    }
    n.read("physics_rate_hz", physics_rate_hz, 100.0, 5000.0);
    n.read("odometry_rate_hz", odometry_rate_hz, 1.0, 1000.0);
    n.read("camera_rate_hz", camera_rate_hz, 0.0, 60.0);
    n.read("setpoint_timeout_s", setpoint_timeout_s, 0.01, 10.0);
    n.read("setpoint_trace", setpoint_trace);
    n.read("robot_radius_m", robot_radius_m, 0.0, 5.0);
    n.read("odometry_noise_m", odometry_noise_m, 0.0, 1.0);
    n.read("odometry_noise_m_s", odometry_noise_m_s, 0.0, 10.0);
    n.read_choice("autopilot", autopilot, {"mri", "px4"});
    n.read("px4_namespace", px4_namespace);
    config::require(px4_namespace.empty() || (px4_namespace.size() > 1 && px4_namespace[0] == '/' && px4_namespace.back() != '/'), n,
                    "px4_namespace", "must be empty or a namespace such as /px4_1, got '" + px4_namespace + "'");
    n.read("px4_offboard_loss_s", px4_offboard_loss_s, 0.1, 10.0);
    n.read("px4_start_armed", px4_start_armed);
    config::Node c = n.child("camera");
    c.read("width", camera.width, 1, 4096);
    c.read("height", camera.height, 1, 4096);
    c.read("horizontal_fov_rad", camera.horizontal_fov_rad, 0.1, 3.1);
    c.read("min_range_m", camera.min_range_m, 0.0, 100.0);
    c.read("max_range_m", camera.max_range_m, 0.1, 100.0);
    c.read("noise_at_1m_m", camera.noise_at_1m_m, 0.0, 1.0);
    c.read("dropout", camera.dropout, 0.0, 1.0);
    config::read_vector(c, "offset_m", camera_offset_m);
    c.read("pitch_rad", camera_pitch_rad, -1.6, 1.6);
    config::Node q = n.child("quadrotor");
    q.read("mass_kg", quadrotor.mass_kg, 0.05, 100.0);
    q.read("max_rotor_thrust_n", quadrotor.max_rotor_thrust_n, 0.1, 1000.0);
    config::require(4 * quadrotor.max_rotor_thrust_n > quadrotor.mass_kg * quadrotor.gravity_m_s2 * 1.1, q,
                    "max_rotor_thrust_n", "four rotors must lift the mass with some margin");
  }
};

class SimService final : public service::Service {
 public:
  SimService(const SimConfig& config, service::Context& ctx)
      : config_(config),
        ctx_(ctx),
        quad_(config.quadrotor, [&] {
          QuadrotorState s;
          s.position = config.start.position_m;
          s.attitude = Eigen::AngleAxisd(config.start.yaw_rad, Vector3d::UnitZ());
          return s;
        }()),
        truth_writer_(ctx.participant, topics::sim_ground_truth),
        points_writer_(ctx.participant, topics::robot_points) {
    hold_.position = config.start.position_m;
    hold_.yaw_rad = config.start.yaw_rad;
    if (config_.autopilot == "px4") {
      auto topic = [&](const auto& def) { return px4::px4_topic(config_.px4_namespace, def.name); };
      namespace pt = dds::px4_topics;
      Px4StandInParams sp;
      sp.start_armed = config_.px4_start_armed;
      sp.offboard_loss_s = config_.px4_offboard_loss_s;
      sp.setpoint_timeout_s = config_.setpoint_timeout_s;
      px4_.machine.emplace(sp, hold_);
      px4_.odometry_writer.emplace(ctx.participant, topic(pt::vehicle_odometry), pt::vehicle_odometry.profile);
      px4_.status_writer.emplace(ctx.participant, topic(pt::vehicle_status), pt::vehicle_status.profile);
      px4_.trajectory_reader.emplace(ctx.participant, topic(pt::trajectory_setpoint), pt::trajectory_setpoint.profile,
                                     [this](const px4_msgs::msg::TrajectorySetpoint& m, const auto&) { on_px4_setpoint(m); });
      px4_.mode_reader.emplace(ctx.participant, topic(pt::offboard_control_mode), pt::offboard_control_mode.profile,
                               [this](const px4_msgs::msg::OffboardControlMode& m, const auto&) { on_px4_mode(m); });
      px4_.command_reader.emplace(ctx.participant, topic(pt::vehicle_command), pt::vehicle_command.profile,
                                  [this](const px4_msgs::msg::VehicleCommand& m, const auto&) { on_px4_command(m); });
      log::info("standing in for PX4 at ", px4_.odometry_writer->topic_name().substr(0, px4_.odometry_writer->topic_name().rfind("/fmu/")),
                "/fmu/...: ", px4_.machine->armed() ? "armed" : "disarmed", ", AUTO_LOITER");
    } else {
      odometry_writer_.emplace(ctx.participant, topics::robot_odometry);
      // What the vehicle received and lost of the reliable control stream, reported on diagnostics:
      // the report's "no control sample lost" is judged here as well as at the recorder.
      dds::ReaderEvents events;
      events.on_sample_lost = [this](std::uint64_t total) { ctx_.counters.get("control.setpoints_lost").store(total); };
      if (!config_.setpoint_trace.empty()) {
        setpoint_trace_.open(config_.setpoint_trace, std::ios::trunc);
        if (!setpoint_trace_) log::warn("cannot write the setpoint trace ", config_.setpoint_trace, "; going on without it");
      }
      setpoint_reader_.emplace(
          ctx.participant, topics::control_setpoint,
          [this](const mri_msgs::msg::Setpoint& m, const auto&) {
            if (setpoint_trace_.is_open()) {
              const Nanoseconds received = ctx_.clock.now_ns();
              std::lock_guard<std::mutex> lock(trace_mutex_);
              setpoint_trace_ << msg::to_ns(m.header().stamp()) << "," << received << "\n";
            }
            ctx_.counters.increment("control.setpoints_received");
            on_setpoint(m);
          },
          events);
    }
    physics_ = std::thread([this] { physics_loop(); });
    if (config_.camera_rate_hz > 0) camera_ = std::thread([this] { camera_loop(); });
  }

  ~SimService() override {
    stop_.store(true);
    physics_.join();
    if (camera_.joinable()) camera_.join();
  }

  bool alive() const override { return SteadyClock().now_ns() - heartbeat_ns_.load() < static_cast<Nanoseconds>(2e9); }
  service::Health health() const override {
    std::string text = setpoint_fresh_.load() ? "following setpoints" : "hovering (no fresh setpoint)";
    if (config_.autopilot == "px4") {
      std::lock_guard<std::mutex> lock(mutex_);
      const Px4StandIn& m = *px4_.machine;
      text += std::string("; PX4 stand-in ") + (m.armed() ? "armed, " : "disarmed, ") + px4::nav_state_name(m.nav_state()) +
              (m.failsafe() ? ", FAILSAFE" : "");
    }
    return service::Health::running(text);
  }

 private:
  void on_setpoint(const mri_msgs::msg::Setpoint& m) {
    const auto sp = wire::setpoint(m);
    if (!sp.value) return ctx_.counters.increment(sp.rejected);
    std::lock_guard<std::mutex> lock(mutex_);
    setpoint_ = *sp.value;
    setpoint_ns_ = SteadyClock().now_ns();
  }

  // PX4 stand-in: the bridge's messages into the state machine of px4_stand_in.hpp.
  void on_px4_setpoint(const px4_msgs::msg::TrajectorySetpoint& m) {
    const px4::NedSetpoint ned = px4::ned_setpoint(m);
    if (!ned.position_m.allFinite() || !std::isfinite(ned.yaw_rad)) return ctx_.counters.increment(wire::rejected::px4_setpoint);
    const px4::EnuSetpoint e = px4::to_enu(ned);
    TrackingSetpoint sp;
    sp.position = e.position_m;
    sp.velocity = e.velocity_m_s;
    sp.acceleration = e.acceleration_m_s2;
    sp.yaw_rad = e.yaw_rad;
    std::lock_guard<std::mutex> lock(mutex_);
    px4_.machine->on_setpoint(sp, SteadyClock().now_ns());
  }
  void on_px4_mode(const px4_msgs::msg::OffboardControlMode& m) {
    if (!m.position()) return ctx_.counters.increment(wire::rejected::px4_control_mode);
    std::lock_guard<std::mutex> lock(mutex_);
    px4_.machine->on_control_mode(SteadyClock().now_ns());
  }
  void on_px4_command(const px4_msgs::msg::VehicleCommand& m) {
    const Px4Command c{m.command(), m.param1(), m.param2(), m.param3(), m.target_system()};
    std::lock_guard<std::mutex> lock(mutex_);
    report(px4_.machine->on_command(c, quad_.state().position, quad_.yaw(), SteadyClock().now_ns()));
  }
  // Logs and counts what the stand-in did.
  void report(Px4Event e) {
    const Px4EventReport& r = report_of(e);
    if (r.counter) ctx_.counters.increment(r.counter);
    if (!r.text) return;
    if (r.warning) log::warn("PX4 stand-in: ", r.text);
    else log::info("PX4 stand-in: ", r.text);
  }
  void hold_here() {
    hold_ = TrackingSetpoint{};
    hold_.position = quad_.state().position;
    hold_.yaw_rad = quad_.yaw();
  }

  void publish_px4(const QuadrotorState& truth, Nanoseconds now, bool status_due) {
    const auto px4_us = static_cast<std::uint64_t>((now - px4_boot_ns_) / 1000);
    QuadrotorState s = noisy(truth);
    px4::EnuOdometry e;
    e.position_m = s.position;
    e.attitude = s.attitude;
    e.velocity_body_m_s = s.attitude.conjugate() * s.velocity;
    e.angular_velocity_body_rad_s = s.angular_velocity;
    px4_.odometry_writer->write(px4::vehicle_odometry(px4::to_px4(e), px4_us, px4_us));
    truth_writer_.write(wire::odometry(truth, ctx_.clock.now_ns()));
    px4_msgs::msg::VehicleStatus st;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      Px4StandIn& m = *px4_.machine;
      if (!m.take_status_changed() && !status_due) return;
      st.arming_state(m.armed() ? px4::kArmingStateArmed : px4::kArmingStateDisarmed);
      st.nav_state(m.nav_state());
      st.nav_state_user_intention(m.nav_state());
      st.failsafe(m.failsafe());
    }
    st.timestamp(px4_us);
    st.vehicle_type(1);  // rotary wing
    st.system_id(1);
    st.component_id(1);
    st.pre_flight_checks_pass(true);
    px4_.status_writer->write(st);
  }

  void physics_loop() {
    const double dt = 1.0 / config_.physics_rate_hz;
    const int odom_every = std::max(1, static_cast<int>(std::lround(config_.physics_rate_hz / config_.odometry_rate_hz)));
    SteadyClock steady;
    Nanoseconds next = steady.now_ns();
    bool in_collision = false;
    for (long k = 0; !stop_.load(); ++k) {
      next += static_cast<Nanoseconds>(dt * 1e9);
      const Nanoseconds now = steady.now_ns();
      heartbeat_ns_.store(now);
      TrackingSetpoint sp;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        bool fresh = setpoint_ns_ > 0 && now - setpoint_ns_ < static_cast<Nanoseconds>(config_.setpoint_timeout_s * 1e9);
        bool motors_on = true;
        if (px4_.machine) {
          const Px4StandIn::Step ps = px4_.machine->step(now, dt, quad_.state().position, quad_.yaw());
          report(ps.event);
          sp = ps.setpoint;
          fresh = ps.fresh;
          motors_on = ps.motors_on;  // a disarmed PX4 spins nothing
        } else if (fresh) {
          sp = setpoint_;
        } else {
          if (setpoint_fresh_.load()) {  // setpoints just stopped: hover where the drone is
            hold_here();
            log::warn("setpoints stopped: hovering");
            ctx_.counters.increment("failsafe.hover");
          }
          sp = hold_;
        }
        setpoint_fresh_.store(fresh);
        quad_.step(motors_on ? quad_.control(sp, TrackingGains{}) : RotorThrusts{0, 0, 0, 0}, dt);
        state_ = quad_.state();
      }
      const bool hit = config_.world.distance(state_.position) < config_.robot_radius_m;
      if (hit && !in_collision) {
        ctx_.counters.increment("collisions");
        log::warn("collision at (", state_.position.x(), ", ", state_.position.y(), ", ", state_.position.z(), ")");
      }
      in_collision = hit;
      if (k % odom_every == 0) {
        if (px4_.odometry_writer) publish_px4(state_, now, k % (odom_every * 20) == 0);  // status at odometry rate / 20
        else publish_odometry(state_);
      }
      const Nanoseconds wait = next - steady.now_ns();
      if (wait > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
      else if (wait < -static_cast<Nanoseconds>(0.1e9)) next = steady.now_ns();  // fell behind: do not race
    }
  }

  QuadrotorState noisy(const QuadrotorState& truth) {
    QuadrotorState s = truth;
    if (config_.odometry_noise_m > 0 || config_.odometry_noise_m_s > 0) {
      std::normal_distribution<double> p(0, config_.odometry_noise_m), v(0, config_.odometry_noise_m_s);
      s.position += Vector3d(p(rng_), p(rng_), p(rng_));
      s.velocity += Vector3d(v(rng_), v(rng_), v(rng_));
    }
    return s;
  }

  void publish_odometry(const QuadrotorState& truth) {
    const Nanoseconds stamp = ctx_.clock.now_ns();
    truth_writer_.write(wire::odometry(truth, stamp));
    odometry_writer_->write(wire::odometry(noisy(truth), stamp));
  }

  void camera_loop() {
    const auto period = std::chrono::duration<double>(1.0 / config_.camera_rate_hz);
    unsigned frame = 0;
    while (!stop_.load()) {
      const auto t0 = std::chrono::steady_clock::now();
      QuadrotorState s;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        s = state_;
      }
      const Eigen::Isometry3d body = Eigen::Translation3d(s.position) * s.attitude;
      const Eigen::Isometry3d cam = body * Eigen::Translation3d(config_.camera_offset_m) *
                                    Eigen::AngleAxisd(config_.camera_pitch_rad, Vector3d::UnitY());
      const auto pts = render_depth(config_.world, cam, config_.camera, ++frame);
      if (pts.empty()) {  // nothing within range: no cloud (the map takes no empty clouds)
        ctx_.counters.increment("camera.empty_frames");
        std::this_thread::sleep_until(t0 + period);
        continue;
      }
      points_writer_.write(wire::camera_cloud(pts, cam, ctx_.clock.now_ns()));
      std::this_thread::sleep_until(t0 + period);
    }
  }

  // The PX4 stand-in's state machine and endpoints (empty with autopilot: mri).
  struct Px4Endpoints {
    std::optional<Px4StandIn> machine;
    std::optional<dds::Writer<px4_msgs::msg::VehicleOdometry>> odometry_writer;
    std::optional<dds::Writer<px4_msgs::msg::VehicleStatus>> status_writer;
    std::optional<dds::Reader<px4_msgs::msg::TrajectorySetpoint>> trajectory_reader;
    std::optional<dds::Reader<px4_msgs::msg::OffboardControlMode>> mode_reader;
    std::optional<dds::Reader<px4_msgs::msg::VehicleCommand>> command_reader;
  };

  SimConfig config_;
  service::Context& ctx_;
  mutable std::mutex mutex_;
  const Nanoseconds px4_boot_ns_ = SteadyClock().now_ns();
  Quadrotor quad_;
  QuadrotorState state_;
  TrackingSetpoint setpoint_, hold_;
  Nanoseconds setpoint_ns_ = 0;
  std::atomic<bool> setpoint_fresh_{false};
  std::optional<dds::Writer<nav_msgs::msg::Odometry>> odometry_writer_;
  dds::Writer<nav_msgs::msg::Odometry> truth_writer_;
  std::mt19937 rng_{7};
  dds::Writer<mri_msgs::msg::SensorCloud> points_writer_;
  std::mutex trace_mutex_;
  std::ofstream setpoint_trace_;  // guarded by trace_mutex_
  std::optional<dds::Reader<mri_msgs::msg::Setpoint>> setpoint_reader_;
  Px4Endpoints px4_;
  std::atomic<bool> stop_{false};
  std::atomic<Nanoseconds> heartbeat_ns_{SteadyClock().now_ns()};
  std::thread physics_, camera_;
};

}  // namespace
}  // namespace mri::sim

int main(int argc, char** argv) { return mri::service::run<mri::sim::SimConfig, mri::sim::SimService>(argc, argv, "sim"); }
