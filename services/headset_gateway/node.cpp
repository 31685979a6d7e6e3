// The headset gateway: a rosbridge v2 server over WebSocket on one side, a DDS participant on the
// other. Headset input (marker, pinch, goal, mode, clear-map, spatial points) goes into W and onto
// DDS; the drone's pose, path, controller state, planner status, map voxels and diagnostics go out to
// the clients that subscribe, throttled per client, through bounded per-client queues.
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>

#include <atomic>
#include <condition_variable>
#include <cmath>
#include <limits>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <unordered_map>
#include <thread>

#include "dds/reader.hpp"
#include "force_source.hpp"
#include "dds/writer.hpp"
#include "frames.hpp"
#include "gateway_config.hpp"
#include "gateway_wire.hpp"
#include "log/log.hpp"
#include "msg/cloud.hpp"
#include "msg/stamp.hpp"
#include "auth.hpp"
#include "headset_messages.hpp"
#include "outgoing.hpp"
#include "rejections.hpp"
#include "rosapi.hpp"
#include "rosbridge.hpp"
#include "service/runner.hpp"
#include "subscriptions.hpp"
#include "voxel_stream.hpp"
#include "ws_server.hpp"

namespace mri::gateway {
namespace {

namespace beast = boost::beast;
namespace net = boost::asio;
namespace topics = dds::topics;
using Eigen::Vector3d;

// ------------------------------------------------------------------------------------ JSON <-> messages

using wire::OutFrame;
using wire::vec;

using wire::VoxelSet;

// What the gateway keeps per stream: messages held back by throttle_rate and queue_length, and, for
// map/voxels, the voxels the client holds (its frames are built on the encoder thread: a full map is
// tens of milliseconds of work that would hold back the markers arriving meanwhile).
struct StreamState {
  HeldBack<std::shared_ptr<Outgoing>> held;
  std::shared_ptr<VoxelStream> voxels = std::make_shared<VoxelStream>();
};
using GatewayStream = Stream<StreamState>;

// The newest message of a latched topic, and how to build it again in another frame.
struct Latched {
  std::shared_ptr<Outgoing> out;
  std::function<Json(const OutFrame&)> make;
};

// Subscribers of one output topic, read by the DDS threads: the set of topics is fixed at start.
struct TopicCount {
  std::atomic<int> world{0}, sr{0}, raw{0};
};

// ------------------------------------------------------------------------------------ one client

// What the gateway keeps per client; the connection (ws_server.hpp) is one of these.
struct ClientState {
  bool authenticated = false;
  int level = 1;  // status messages up to this level reach the client (rosbridge's default: error)
  RateLimiter limiter;
  StampSync marker_stamps;  // this client's marker stamps onto the gateway's clock
  Defragmenter fragments;
  std::set<std::string> warned_defaults;  // topics whose partial messages were reported once
};
using ClientConnection = WsConnection<ClientState>;

// ------------------------------------------------------------------------------------ the service

class Gateway final : public service::Service, public WsHandler<ClientState> {
 public:
  Gateway(const GatewayConfig& config, service::Context& ctx)
      : config_(config),
        ctx_(ctx),
        flush_timer_(io_),
        subscriptions_(config.max_subscriptions),
        force_writer_(ctx.participant, topics::headset_force),
        goal_writer_(ctx.participant, topics::planning_goal),
        mode_writer_(ctx.participant, topics::control_mode),
        map_command_writer_(ctx.participant, topics::map_command),
        points_writer_(ctx.participant, topics::headset_points),
        force_(ForceSourceParams{config.marker_filter, config.user_force, config.marker_timeout_s}),
        pacer_(config.force_rate_hz, config.force_max_rate_hz) {
    frames_.sr_to_world = Eigen::Translation3d(config.sr_translation_m) * Eigen::AngleAxisd(config.sr_yaw_rad, Vector3d::UnitZ());
    world_to_sr_.world_to_out = frames_.sr_to_world.inverse();
    ns_ = ctx.participant.config().ns == "/" ? "" : ctx.participant.config().ns;
    auto ros = [&](const char* rel) { return ns_ + "/" + rel; };
    // What a client may publish (with whether its DDS topic keeps the last sample for late joiners),
    // and what goes out: the table of bridged topics.
    for (const wire::BridgedTopic& t : wire::kBridgedTopics) {
      if (t.direction == wire::Direction::in) {
        inputs_[ros(t.name)] = t.ros_type;
        input_rows_[ros(t.name)] = &t;
        if (t.latched) latched_inputs_.insert(ros(t.name));
      } else {
        outputs_[ros(t.name)] = t.ros_type;
      }
    }
    voxels_topic_ = ros("map/voxels");
    for (const auto& [name, type] : outputs_) counts_[name];  // the map's keys never change after this
    make_readers(ros);

    WsServerParams server;
    server.bind_address = config.bind_address;
    server.port = config.port;
    server.max_frame_bytes = config.max_frame_bytes;
    server.max_queue = config.max_queue;
    server.max_queue_bytes = config.max_queue_bytes;
    server.web_root = config.web_root;
    server_ = std::make_unique<WsServer<ClientState>>(io_, server, *this);
    port_ = server_->port();
    log::info("rosbridge v2 on ws://", config.bind_address, ":", port_, config.token.empty() ? "" : " (token required)");
    server_->start();
    io_thread_ = std::thread([this] { io_.run(); });
    encode_thread_ = std::thread([this] { encode_io_.run(); });
    force_thread_ = std::thread([this] { force_loop(); });
  }

