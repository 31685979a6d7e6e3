// The scripted person: a headset client of the gateway's rosbridge WebSocket, as a headset app is. It
// co-localises SR in W, streams the hand marker and the pinch at the hand-tracking rate, the head pose,
// and the headset's spatial mapping (surface points of its surroundings, ray-cast against the
// scenario's world, in SR), and follows the scenario's script: grab, drag, release, goal, mode. It
// reads the drone's odometry and the planner's status back through the same socket. It ends with
// status 0 when the script has run, 1 when a step timed out.
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <deque>
#include <map>
#include <tuple>
#include <mutex>
#include <thread>

#include "config/vector3.hpp"
#include "dds/writer.hpp"
#include "frames.hpp"
#include "headset_sensor.hpp"
#include "log/log.hpp"
#include "mri_msgs/msg/PlannerStatus.h"
#include "msg/stamp.hpp"
#include "person_script.hpp"
#include "rosbridge.hpp"
#include "rosbridge_client.hpp"
#include "scenario.hpp"
#include "service/runner.hpp"

namespace mri::sim {
namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Json = nlohmann::json;
using Eigen::Vector3d;

struct PersonConfig {
  std::string scenario;
  std::string host = "127.0.0.1";
  int port = 9090;
  std::string token;
  double marker_rate_hz = 60;
  double pose_rate_hz = 10;
  double connect_timeout_s = 30;
  World world;
  HeadsetParams headset;
  PersonScript script;

  void load(config::Node n) {
    n.read("scenario", scenario);
    n.read("host", host);
    n.read("port", port, 1, 65535);
    n.read("token", token);
    n.read("marker_rate_hz", marker_rate_hz, 1.0, 500.0);
    n.read("pose_rate_hz", pose_rate_hz, 0.5, 100.0);
    n.read("connect_timeout_s", connect_timeout_s, 1.0, 600.0);
    int repeat = 0;  // > 0: run the script this many times, whatever the scenario says
    n.read("repeat", repeat, 0, 100000);
    if (scenario.empty()) n.fail("scenario", "the scenario file is required");
    config::Node file = config::Node::load_file(scenario);
    config::Node w = file.child("world");
    load_world(w, world);
    w.finish();
    config::Node p = file.child("person");
    load_headset(p, headset);
    script = load_script(p, repeat);
    // Only `world` and `person` are this process's; the other sections belong to the others.
    p.finish();
  }
};

// The person is a rosbridge client of its own: it writes its JSON here rather than with the gateway's
// codecs, so that what it sends checks the gateway rather than agreeing with it by construction.
Json xyz(const Vector3d& v) { return Json{{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }
Json quat(const Eigen::Quaterniond& q) { return Json{{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}; }

class Person final : public service::Service {
 public:
  Person(const PersonConfig& config, service::Context& ctx)
      : config_(config),
        ctx_(ctx),
        player_(config.script),
        timer_(io_),
        connect_timer_(io_),
        link_timer_(io_),
        events_(ctx.participant, dds::topics::sim_events) {
    const std::string ns = ctx.participant.config().ns == "/" ? "" : ctx.participant.config().ns;
    ns_ = ns;
    log::info("script of ", player_.step_count(), " steps; gateway ws://", config_.host, ":", config_.port);
    connect_deadline_ = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                              std::chrono::duration<double>(config_.connect_timeout_s));
    connect();
    io_thread_ = std::thread([this] { io_.run(); });
  }

  ~Person() override {
    net::post(io_, [this] {
      closing_ = true;
      timer_.cancel();
      connect_timer_.cancel();
      link_timer_.cancel();
      client_.close();
    });
    io_thread_.join();
  }

  std::optional<int> finished() const override {
    const int s = status_.load();
    return s < 0 ? std::nullopt : std::optional<int>(s);
  }
  service::Health health() const override {
    return service::Health::running("step " + std::to_string(step_.load() + 1) + " of " + std::to_string(player_.step_count()));
  }

 private:
  std::string topic(const char* rel) const { return ns_ + "/" + rel; }

  void connect() {
    client_.open(config_.host, config_.port, config_.token, [this](const std::string& error) {
      if (!error.empty()) return retry(error);
      on_open();
    });
  }

  void retry(const std::string& why) {
    if (closing_) return;
    if (std::chrono::steady_clock::now() > connect_deadline_) {
      log::error("cannot reach the gateway (", why, ")");
      status_.store(2);
      return;
    }
    log::debug("gateway not reachable yet (", why, "); retrying");
    client_.drop();
    connect_timer_.expires_after(std::chrono::milliseconds(250));
    connect_timer_.async_wait([this](beast::error_code e) {
      if (!e) connect();
    });
  }

  void on_open() {
    connected_ = true;
    if (started_) {
      log::info("reconnected to the gateway");
      ctx_.counters.increment("link.reconnects");
      event("link_up", "the headset's link is back");
    } else {
      log::info("connected to the gateway");
    }
    send(Json{{"op", "subscribe"}, {"topic", topic("robot/odometry")}, {"type", "nav_msgs/Odometry"}, {"throttle_rate", 10}});
    send(Json{{"op", "subscribe"}, {"topic", topic("planning/status")}, {"type", "mri_msgs/PlannerStatus"}});
    send(Json{{"op", "subscribe"}, {"topic", topic("planning/path")}, {"type", "nav_msgs/Path"}});
    // The shared map, as the headset renders it: the whole set first, then what changed.
    send(Json{{"op", "subscribe"}, {"topic", topic("map/voxels")}, {"type", "sensor_msgs/PointCloud2"}});
    // Co-localisation: where this headset's SR sits in W.
    const Eigen::Quaterniond q(config_.headset.sr_to_world.linear());
    send(Json{{"op", "publish"},
              {"topic", topic("headset/colocalization")},
              {"msg", {{"header", {{"frame_id", "world"}}}, {"pose", {{"position", xyz(config_.headset.sr_to_world.translation())}, {"orientation", quat(q)}}}}}});
    read();
    if (started_) return;  // the script goes on where it is
    started_ = true;
    start_ = std::chrono::steady_clock::now();
    tick();
  }

  void event(const std::string& kind, const std::string& text) {
    mri_msgs::msg::SimEvent e;
    e.header().stamp(msg::to_time(ctx_.clock.now_ns()));
    e.kind(kind);
    e.text(text);
    events_.write(e);
  }

  // The link drops as a radio link does: the socket goes away without a close handshake; the
  // gateway notices when TCP does. The person reconnects after `down_s`.
  void drop_link(double down_s) {
    log::info("dropping the headset's link for ", down_s, " s");
    event("link_down", "the headset's link drops for " + std::to_string(down_s) + " s");
    ctx_.counters.increment("link.drops");
    link_down_ = true;
    connected_ = false;
    client_.drop();
    link_timer_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(down_s)));
    link_timer_.async_wait([this](beast::error_code e) {
      if (e || closing_) return;
      link_down_ = false;
      reconnect();
    });
  }
  // A fresh connection a moment later, once the old socket's pending operations have completed.
  void reconnect() {
    connect_deadline_ = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                               std::chrono::duration<double>(config_.connect_timeout_s));
    connect_timer_.expires_after(std::chrono::milliseconds(100));
    connect_timer_.async_wait([this](beast::error_code e) {
      if (!e && !closing_) connect();
    });
  }

