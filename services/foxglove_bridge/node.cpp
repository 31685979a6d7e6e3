// The Foxglove bridge: a Foxglove WebSocket server (foxglove.websocket.v1) on one side, the
// pipeline's topics on the other. Every topic is advertised with its ros2msg schema and cdr
// encoding, and its samples go to the clients that subscribe as their bytes came off the wire (raw
// readers; nothing is decoded or encoded again). A latched topic's newest sample reaches a client
// that subscribes later. Clients may publish the commands of client_publish_topics (clientPublish),
// checked against the topic's type before they go onto DDS; the server's time goes out at
// time_rate_hz.
#include <boost/asio.hpp>

#include <atomic>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "dds/raw.hpp"
#include "foxglove_config.hpp"
#include "foxglove_protocol.hpp"
#include "log/log.hpp"
#include "ros_types.hpp"
#include "service/runner.hpp"
#include "ws_server.hpp"

namespace mri::foxglove {
namespace {

namespace net = boost::asio;
using gateway::WsConnection;
using gateway::WsHandler;
using gateway::WsServer;
using gateway::WsServerParams;

namespace rejected {
inline constexpr const char* malformed_op = "rejected.malformed_op";
inline constexpr const char* unknown_op = "rejected.unknown_op";
inline constexpr const char* unknown_channel = "rejected.unknown_channel";
inline constexpr const char* not_publishable = "rejected.not_publishable";
inline constexpr const char* malformed_binary = "rejected.malformed_binary";
inline constexpr const char* malformed_cdr = "rejected.malformed_cdr";
}  // namespace rejected

struct ClientState {
  std::map<std::uint32_t, std::uint32_t> subscriptions;  // subscription id -> channel id
  std::map<std::uint32_t, std::size_t> published;        // client channel id -> index in topics_
};
using Connection = WsConnection<ClientState>;

// The raw participant's config: the service's, with its DDS Security identity.
dds::DdsConfig raw_config(dds::DdsConfig c) {
  if (c.security_identity.empty()) c.security_identity = "foxglove_bridge";
  return c;
}

class Bridge final : public service::Service, public WsHandler<ClientState> {
 public:
  Bridge(const FoxgloveConfig& config, service::Context& ctx)
      : config_(config), ctx_(ctx), time_timer_(io_),
        // Raw endpoints in a participant of their own: the service's writes diagnostics typed.
        participant_(raw_config(ctx.participant.config()), "foxglove_bridge_raw", &ctx.counters) {
    for (const dds::TopicRow& t : dds::pipeline_topics()) topics_.push_back(&t);
    subscribers_ = std::vector<std::atomic<int>>(topics_.size());
    latest_.resize(topics_.size());
    for (std::size_t i = 0; i < topics_.size(); ++i) {
      const dds::RosType* type = dds::ros_type(topics_[i]->dds_type);
      Channel c;
      c.id = static_cast<std::uint32_t>(i + 1);
      c.topic = participant_.wire_name(topics_[i]->name).substr(2);
      c.encoding = "cdr";
      c.schema_name = type ? type->ros_name : topics_[i]->dds_type;
      c.schema = type ? type->schema : "";
      channels_.push_back(c);
    }
    for (const auto& name : config.client_publish_topics)
      for (std::size_t i = 0; i < topics_.size(); ++i)
        if (name == topics_[i]->name)
          writers_[i] = std::make_unique<dds::RawWriter>(participant_, *topics_[i], participant_.writer_qos(topics_[i]->profile));
    for (std::size_t i = 0; i < topics_.size(); ++i) {
      const dds::QosProfile profile = topics_[i]->profile;
      const bool latched = profile == dds::QosProfile::command || profile == dds::QosProfile::latched;
      if (writers_.count(i)) continue;  // a topic clients publish is not read back (it would echo)
      readers_.push_back(std::make_unique<dds::RawReader>(
          participant_, *topics_[i], participant_.reader_qos(profile), [this, i, latched](const dds::RawSample& s, const auto&) {
            if (!latched && subscribers_[i].load() == 0) return;
            auto bytes = std::make_shared<const std::vector<std::uint8_t>>(s.bytes);
            const std::uint64_t t = static_cast<std::uint64_t>(ctx_.clock.now_ns());
            net::post(io_, [this, i, latched, bytes, t] { deliver(i, latched, bytes, t); });
          }));
    }
    WsServerParams p;
    p.bind_address = config.bind_address;
    p.port = config.port;
    p.max_frame_bytes = config.max_frame_bytes / 16;  // the server reads up to 16x this
    p.max_queue = config.max_queue;
    p.max_queue_bytes = config.max_queue_bytes;
    p.subprotocol = kSubprotocol;
    server_ = std::make_unique<WsServer<ClientState>>(io_, p, *this);
    port_ = server_->port();
    log::info("Foxglove WebSocket (", kSubprotocol, ") on ws://", config.bind_address, ":", port_, ", ", channels_.size(), " channels");
    server_->start();
    schedule_time();
    io_thread_ = std::thread([this] { io_.run(); });
  }