  ~Gateway() override {
    // The DDS readers go first: their callbacks use members declared after them (the marker filter,
    // the set of nodes seen on diagnostics), which would otherwise be gone while a last sample, such
    // as a stopping peer's final status, is still being handled.
    readers_.clear();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_.store(true);
    }
    force_wake_.notify_one();
    net::post(io_, [this] {
      server_->stop();
      flush_timer_.cancel();
      for (auto& s : connections_) s->close();
    });
    force_thread_.join();
    encode_work_.reset();  // the encoder finishes what it holds; its frames go nowhere once io stops
    encode_thread_.join();
    io_.stop();
    io_thread_.join();
  }

  bool alive() const override { return SteadyClock().now_ns() - heartbeat_ns_.load() < static_cast<Nanoseconds>(5e9); }
  service::Health health() const override { return service::Health::running(std::to_string(clients_.load()) + " clients on port " + std::to_string(port_)); }

  // ---- the WebSocket server's calls (io thread)
  void opened(const std::shared_ptr<ClientConnection>& s, const std::string& target) override {
    s->authenticated = config_.token.empty() || query_authenticates(target, config_.token);
    s->on_idle = [this, id = s->id()] { resync_voxels(id); };
    connections_.insert(s);
    by_id_[s->id()] = s;
    clients_.store(static_cast<int>(connections_.size()));
    ctx_.counters.increment("clients.connected");
  }
  void closed(const std::shared_ptr<ClientConnection>& s) override {
    connections_.erase(s);
    by_id_.erase(s->id());
    clients_.store(static_cast<int>(connections_.size()));
    subscriptions_.remove_client(s->id());
    for (const auto& [topic, type] : outputs_) recount(topic);
    if (connections_.empty()) {
      std::lock_guard<std::mutex> lock(mutex_);
      force_.reset();  // no headset: no force (the admittance holds on the missing force)
    }
    ctx_.counters.increment("clients.disconnected");
  }

  ClientState new_session() override {
    return ClientState{false, 1, RateLimiter(config_.max_messages_per_s, config_.max_messages_per_s), StampSync(config_.marker_stamps),
                       Defragmenter(config_.max_frame_bytes), {}};
  }
  void count(const char* counter) override { ctx_.counters.increment(counter); }
  void frame(const std::shared_ptr<ClientConnection>& s, const std::string& bytes, bool binary) override { handle_frame(s, bytes, binary); }

  // A text frame, or a binary one holding JSON or CBOR.
  void handle_frame(const std::shared_ptr<ClientConnection>& s, const std::string& bytes, bool binary) {
    heartbeat_ns_.store(SteadyClock().now_ns());
    const double now = SteadyClock().now_ns() * 1e-9;
    if (!s->limiter.allow(now)) {
      ctx_.counters.increment(rejected::rate_limited);
      return status(s, "warning", "rate limit exceeded; message dropped", Json());
    }
    ProtocolError e;
    std::optional<ClientOp> op;
    const auto first = bytes.find_first_not_of(" \t\r\n");
    if (!binary || (first != std::string::npos && (bytes[first] == '{' || bytes[first] == '[')))
      op = parse_op(bytes, config_.max_frame_bytes, e);
    else
      op = parse_cbor_op(bytes, config_.max_frame_bytes, e);
    if (!op) return refuse(s, e.counter, e.message, e.id);
    if (op->op == "fragment") {
      std::string whole;
      const auto r = s->fragments.add(*op, now, whole, e);
      if (r == Defragmenter::Result::refused) return refuse(s, e.counter, e.message, Json(op->id));
      if (r == Defragmenter::Result::complete) {
        ctx_.counters.increment("clients.fragmented_messages");
        ProtocolError inner;
        auto whole_op = parse_op(whole, config_.max_frame_bytes, inner);
        if (!whole_op || whole_op->op == "fragment") {
          if (whole_op) inner = {"a fragment may not hold a fragment", rejected::fragments, Json()};
          return refuse(s, inner.counter, inner.message, inner.id);
        }
        return handle(s, *whole_op);
      }
      return;
    }
    handle(s, *op);
  }