  void read() {
    client_.read([this](const std::string& text) { on_message(text); },
                 [this](const std::string& why) {
                   connected_ = false;
                   if (closing_ || status_.load() >= 0 || link_down_) return;  // ours, or a drop the script asked for
                   log::warn("the gateway's connection was lost (", why, "); reconnecting");
                   ctx_.counters.increment("link.lost");
                   event("link_down", "the gateway's connection was lost");
                   reconnect();
                 });
  }

  void on_message(const std::string& text) {
    const Json j = Json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.is_object()) return;
    const std::string op = j.value("op", "");
    if (op == "status" && j.value("level", "") == "error") {
      log::warn("gateway refused a message: ", j.value("msg", ""));
      ctx_.counters.increment("gateway.refused");
      return;
    }
    if (op != "publish" || !j.contains("msg")) return;
    const std::string t = j.value("topic", "");
    const Json& m = j["msg"];
    try {
      if (t == topic("robot/odometry")) {
        const Json& p = m.at("pose").at("pose").at("position");
        drone_ = Vector3d(p.at("x").get<double>(), p.at("y").get<double>(), p.at("z").get<double>());
      } else if (t == topic("map/voxels")) {
        on_voxels(m);
      } else if (t == topic("planning/path")) {
        std::vector<Vector3d> path;
        for (const Json& ps : m.at("poses")) {
          const Json& p = ps.at("pose").at("position");
          path.emplace_back(p.at("x").get<double>(), p.at("y").get<double>(), p.at("z").get<double>());
        }
        path_ = std::move(path);
      } else if (t == topic("planning/status")) {
        const Json& g = m.at("goal");
        const Vector3d goal(g.at("x").get<double>(), g.at("y").get<double>(), g.at("z").get<double>());
        if (m.at("state").get<int>() == mri_msgs::msg::PlannerStatus_Constants::STATE_REACHED && goal_placed_ && (goal - goal_).norm() < 0.05) goal_reached_ = true;
      }
    } catch (const Json::exception&) {
      ctx_.counters.increment("gateway.unreadable");
    }
  }

  // x, y, z float32 and a uint32 source per voxel; source 0 removes the voxel.
  void on_voxels(const Json& m) {
    std::vector<std::uint8_t> data;
    const std::size_t n = m.at("width").get<std::size_t>();
    if (m.at("point_step").get<std::size_t>() != 16 || !gateway::base64_decode(m.at("data").get<std::string>(), data) || data.size() != 16 * n) {
      ctx_.counters.increment("gateway.unreadable");
      return;
    }
    for (std::size_t i = 0; i < n; ++i) {
      float xyz[3];
      std::uint32_t source;
      std::memcpy(xyz, &data[16 * i], 12);
      std::memcpy(&source, &data[16 * i + 12], 4);
      const auto key = std::make_tuple(std::lround(xyz[0] * 1000), std::lround(xyz[1] * 1000), std::lround(xyz[2] * 1000));
      if (source == 0) map_.erase(key);
      else map_[key] = source;
    }
  }

  std::size_t headset_voxels() const {
    std::size_t n = 0;
    for (const auto& [key, source] : map_) n += (source & 2u) != 0;
    return n;
  }

  void send(const Json& j) {
    if (!connected_) {  // the link is down: what the headset sends now is lost, as over a radio
      ctx_.counters.increment("link.lost_messages");
      return;
    }
    client_.send(j.dump());
  }

  // A stamp as a headset's app gives it: its own clock (here the person's), sec and nanosec.
  static Json stamp_json(Nanoseconds t_ns) {
    return {{"sec", t_ns / 1000000000}, {"nanosec", t_ns % 1000000000}};
  }
  void publish_pose(const std::string& rel, const Vector3d& world_position, const Eigen::Quaterniond& world_orientation) {
    const Eigen::Isometry3d in_sr = sensor_.to_sr(Eigen::Translation3d(world_position) * world_orientation);
    const Vector3d p = in_sr.translation();
    const Eigen::Quaterniond q(in_sr.linear());
    send(Json{{"op", "publish"},
              {"topic", topic(rel.c_str())},
              {"msg", {{"header", {{"frame_id", "sr"}, {"stamp", stamp_json(ctx_.clock.now_ns())}}},
                       {"pose", {{"position", xyz(p)}, {"orientation", quat(q)}}}}}});
  }

  void publish_spatial_points(double t) {
    const std::vector<std::uint8_t> bytes = sensor_.spatial_points_sr(config_.world, t, ++spatial_frame_);
    if (bytes.empty()) return;  // nothing in range to report
    const std::size_t points = bytes.size() / 12;
    send(Json{{"op", "publish"},
              {"topic", topic("headset/spatial_points")},
              {"msg",
               {{"header", {{"frame_id", "sr"}}},
                {"width", points},
                {"height", 1},
                {"point_step", 12},
                {"data", gateway::base64_encode(bytes.data(), bytes.size())}}}});
    ctx_.counters.increment("spatial_points.sent");
  }

  void tick() {
    if (closing_ || status_.load() >= 0) return;
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    PersonInputs in;
    in.t_s = t;
    in.drone_position = drone_;
    in.goal_reached = goal_reached_;
    in.path = path_;
    const PersonOutput out = player_.update(in);
    if (out.started_step && *out.started_step < player_.step_count()) {
      const ScriptStep& step = config_.script.steps[*out.started_step];
      log::info("t = ", std::round(t * 10) / 10, " s: step ", *out.started_step + 1, "/", player_.step_count(), " ", step.describe());
      event("step", step.label.empty() ? step.describe() : step.label);
    }
    step_.store(player_.step_index());
    for (const ScriptStep* a : out.actions) act(*a);
    if (out.marker_valid) {
      publish_pose("headset/marker", out.marker, Eigen::Quaterniond::Identity());
      if (out.pinch != pinch_sent_ || t - pinch_sent_s_ > 1.0) {
        send(Json{{"op", "publish"}, {"topic", topic("headset/pinch")}, {"msg", {{"data", out.pinch}}}});
        pinch_sent_ = out.pinch;
        pinch_sent_s_ = t;
      }
    }
    if (t >= next_pose_s_) {
      const Eigen::Isometry3d head = sensor_.head_pose(t);
      publish_pose("headset/pose", head.translation(), Eigen::Quaterniond(head.linear()));
      next_pose_s_ = t + 1.0 / config_.pose_rate_hz;
    }
    if (config_.headset.spatial_rate_hz > 0 && t >= next_spatial_s_) {
      publish_spatial_points(t);
      next_spatial_s_ = t + 1.0 / config_.headset.spatial_rate_hz;
    }
    if (!drone_ && t >= next_waiting_s_) {
      // The script waits for the drone's first odometry; say so, or a stalled link looks like a hang.
      log::warn("t = ", std::round(t), " s: no odometry of the drone from the gateway yet; the script waits for it");
      next_waiting_s_ = t + 5.0;
    }
    if (drone_ && t >= next_progress_s_) {
      log::info("t = ", std::round(t), " s: drone at (", std::round(drone_->x() * 100) / 100, ", ",
                std::round(drone_->y() * 100) / 100, ", ", std::round(drone_->z() * 100) / 100, "), map: ", map_.size(), " voxels (", headset_voxels(), " seen by the headset)");
      next_progress_s_ = t + 5.0;
    }
    if (!out.failure.empty()) {
      log::error(out.failure);
      return finish(1);
    }
    if (out.done) {
      log::info("script done after ", std::round(t * 10) / 10, " s");
      return finish(0);
    }
    timer_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / config_.marker_rate_hz)));
    timer_.async_wait([this](beast::error_code ec) {
      if (!ec) tick();
    });
  }

  void act(const ScriptStep& s) {
    switch (s.kind) {
      case ScriptStep::Kind::goal:
        goal_ = s.vector;
        goal_placed_ = true;
        goal_reached_ = false;
        publish_pose("headset/goal", s.vector, Eigen::Quaterniond::Identity());
        break;
      case ScriptStep::Kind::mode:
        send(Json{{"op", "publish"}, {"topic", topic("headset/mode")}, {"msg", {{"mode", s.mode}, {"damping_function", s.damping_function}}}});
        break;
      case ScriptStep::Kind::cancel_goal:
        goal_placed_ = false;
        send(Json{{"op", "publish"}, {"topic", topic("headset/cancel_goal")}, {"msg", Json::object()}});
        break;
      case ScriptStep::Kind::clear_map:
        send(Json{{"op", "publish"}, {"topic", topic("headset/clear_map")}, {"msg", Json::object()}});
        break;
      case ScriptStep::Kind::disconnect:
        drop_link(s.duration_s);
        break;
      default: break;
    }
  }

  // Lets the queued messages go out, then closes the socket and reports the status.
  void finish(int status) {
    auto wait = std::make_shared<net::steady_timer>(io_);
    wait->expires_after(std::chrono::milliseconds(300));
    wait->async_wait([this, wait, status](beast::error_code) {
      closing_ = true;
      client_.close();
      status_.store(status);
    });
  }

  PersonConfig config_;
  service::Context& ctx_;
  ScriptPlayer player_;
  std::string ns_;
  HeadsetSensor sensor_{config_.headset};
  net::io_context io_;
  net::steady_timer timer_, connect_timer_, link_timer_;
  dds::Writer<mri_msgs::msg::SimEvent> events_;
  bool connected_ = false, started_ = false, link_down_ = false;
  RosbridgeClient client_{io_};
  std::thread io_thread_;
  std::chrono::steady_clock::time_point start_, connect_deadline_;
  bool closing_ = false;
  std::atomic<int> status_{-1};
  std::atomic<std::size_t> step_{0};
  // io thread only
  std::optional<Vector3d> drone_;
  std::vector<Vector3d> path_;
  std::map<std::tuple<long, long, long>, std::uint32_t> map_;  // the shared map as received
  Vector3d goal_ = Vector3d::Zero();
  bool goal_placed_ = false, goal_reached_ = false;
  bool pinch_sent_ = false;
  double pinch_sent_s_ = -1e9, next_pose_s_ = 0, next_spatial_s_ = 0, next_progress_s_ = 0, next_waiting_s_ = 5.0;
  unsigned spatial_frame_ = 0;
};

}  // namespace
}  // namespace mri::sim

int main(int argc, char** argv) { return mri::service::run<mri::sim::PersonConfig, mri::sim::Person>(argc, argv, "person"); }