  ~Bridge() override {
    readers_.clear();
    net::post(io_, [this] {
      server_->stop();
      time_timer_.cancel();
      for (auto& c : clients_) c->close();
    });
    io_.stop();
    io_thread_.join();
  }

  service::Health health() const override {
    return service::Health::running(std::to_string(client_count_.load()) + " clients on port " + std::to_string(port_));
  }

  // ---- the WebSocket server's calls (io thread)
  ClientState new_session() override { return ClientState{}; }
  void opened(const std::shared_ptr<Connection>& c, const std::string&) override {
    clients_.insert(c);
    client_count_.store(static_cast<int>(clients_.size()));
    ctx_.counters.increment("clients.connected");
    c->send(text(server_info("mri", {"clientPublish", "time"}, std::to_string(ctx_.clock.now_ns()))));
    c->send(text(advertise(channels_)));
  }
  void closed(const std::shared_ptr<Connection>& c) override {
    for (const auto& [sub, channel] : c->subscriptions) subscribers_[channel - 1].fetch_sub(1);
    clients_.erase(c);
    client_count_.store(static_cast<int>(clients_.size()));
    ctx_.counters.increment("clients.disconnected");
  }
  void count(const char* counter) override { ctx_.counters.increment(counter); }
  void frame(const std::shared_ptr<Connection>& c, const std::string& bytes, bool binary) override {
    std::string error;
    if (binary) {
      const std::optional<ClientMessage> m = parse_client_binary(bytes, error);
      if (!m) return refuse(*c, rejected::malformed_binary, error);
      return publish(*c, *m);
    }
    const std::optional<ClientOp> op = parse_client_op(bytes, error);
    if (!op) return refuse(*c, rejected::malformed_op, error);
    switch (op->kind) {
      case ClientOp::Kind::subscribe:
        for (const Subscribe& s : op->subscriptions) subscribe(*c, s);
        return;
      case ClientOp::Kind::unsubscribe:
        for (std::uint32_t id : op->ids) {
          auto it = c->subscriptions.find(id);
          if (it == c->subscriptions.end()) continue;
          subscribers_[it->second - 1].fetch_sub(1);
          c->subscriptions.erase(it);
        }
        return;
      case ClientOp::Kind::advertise:
        for (const ClientChannel& ch : op->channels) client_advertise(*c, ch);
        return;
      case ClientOp::Kind::unadvertise:
        for (std::uint32_t id : op->ids) c->published.erase(id);
        return;
      case ClientOp::Kind::other:
        return refuse(*c, rejected::unknown_op, "op '" + op->op.substr(0, 100) + "' is not supported by this server");
    }
  }

 private:
  static std::shared_ptr<const std::string> text(std::string s) { return std::make_shared<const std::string>(std::move(s)); }
  void refuse(Connection& c, const char* counter, const std::string& message) {
    ctx_.counters.increment(counter);
    c.send(text(status(Level::error, message)));
  }

  void subscribe(Connection& c, const Subscribe& s) {
    if (s.channel_id == 0 || s.channel_id > channels_.size())
      return refuse(c, rejected::unknown_channel, "no channel " + std::to_string(s.channel_id));
    if (writers_.count(s.channel_id - 1))
      return refuse(c, rejected::unknown_channel, channels_[s.channel_id - 1].topic + " is published by clients; it is not read back");
    auto [it, added] = c.subscriptions.emplace(s.id, s.channel_id);
    if (!added) {
      if (it->second != s.channel_id) refuse(c, rejected::malformed_op, "subscription " + std::to_string(s.id) + " is in use");
      return;
    }
    subscribers_[s.channel_id - 1].fetch_add(1);
    // The newest sample of a latched topic, as a late joiner of its DDS topic gets it.
    const auto& last = latest_[s.channel_id - 1];
    if (last.bytes) c.send(std::make_shared<const std::string>(message_data(s.id, last.time_ns, last.bytes->data(), last.bytes->size())), true);
  }