  void handle(const std::shared_ptr<ClientConnection>& s, const ClientOp& op) {
    if (!s->authenticated) {
      if (op.op == "auth") {
        std::string why;
        const bool ok = op.mac.empty() ? !config_.token.empty() && constant_time_equal(op.token, config_.token)
                                       : rosauth_valid(op, config_.token, SystemClock().now_ns() * 1e-9, config_.auth_max_skew_s, why);
        if (ok) {
          s->authenticated = true;
          return;
        }
        refuse(s, rejected::bad_token, op.mac.empty() ? "wrong token" : "rosauth refused: " + why, op.id_json);
        return s->close();
      }
      refuse(s, rejected::unauthenticated, "authenticate first (op auth with the token)", op.id_json);
      return s->close();
    }
    if (op.op == "auth") return;
    if (op.op == "set_level") {
      s->level = status_level(op.level);
      return;
    }
    if (op.op == "advertise") {
      auto it = inputs_.find(op.topic);
      if (it == inputs_.end()) return refuse(s, rejected::unknown_topic, "cannot publish to '" + op.topic + "'", op.id_json);
      if (it->second != op.type)
        return refuse(s, rejected::wrong_type, op.topic + " has type " + it->second + ", not " + op.type, op.id_json);
      if (op.latch && !latched_inputs_.count(op.topic))
        status(s, "warning", op.topic + " keeps its QoS (volatile: only the newest message counts); latch has no effect", op.id_json);
      return;
    }
    if (op.op == "unadvertise") return;
    if (op.op == "publish") return on_publish(s, op);
    if (op.op == "subscribe") return on_subscribe(s, op);
    if (op.op == "unsubscribe") {
      if (!outputs_.count(op.topic)) return status(s, "warning", "not subscribed to '" + op.topic.substr(0, 200) + "'", op.id_json);
      subscriptions_.unsubscribe(s->id(), op.topic, op.id);
      recount(op.topic);
      return;
    }
    if (op.op == "call_service") return on_service(s, op);
  }

  std::uint16_t port() const { return port_; }

 private:
  OutFrame sr_frame() const {
    std::lock_guard<std::mutex> lock(frames_mutex_);
    return world_to_sr_;
  }
  Frames frames() const {
    std::lock_guard<std::mutex> lock(frames_mutex_);
    return frames_;
  }

  void recount(const std::string& topic) {
    auto it = counts_.find(topic);
    if (it == counts_.end()) return;
    const auto c = subscriptions_.counts(topic);
    it->second.world.store(c.world);
    it->second.sr.store(c.sr);
    it->second.raw.store(c.raw);
  }

  void reply(const std::shared_ptr<ClientConnection>& s, std::string text) { s->send(std::make_shared<const std::string>(std::move(text))); }
  void status(const std::shared_ptr<ClientConnection>& s, const char* level, const std::string& message, const Json& id) {
    if (status_level(level) <= s->level) reply(s, status_message(level, message, id));
  }
  void refuse(const std::shared_ptr<ClientConnection>& s, const std::string& counter, const std::string& message, const Json& id) {
    ctx_.counters.increment(counter);
    status(s, "error", message, id);
  }

  // ---- subscriptions
  void on_subscribe(const std::shared_ptr<ClientConnection>& s, const ClientOp& op) {
    auto it = outputs_.find(op.topic);
    if (it == outputs_.end()) return refuse(s, rejected::unknown_topic, "no topic '" + op.topic.substr(0, 200) + "' to subscribe to", op.id_json);
    if (!op.type.empty() && op.type != it->second)
      return refuse(s, rejected::wrong_type, op.topic + " has type " + it->second + ", not " + op.type, op.id_json);
    SubscribeOptions o;
    o.sid = op.id;
    o.throttle_s = op.throttle_rate_ms * 1e-3;
    o.queue_length = op.queue_length;
    o.compression = op.compression;
    o.fragment_size = op.fragment_size;
    o.in_sr = op.frame == "sr";
    o.delta = op.delta;
    bool created = false;
    GatewayStream* stream = subscriptions_.subscribe(s->id(), op.topic, o, created);
    if (!stream)
      return refuse(s, rejected::too_many_subscriptions,
                    "at most " + std::to_string(config_.max_subscriptions) + " subscriptions per client", op.id_json);
    recount(op.topic);
    if (!created) return;  // the stream goes on with the merged options
    if (op.topic == voxels_topic_) {
      if (voxels_) send_voxels(*stream, voxels_);
      return;
    }
    // Latched state the client would otherwise wait for, in the frame it asked for.
    if (auto l = latched_.find(op.topic); l != latched_.end()) {
      std::shared_ptr<Outgoing> out = l->second.out;
      const int f = stream->in_sr ? 1 : 0;
      // Built now when nobody had asked for it in this frame (always so in SR: T_W^SR may have
      // changed since).
      if ((stream->in_sr || out->message[f].is_null()) && l->second.make) {
        out = std::make_shared<Outgoing>(*l->second.out);
        out->text[f] = out->cbor[f] = nullptr;
        out->message[f] = Json{{"op", "publish"}, {"topic", op.topic}, {"msg", l->second.make(stream->in_sr ? sr_frame() : OutFrame{})}};
        if (!stream->in_sr) l->second.out = out;
      }
      deliver(*s, *stream, out);
    }
  }

  // Sends one message on a stream now: as text (in fragments when asked), CBOR or CBOR of the CDR.
  // One lost fragment loses the message once.
  void deliver(ClientConnection& s, GatewayStream& stream, const std::shared_ptr<Outgoing>& out, std::function<void()> on_drop = {}) {
    StreamFrames f = stream_frames(*out, stream.in_sr, stream.params.compression, stream.params.fragment_size,
                                   out->topic + ":" + std::to_string(fragment_seq_ + 1));
    if (f.frames.empty()) return;
    if (f.frames.size() > 1) ++fragment_seq_;
    stream.last_sent_s = SteadyClock().now_ns() * 1e-9;
    if (f.frames.size() == 1) return s.send(f.frames.front(), f.binary, std::move(on_drop));
    auto dropped = std::make_shared<bool>(false);
    for (auto& frame : f.frames)
      s.send(std::move(frame), false, [dropped, on_drop] {
        if (*dropped || !on_drop) return;
        *dropped = true;
        on_drop();
      });
  }

  // The flush of streams whose throttle_rate held messages back (queue_length > 0).
  void schedule_flush() {
    double due = std::numeric_limits<double>::infinity();
    for (GatewayStream* st : subscriptions_.all()) due = std::min(due, st->payload.held.due_s(st->params, st->last_sent_s));
    if (!std::isfinite(due)) return;
    const double now = SteadyClock().now_ns() * 1e-9;
    flush_timer_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(std::max(0.0, due - now))));
    flush_timer_.async_wait([this](beast::error_code ec) {
      if (ec) return;
      const double t = SteadyClock().now_ns() * 1e-9;
      for (GatewayStream* st : subscriptions_.all()) {
        auto session = by_id_.find(st->client);
        if (session == by_id_.end()) continue;
        if (auto out = st->payload.held.take(st->params, st->last_sent_s, t)) deliver(*session->second, *st, *out);
      }
      schedule_flush();
    });
  }

  // ---- rosapi
  void on_service(const std::shared_ptr<ClientConnection>& s, const ClientOp& op) {
    RosapiView view;
    view.inputs = &inputs_;
    view.outputs = &outputs_;
    {
      std::lock_guard<std::mutex> lock(nodes_mutex_);
      for (const auto& n : nodes_) view.nodes.push_back(ns_ + "/" + n);  // the namespace, then the service
    }
    view.now_ns = ctx_.clock.now_ns();
    if (const std::optional<Json> values = rosapi_call(op.service, op.args, view))
      return reply(s, service_response(op.service, *values, true, op.id_json));
    ctx_.counters.increment(rejected::unknown_service);
    reply(s, service_response(op.service, "no service '" + op.service.substr(0, 200) + "'", false, op.id_json));
  }

  // ---- headset input
  void on_publish(const std::shared_ptr<ClientConnection>& s, const ClientOp& op_in) {
    auto row = input_rows_.find(op_in.topic);
    if (row == input_rows_.end()) return refuse(s, rejected::unknown_topic, "cannot publish to '" + op_in.topic.substr(0, 200) + "'", op_in.id_json);
    const wire::Input input = row->second->input;
    // A partial message is completed with the type's defaults, as rosbridge does; the client hears
    // of it once per topic.
    ClientOp op = op_in;
    std::vector<std::string> filled;
    complete_message(op.msg, default_message(row->second->ros_type), filled);
    if (!filled.empty()) {
      ctx_.counters.increment("headset.defaults_filled");
      if (s->warned_defaults.insert(op.topic).second) {
        std::string list;
        for (const auto& f : filled) list += (list.empty() ? "" : ", ") + f;
        status(s, "warning", op.topic + ": missing fields take their defaults: " + list, op.id_json);
      }
    }
    std::string err;
    const Json& m = op.msg;
    const std::string frame = frame_id(m);
    auto pose_in_world = [&](Vector3d& out) {
      Vector3d p;
      if (!decode_position(m, p, err)) return false;
      if (!frames().to_world(frame, p, out)) {
        err = "unknown frame_id '" + frame + "' (unity, sr or world)";
        return false;
      }
      return true;
    };
    const Json& id = op.id_json;
    switch (input) {
      case wire::Input::marker: {
        Vector3d w;
        if (!pose_in_world(w)) return refuse(s, rejected::bad_marker, err, id);
        Nanoseconds stamp = 0;
        if (!decode_stamp(m, stamp, err)) return refuse(s, rejected::bad_marker, err, id);
        // The filter takes the marker at the time it was measured (its stamp on the gateway's clock),
        // so that network jitter does not enter it as motion.
        const Nanoseconds arrival = SteadyClock().now_ns();
        Nanoseconds taken = arrival;
        const int resyncs = s->marker_stamps.resyncs();
        const StampVerdict verdict = s->marker_stamps.map(stamp, arrival, taken);
        if (s->marker_stamps.resyncs() != resyncs) {
          ctx_.counters.increment("headset.marker_clock_resync");
          log::warn("client ", s->id(), ": the headset's clock stepped; its marker stamps are synchronised again");
        }
        if (const std::optional<rejected::MarkerRefusal> r = rejected::marker_refusal(verdict)) return refuse(s, r->counter, r->message, id);
        if (verdict == StampVerdict::unstamped) ctx_.counters.increment("headset.marker_unstamped");
        {
          std::lock_guard<std::mutex> lock(mutex_);
          force_.marker(w, taken * 1e-9, arrival * 1e-9);
          pacer_.event();
          input_ns_ = ctx_.clock.now_ns();
        }
        force_wake_.notify_one();
        ctx_.counters.increment("headset.marker");
        return;
      }
      case wire::Input::pinch: {
        if (!m.contains("data") || !m["data"].is_boolean()) return refuse(s, rejected::bad_pinch, "'data' must be a boolean", id);
        {
          std::lock_guard<std::mutex> lock(mutex_);
          force_.pinch(m["data"].get<bool>());
          pacer_.event();
          input_ns_ = ctx_.clock.now_ns();
        }
        force_wake_.notify_one();
        return;
      }
      case wire::Input::goal: {
        Vector3d w;
        if (!pose_in_world(w)) return refuse(s, rejected::bad_goal, err, id);
        goal_writer_.write(wire::goal_set(++goal_id_, w, ctx_.clock.now_ns()));
        return;
      }
      case wire::Input::cancel_goal:
        goal_writer_.write(wire::goal_cancel(goal_id_, ctx_.clock.now_ns()));
        return;
      case wire::Input::mode: {
        static_assert(mri_msgs::msg::InteractionMode_Constants::DAMPING_CONFIGURED == kDampingAsConfigured);
        std::uint8_t mode = 0, fn = 0;
        if (!decode_mode(m, mode, fn, err)) return refuse(s, rejected::bad_mode, err, id);
        mode_writer_.write(wire::interaction_mode(mode, fn, ctx_.clock.now_ns()));
        return;
      }
      case wire::Input::clear_map:
        map_command_writer_.write(wire::clear_map(ctx_.clock.now_ns()));
        return;
      case wire::Input::pose:
      case wire::Input::colocalization: {
        const bool coloc = input == wire::Input::colocalization;
        if (coloc && frame != "world") return refuse(s, rejected::bad_colocalization, "T_SR^W must be given in world", id);
        Vector3d w;
        if (!pose_in_world(w)) return refuse(s, rejected::bad_pose, err, id);
        Eigen::Quaterniond q;
        bool has_orientation = false;
        if (!decode_orientation(m, q, has_orientation, err)) return refuse(s, rejected::bad_pose, err, id);
        if (coloc) {
          std::lock_guard<std::mutex> lock(frames_mutex_);
          frames_.sr_to_world = Eigen::Translation3d(w) * q;
          world_to_sr_.world_to_out = frames_.sr_to_world.inverse();
          log::info("co-localised: T_SR^W = (", w.x(), ", ", w.y(), ", ", w.z(), ")");
          ctx_.counters.increment("headset.colocalizations");
          return;
        }
        const Frames fr = frames();
        if (frame == "unity") q = unity_to_sr(q);
        if (frame != "world") q = Eigen::Quaterniond(fr.sr_to_world.linear()) * q;
        pose_writer_.write(wire::pose_in_world(w, q, ctx_.clock.now_ns()));
        std::lock_guard<std::mutex> lock(frames_mutex_);
        headset_to_world_ = Eigen::Translation3d(w) * q;
        headset_pose_ns_ = SteadyClock().now_ns();
        return;
      }
      case wire::Input::spatial_points:
        if (!on_points(m, frame, err)) return refuse(s, rejected::bad_points, err, id);
        return;
      case wire::Input::none:
        return;
    }
  }
  // Spatial-mapping points: x, y, z float32 in SR (or Unity axes) as a PointCloud2 with base64 data.
  bool on_points(const Json& m, const std::string& frame, std::string& err) {
    if (frame != "sr" && frame != "unity" && !frame.empty()) {
      err = "spatial points must be in sr or unity, not '" + frame + "'";
      return false;
    }
    std::vector<Eigen::Vector3f> points;
    if (!decode_points(m, config_.max_points, points, err)) return false;
    // With a recent headset pose the points go out in the headset's frame, so the map casts its
    // free-space rays from where the headset was; without one, in SR from SR's origin.
    const Frames fr = frames();
    Eigen::Isometry3d sensor_to_world = fr.sr_to_world;
    bool from_headset = false;
    {
      std::lock_guard<std::mutex> lock(frames_mutex_);
      if (headset_pose_ns_ > 0 && SteadyClock().now_ns() - headset_pose_ns_ < static_cast<Nanoseconds>(2e9)) {
        sensor_to_world = headset_to_world_;
        from_headset = true;
      }
    }
    const std::vector<float> xyz = points_in_sensor(points, frame == "unity", sensor_to_world.inverse() * fr.sr_to_world);
    points_writer_.write(wire::device_cloud(xyz, sensor_to_world, from_headset, ctx_.clock.now_ns()));
    ctx_.counters.increment("headset.points");
    return true;
  }

  // ---- F_usr on each marker and pinch, and at force_rate_hz between them (force_source.hpp)
  void force_loop() {
    const auto steady_s = [] { return SteadyClock().now_ns() * 1e-9; };
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_.load()) {
      heartbeat_ns_.store(SteadyClock().now_ns());
      const double now = steady_s();
      if (!pacer_.due(now)) {
        const auto wait = std::chrono::duration<double>(std::min(pacer_.next_due_s() - now, 1.0));
        force_wake_.wait_for(lock, std::chrono::duration_cast<std::chrono::steady_clock::duration>(wait));
        continue;
      }
      const ForceTick tick = force_.tick(now);
      pacer_.published(now);
      const Nanoseconds input_ns = input_ns_;
      lock.unlock();
      if (tick.went_stale) {
        ctx_.counters.increment("force.marker_stale");
        log::warn("the marker stopped coming: no force until it does");
      }
      if (tick.sample) force_writer_.write(wire::virtual_force(*tick.sample, ctx_.clock.now_ns(), input_ns));
      lock.lock();
    }
  }

  // ---- drone side out
  // One output topic of the table: its codec (wire::to_json) builds the message in a frame, once for
  // W subscribers (and latching) and once for SR subscribers, on the DDS thread.
  template <class Msg>
  void output(const std::string& ros_name, const dds::TopicDef<Msg>& def) {
    const wire::BridgedTopic* row = wire::bridged(def.name);
    if (!row || row->direction != wire::Direction::out) throw std::logic_error(std::string("not an output of the table: ") + def.name);
    const bool latched = row->latched;
    std::vector<std::string> binary_fields;
    if (row->binary_field) binary_fields.emplace_back(row->binary_field);
    TopicCount& count = counts_.at(ros_name);
    readers_.push_back(std::make_shared<dds::Reader<Msg>>(
        ctx_.participant, def, [this, ros_name, &count, latched, binary_fields](const Msg& m, const auto&) {
          // A latched topic is kept as its sample, and made into JSON only for the frames someone
          // has asked for (a mesh as JSON is large, and so is freeing it).
          const bool w = count.world.load() > 0, s = count.sr.load() > 0, raw = count.raw.load() > 0;
          if (!w && !s && !raw && !latched) return;
          std::function<Json(const OutFrame&)> make;
          if (latched) {
            auto copy = std::make_shared<const Msg>(m);
            make = [copy](const OutFrame& f) { return wire::to_json(*copy, f); };
          }
          post_out(ros_name, w ? wire::to_json(m, OutFrame{}) : Json(), s ? wire::to_json(m, sr_frame()) : Json(), latched,
                   raw ? dds::to_cdr(m) : std::vector<std::uint8_t>{}, binary_fields, std::move(make));
        }));
  }

  // Hands a message (in W and/or SR; null when nobody wants that frame) to the io thread.
  void post_out(const std::string& topic, Json in_world, Json in_sr, bool latched, std::vector<std::uint8_t> raw = {},
                std::vector<std::string> binary_fields = {}, std::function<Json(const OutFrame&)> make = {}) {
    auto out = std::make_shared<Outgoing>();
    out->topic = topic;
    out->received_ns = ctx_.clock.now_ns();
    out->raw = std::move(raw);
    out->binary_fields = std::move(binary_fields);
    if (!in_world.is_null()) out->message[0] = Json{{"op", "publish"}, {"topic", topic}, {"msg", std::move(in_world)}};
    if (!in_sr.is_null()) out->message[1] = Json{{"op", "publish"}, {"topic", topic}, {"msg", std::move(in_sr)}};
    net::post(io_, [this, topic, out, latched, make = std::move(make)] {
      if (latched) {
        Latched& l = latched_[topic];
        // The one it replaces is freed on the encoder thread: a large message takes a while.
        net::post(encode_io_, [old = std::move(l)] {});
        l = Latched{out, make};
      }
      fan_out(topic, out);
    });
  }

  void fan_out(const std::string& topic, const std::shared_ptr<Outgoing>& out) {
    const double now = SteadyClock().now_ns() * 1e-9;
    bool held = false;
    for (GatewayStream* st : subscriptions_.of_topic(topic)) {
      auto session = by_id_.find(st->client);
      if (session == by_id_.end()) continue;
      if (st->payload.held.offer(st->params, st->last_sent_s, now, out)) deliver(*session->second, *st, out);
      else held = held || st->payload.held.size() > 0;
    }
    if (held) schedule_flush();
  }

  void on_voxels(const std::shared_ptr<const VoxelSet>& set) {
    voxels_ = set;
    const double now = SteadyClock().now_ns() * 1e-9;
    for (GatewayStream* st : subscriptions_.of_topic(voxels_topic_)) {
      auto session = by_id_.find(st->client);
      if (session == by_id_.end() || now - st->last_sent_s < st->params.throttle_s) continue;
      send_voxels(*st, set);
    }
  }

  // map/voxels to one client: the whole set, or (delta) the voxels added or changed since its copy
  // plus the removed ones with source 0. PointCloud2 x, y, z float32, source uint32. The frame is
  // built and encoded on the encoder thread and sent from the io thread, in order; a map that comes
  // while the stream's last frame is still with the encoder waits, and only the newest one does. A
  // frame that is dropped from the client's full queue is undone, so that the next one carries what
  // it carried.
  void send_voxels(GatewayStream& st, const std::shared_ptr<const VoxelSet>& set) {
    const std::shared_ptr<VoxelStream> vs = st.payload.voxels;
    if (!vs->offer(set)) return;
    const OutFrame f = st.in_sr ? sr_frame() : OutFrame{};
    const bool full = !st.params.delta, in_sr = st.in_sr;
    const Compression c = st.params.compression == Compression::cbor_raw ? Compression::cbor : st.params.compression;
    const std::string topic = voxels_topic_;
    net::post(encode_io_, [this, vs, set, f, full, in_sr, c, topic] {
      std::shared_ptr<VoxelFrame> frame;
      std::shared_ptr<Outgoing> out;
      if (std::optional<VoxelFrame> built = vs->build(*set, full)) {
        frame = std::make_shared<VoxelFrame>(std::move(*built));
        // The whole set is the same message for every client that takes it whole in this frame:
        // made once per map.
        FullVoxels& cache = full_voxels_[in_sr ? 1 : 0];
        if (full && cache.set == set && cache.world_to_out.isApprox(f.world_to_out.matrix(), 0.0)) {
          out = cache.out;
        } else {
          out = voxel_outgoing(topic, *frame, set->header, f, in_sr);
          if (full) cache = FullVoxels{set, f.world_to_out.matrix(), out};
        }
        out->encoded(in_sr, c);  // the encoding too, off the io thread
      }
      net::post(io_, [this, vs, frame, out] { voxels_encoded(vs, frame, out); });
    });
  }

  // The encoder's frame, back on the io thread: to the client, if it still has the stream.
  void voxels_encoded(const std::shared_ptr<VoxelStream>& vs, const std::shared_ptr<VoxelFrame>& frame,
                      const std::shared_ptr<Outgoing>& out) {
    std::shared_ptr<const VoxelSet> next = vs->encoded();
    GatewayStream* st = nullptr;
    for (GatewayStream* x : subscriptions_.of_topic(voxels_topic_))
      if (x->payload.voxels == vs) st = x;
    if (!st) return;  // unsubscribed meanwhile
    auto session = by_id_.find(st->client);
    if (session == by_id_.end()) return;
    if (frame)
      deliver(*session->second, *st, out, [this, vs, frame] {
        ctx_.counters.increment("clients.voxel_frames_lost");
        vs->lost(*frame);
      });
    if (next) send_voxels(*st, next);
  }

  // A client whose queue drained after it lost a voxel frame gets what the frame carried, from the
  // newest map, without waiting for the map to change.
  void resync_voxels(int client) {
    if (!voxels_) return;
    if (by_id_.find(client) == by_id_.end()) return;
    for (GatewayStream* st : subscriptions_.of_topic(voxels_topic_))
      if (st->client == client && st->payload.voxels->take_resync()) send_voxels(*st, voxels_);
  }

  template <class F>
  void make_readers(F ros) {
    // Odometry also feeds F_usr's drone state.
    readers_.push_back(std::make_shared<dds::Reader<nav_msgs::msg::Odometry>>(
        ctx_.participant, topics::robot_odometry, [this, name = ros("robot/odometry")](const nav_msgs::msg::Odometry& m, const auto&) {
          const char* refused = nullptr;
          const std::optional<wire::DroneState> d = wire::decode_odometry(m, refused);
          if (!d) return ctx_.counters.increment(refused);
          {
            std::lock_guard<std::mutex> lock(mutex_);
            force_.drone(d->position_w, d->velocity_w);
          }
          const TopicCount& count = counts_.at(name);
          const bool w = count.world.load() > 0, s = count.sr.load() > 0, raw = count.raw.load() > 0;
          if (!w && !s && !raw) return;
          post_out(name, w ? wire::to_json(m, OutFrame{}) : Json(), s ? wire::to_json(m, sr_frame()) : Json(), false,
                   raw ? dds::to_cdr(m) : std::vector<std::uint8_t>{});
        }));
    output(ros("planning/path"), topics::planning_path);
    output(ros("control/state"), topics::control_state);
    output(ros("planning/status"), topics::planning_status);
    readers_.push_back(std::make_shared<dds::Reader<sensor_msgs::msg::PointCloud2>>(
        ctx_.participant, topics::map_voxels, [this](const sensor_msgs::msg::PointCloud2& m, const auto&) {
          std::optional<VoxelSet> decoded = wire::decode_voxels(m);
          if (!decoded) return ctx_.counters.increment(rejected::voxels_layout);
          auto set = std::make_shared<const VoxelSet>(std::move(*decoded));
          net::post(io_, [this, set] { on_voxels(set); });
        }));
    output(ros("map/mesh"), topics::map_mesh);
    // The services that report on diagnostics are the nodes rosapi/nodes lists.
    readers_.push_back(std::make_shared<dds::Reader<mri_msgs::msg::ServiceStatus>>(
        ctx_.participant, topics::diagnostics, [this](const mri_msgs::msg::ServiceStatus& m, const auto&) {
          const std::string& name = m.service();
          if (name.empty() || name.size() > 64) return;
          std::lock_guard<std::mutex> lock(nodes_mutex_);
          if (nodes_.size() < 64) nodes_.insert(name);
        }));
    output(ros("diagnostics"), topics::diagnostics);
    output(ros("headset/force"), topics::headset_force);
  }

  GatewayConfig config_;
  service::Context& ctx_;
  net::io_context io_;
  std::unique_ptr<WsServer<ClientState>> server_;
  net::steady_timer flush_timer_;
  std::uint16_t port_ = 0;
  std::string ns_;
  std::set<std::shared_ptr<ClientConnection>> connections_;
  std::map<int, std::shared_ptr<ClientConnection>> by_id_;
  Subscriptions<StreamState> subscriptions_;  // io thread
  std::map<std::string, TopicCount> counts_;  // per output topic; read by the DDS threads
  std::uint64_t fragment_seq_ = 0;
  OutFrame world_to_sr_;
  std::map<std::string, Latched> latched_;
  std::map<std::string, std::string> inputs_, outputs_;  // ROS name -> ROS 2 type
  std::set<std::string> latched_inputs_;                 // inputs whose DDS topic is transient local
  std::map<std::string, const wire::BridgedTopic*> input_rows_;  // ROS name -> its row
  std::string voxels_topic_;
  dds::Writer<geometry_msgs::msg::PoseStamped> pose_writer_{ctx_.participant, topics::headset_pose};
  Eigen::Isometry3d headset_to_world_ = Eigen::Isometry3d::Identity();  // guarded by frames_mutex_
  Nanoseconds headset_pose_ns_ = 0;
  mutable std::mutex frames_mutex_;  // frames_ and world_to_sr_ change on a co-localisation message
  std::shared_ptr<const VoxelSet> voxels_;  // the newest map/voxels (io thread)
  std::atomic<int> clients_{0};
  Frames frames_;
  dds::Writer<mri_msgs::msg::VirtualForce> force_writer_;
  dds::Writer<mri_msgs::msg::Goal> goal_writer_;
  dds::Writer<mri_msgs::msg::InteractionMode> mode_writer_;
  dds::Writer<mri_msgs::msg::MapCommand> map_command_writer_;
  dds::Writer<mri_msgs::msg::SensorCloud> points_writer_;
  std::vector<std::shared_ptr<void>> readers_;
  std::mutex nodes_mutex_;
  std::set<std::string> nodes_{"headset_gateway"};  // services seen on diagnostics
  std::mutex mutex_;
  ForceSource force_;  // guarded by mutex_
  Nanoseconds input_ns_ = 0;  // when the newest marker or pinch arrived (ctx_.clock), guarded by mutex_
  ForcePacer pacer_;   // guarded by mutex_
  std::condition_variable force_wake_;
  std::uint32_t goal_id_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<Nanoseconds> heartbeat_ns_{SteadyClock().now_ns()};
  // The encoder: builds map/voxels frames off the io thread (declared last, so that it is the first
  // to go; its thread is joined in the destructor).
  net::io_context encode_io_;
  struct FullVoxels {
    std::shared_ptr<const VoxelSet> set;
    Eigen::Matrix4d world_to_out = Eigen::Matrix4d::Zero();
    std::shared_ptr<Outgoing> out;
  };
  FullVoxels full_voxels_[2];  // encoder thread only: the newest whole set in W and in SR
  net::executor_work_guard<net::io_context::executor_type> encode_work_ = net::make_work_guard(encode_io_);
  std::thread io_thread_, encode_thread_, force_thread_;
};

}  // namespace
}  // namespace mri::gateway

int main(int argc, char** argv) {
  return mri::service::run<mri::gateway::GatewayConfig, mri::gateway::Gateway>(argc, argv, "headset_gateway");
}