  void deliver(std::size_t index, bool latched, const std::shared_ptr<const std::vector<std::uint8_t>>& bytes, std::uint64_t t) {
    if (latched) latest_[index] = Latest{bytes, t};
    const std::uint32_t channel = static_cast<std::uint32_t>(index + 1);
    for (const auto& c : clients_)
      for (const auto& [sub, ch] : c->subscriptions)
        if (ch == channel) c->send(std::make_shared<const std::string>(message_data(sub, t, bytes->data(), bytes->size())), true);
  }

  void client_advertise(Connection& c, const ClientChannel& ch) {
    const std::string ns = participant_.config().ns;
    const std::string rel = ns.size() > 1 && ch.topic.rfind(ns + "/", 0) == 0 ? ch.topic.substr(ns.size() + 1) : ch.topic;
    for (const auto& [index, writer] : writers_) {
      if (topics_[index]->name != rel) continue;
      if (ch.encoding != "cdr") return refuse(c, rejected::not_publishable, ch.topic + ": encoding must be cdr, not '" + ch.encoding + "'");
      if (!ch.schema_name.empty() && ch.schema_name != channels_[index].schema_name)
        return refuse(c, rejected::not_publishable, ch.topic + " has type " + channels_[index].schema_name + ", not " + ch.schema_name);
      c.published[ch.id] = index;
      return;
    }
    refuse(c, rejected::not_publishable, "clients may not publish '" + ch.topic.substr(0, 200) + "' (client_publish_topics)");
  }

  void publish(Connection& c, const ClientMessage& m) {
    auto it = c.published.find(m.channel_id);
    if (it == c.published.end()) return refuse(c, rejected::unknown_channel, "no advertised client channel " + std::to_string(m.channel_id));
    const dds::TopicRow& row = *topics_[it->second];
    // Only a sample of the topic's type goes onto DDS: the bytes must read as one.
    std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type(row.make_type());
    const bool ok = dds::reads_as(*type, m.payload);
    if (!ok) return refuse(c, rejected::malformed_cdr, channels_[it->second].topic + ": the bytes are not a CDR " + channels_[it->second].schema_name);
    writers_.at(it->second)->write(dds::RawSample{m.payload});
    ctx_.counters.increment("clients.published");
  }

  void schedule_time() {
    time_timer_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / config_.time_rate_hz)));
    time_timer_.async_wait([this](boost::system::error_code ec) {
      if (ec) return;
      if (!clients_.empty()) {
        auto t = std::make_shared<const std::string>(time_frame(static_cast<std::uint64_t>(ctx_.clock.now_ns())));
        for (const auto& c : clients_) c->send(t, true);
      }
      schedule_time();
    });
  }

  struct Latest {
    std::shared_ptr<const std::vector<std::uint8_t>> bytes;
    std::uint64_t time_ns = 0;
  };

  FoxgloveConfig config_;
  service::Context& ctx_;
  net::io_context io_;
  net::steady_timer time_timer_;
  dds::Participant participant_;
  std::vector<const dds::TopicRow*> topics_;
  std::vector<Channel> channels_;
  std::vector<std::atomic<int>> subscribers_;  // per channel, read by the DDS threads
  std::vector<Latest> latest_;                 // io thread
  std::map<std::size_t, std::unique_ptr<dds::RawWriter>> writers_;
  std::vector<std::unique_ptr<dds::RawReader>> readers_;
  std::unique_ptr<WsServer<ClientState>> server_;
  std::set<std::shared_ptr<Connection>> clients_;  // io thread
  std::atomic<int> client_count_{0};
  std::uint16_t port_ = 0;
  std::thread io_thread_;
};

}  // namespace
}  // namespace mri::foxglove

int main(int argc, char** argv) {
  return mri::service::run<mri::foxglove::FoxgloveConfig, mri::foxglove::Bridge>(argc, argv, "foxglove_bridge");
}
