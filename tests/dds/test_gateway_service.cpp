// The headset gateway as a real process: rosbridge v2 over a real WebSocket on one side, real DDS on
// the other.
#include <gtest/gtest.h>
#include <signal.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <thread>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "process.hpp"
#include "rosbridge_client.hpp"

namespace md = mri::dds;
namespace topics = mri::dds::topics;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Json = nlohmann::json;
using mri::test::bin_dir;
using mri::test::eventually;
using mri::test::Process;
using mri::test::test_env;
using namespace std::chrono_literals;

namespace {
class Client {
 public:
  explicit Client(int port, const std::string& target = "/") : ws_(io_) {
    tcp::resolver resolver(io_);
    ws_.next_layer().connect(resolver.resolve("127.0.0.1", std::to_string(port)));
    ws_.handshake("127.0.0.1", target);
  }
  void send(const std::string& text) {
    bool done = false;
    ws_.text(true);
    ws_.async_write(net::buffer(text), [&](beast::error_code, std::size_t) { done = true; });
    run_until(done, std::chrono::steady_clock::now() + 10s);
  }
  void send(const Json& j) { send(j.dump()); }
  void send_binary(const std::string& bytes) {
    bool done = false;
    ws_.binary(true);
    ws_.async_write(net::buffer(bytes), [&](beast::error_code, std::size_t) { done = true; });
    run_until(done, std::chrono::steady_clock::now() + 10s);
  }
  // The next frame within the timeout, or nullopt. A read that times out stays pending, so the
  // stream stays usable and the frame it gets is the next one returned.
  std::optional<Json> receive(std::chrono::milliseconds timeout = 3s) {
    bool text = false;
    auto bytes = next_frame(timeout, text);
    if (!bytes) return std::nullopt;
    return Json::parse(*bytes, nullptr, false);
  }
  // The next frame as CBOR (a binary frame), decoded; nullopt on timeout or a text frame.
  std::optional<Json> receive_cbor(std::chrono::milliseconds timeout = 3s) {
    bool text = false;
    auto bytes = next_frame(timeout, text);
    if (!bytes || text) return std::nullopt;
    return Json::from_cbor(std::vector<std::uint8_t>(bytes->begin(), bytes->end()), true, false);
  }
  // A read ended with an error: the gateway closed the connection (not a timeout).
  bool closed() const { return closed_; }
  // Reads frames until one satisfies pred.
  template <class P>
  std::optional<Json> receive_until(P pred, std::chrono::milliseconds timeout = 5s) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      auto j = receive(std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()));
      if (j && pred(*j)) return j;
    }
    return std::nullopt;
  }

 private:
  void run_until(const bool& done, std::chrono::steady_clock::time_point end) {
    io_.restart();
    while (!done && std::chrono::steady_clock::now() < end) io_.run_one_for(std::chrono::milliseconds(20));
  }
  std::optional<std::string> next_frame(std::chrono::milliseconds timeout, bool& text) {
    if (!reading_ && !read_done_) {
      reading_ = true;
      buffer_.clear();
      ws_.async_read(buffer_, [this](beast::error_code ec, std::size_t) {
        read_ec_ = ec;
        read_done_ = true;
        reading_ = false;
      });
    }
    run_until(read_done_, std::chrono::steady_clock::now() + timeout);
    if (!read_done_) return std::nullopt;
    read_done_ = false;
    if (read_ec_) {
      closed_ = true;
      return std::nullopt;
    }
    text = ws_.got_text();
    return beast::buffers_to_string(buffer_.data());
  }
  net::io_context io_;
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  bool reading_ = false, read_done_ = false, closed_ = false;
  beast::error_code read_ec_;
};

// The gateway on a port of its own choosing (port 0), read back from its log: no race for a port
// between tests that run in parallel.
struct GatewayRig {
  int port = 0;
  std::string ns = mri::test::test_namespace();
  std::unique_ptr<Process> gateway;
  explicit GatewayRig(const std::string& extra = "") {
    const std::string cfg = ::testing::TempDir() + "gateway_" + std::to_string(::getpid()) + "_" + std::to_string(mri::test::test_domain()) + ".yaml";
    std::ofstream(cfg) << "headset_gateway:\n  port: 0\n  max_frame_bytes: 65536\n" << extra;
    gateway = std::make_unique<Process>(std::vector<std::string>{bin_dir() + "/mri_headset_gateway", "--config", cfg}, test_env());
    EXPECT_TRUE(gateway->wait_for_output("rosbridge v2 on ws://127.0.0.1:", mri::test::start_wait(20s)))
        << gateway->output() << "\nthe gateway's threads:\n" << mri::test::thread_stacks(gateway->pid());
    const std::string out = gateway->output();
    const auto at = out.find("rosbridge v2 on ws://127.0.0.1:");
    if (at != std::string::npos) port = std::stoi(out.substr(at + 31));
  }
  std::string topic(const std::string& rel) const { return ns + "/" + rel; }
};

Json pose(double x, double y, double z, const std::string& frame) {
  return {{"header", {{"frame_id", frame}}}, {"pose", {{"position", {{"x", x}, {"y", y}, {"z", z}}}, {"orientation", {{"x", 0}, {"y", 0}, {"z", 0}, {"w", 1}}}}}};
}

// A refusal: a status error, or for a service call a service_response with result false.
bool is_error(const Json& j) {
  return (j.value("op", "") == "status" && j.value("level", "") == "error") ||
         (j.value("op", "") == "service_response" && j.contains("result") && j["result"] == false);
}
}  // namespace

TEST(GatewayService, MarkerAndPinchBecomeTheForceLawGoalAndModeOnDds) {
  GatewayRig rig;
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  std::mutex mutex;
  std::optional<mri_msgs::msg::VirtualForce> force;
  std::optional<mri_msgs::msg::Goal> goal;
  std::optional<mri_msgs::msg::InteractionMode> mode;
  md::Reader<mri_msgs::msg::VirtualForce> fr(p, topics::headset_force, [&](const auto& m, const auto&) { std::lock_guard<std::mutex> l(mutex); force = m; });
  md::Reader<mri_msgs::msg::Goal> gr(p, topics::planning_goal, [&](const auto& m, const auto&) { std::lock_guard<std::mutex> l(mutex); goal = m; });
  md::Reader<mri_msgs::msg::InteractionMode> mr(p, topics::control_mode, [&](const auto& m, const auto&) { std::lock_guard<std::mutex> l(mutex); mode = m; });
  nav_msgs::msg::Odometry o;
  o.pose().pose().position().x(1.0);
  o.pose().pose().position().z(1.0);
  o.pose().pose().orientation().w(1);
  mri::test::Repeat feeder(10ms, [&] {
    odom.write(o);
  });
  Client c(rig.port);
  c.send(Json{{"op", "advertise"}, {"topic", rig.topic("headset/marker")}, {"type", "geometry_msgs/PoseStamped"}});
  c.send(Json{{"op", "publish"}, {"topic", rig.topic("headset/pinch")}, {"msg", {{"data", true}}}});
  // The marker held still 0.5 m ahead of the drone (in W): F = K_p (p_u - p) = 30 * 0.5 = 15 N along x.
  // It keeps coming, as a headset's does, until the force is on DDS (discovery of the odometry and
  // force endpoints takes its time on a busy machine) and for a second after, so that the marker
  // filter has settled.
  auto have_force = [&] { std::lock_guard<std::mutex> l(mutex); return force.has_value(); };
  const auto give_up = std::chrono::steady_clock::now() + 20s;
  std::optional<std::chrono::steady_clock::time_point> settled;
  while (std::chrono::steady_clock::now() < give_up && (!settled || std::chrono::steady_clock::now() < *settled)) {
    c.send(Json{{"op", "publish"}, {"topic", rig.topic("headset/marker")}, {"msg", pose(1.5, 0, 1, "world")}});
    std::this_thread::sleep_for(16ms);
    if (!settled && have_force()) settled = std::chrono::steady_clock::now() + 1s;
  }
  ASSERT_TRUE(have_force()) << rig.gateway->output();
  {
    std::lock_guard<std::mutex> l(mutex);
    force.reset();  // the next one, from the settled filter
  }
  c.send(Json{{"op", "publish"}, {"topic", rig.topic("headset/marker")}, {"msg", pose(1.5, 0, 1, "world")}});
  ASSERT_TRUE(eventually(have_force, 5s)) << rig.gateway->output();
  {
    std::lock_guard<std::mutex> l(mutex);
    EXPECT_NEAR(force->force().x(), 15.0, 0.3);
    EXPECT_NEAR(force->force().y(), 0.0, 0.1);
    EXPECT_TRUE(force->active());
    EXPECT_NEAR(force->marker_position().x(), 1.5, 0.01);
  }
  // Unity axes: 2 m forward, 1 m up in Unity is x = 2, z = 1 in SR (= W here).
  c.send(Json{{"op", "publish"}, {"topic", rig.topic("headset/goal")}, {"msg", pose(0, 1, 2, "unity")}});
  c.send(Json{{"op", "publish"}, {"topic", rig.topic("headset/mode")}, {"msg", {{"mode", 1}, {"damping_function", 2}}}});
  ASSERT_TRUE(eventually([&] { std::lock_guard<std::mutex> l(mutex); return goal && mode; }, 5s));
  {
    std::lock_guard<std::mutex> l(mutex);
    EXPECT_NEAR(goal->position().x(), 2.0, 1e-9);
    EXPECT_NEAR(goal->position().y(), 0.0, 1e-9);
    EXPECT_NEAR(goal->position().z(), 1.0, 1e-9);
    EXPECT_EQ(goal->action(), 1);
    EXPECT_EQ(mode->mode(), 1);
    EXPECT_EQ(mode->damping_function(), 2);
  }
  // Releasing the pinch: zero force, still published.
  c.send(Json{{"op", "publish"}, {"topic", rig.topic("headset/pinch")}, {"msg", {{"data", false}}}});
  EXPECT_TRUE(eventually([&] { std::lock_guard<std::mutex> l(mutex); return force && !force->active() && force->force().x() == 0.0; }, 5s));
  // The drone's pose reaches the headset.
  c.send(Json{{"op", "subscribe"}, {"topic", rig.topic("robot/odometry")}, {"throttle_rate", 100}});
  auto odom_msg = c.receive_until([&](const Json& j) { return j.value("topic", "") == rig.topic("robot/odometry"); });
  ASSERT_TRUE(odom_msg.has_value());
  EXPECT_NEAR((*odom_msg)["msg"]["pose"]["pose"]["position"]["x"].get<double>(), 1.0, 1e-9);
}

TEST(GatewayService, AClientThatAsksForCborGetsBinaryCborFrames) {
  GatewayRig rig;
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  Client c(rig.port);
  c.send(Json{{"op", "subscribe"}, {"topic", rig.topic("robot/odometry")}, {"compression", "cbor"}});
  std::this_thread::sleep_for(300ms);
  nav_msgs::msg::Odometry o;
  o.pose().pose().position().x(2.5);
  o.pose().pose().orientation().w(1);
  std::optional<Json> got;
  for (int i = 0; i < 50 && !got; ++i) {
    odom.write(o);
    got = c.receive_cbor(200ms);
  }
  ASSERT_TRUE(got.has_value() && !got->is_discarded());
  EXPECT_EQ((*got)["op"], "publish");
  EXPECT_EQ((*got)["msg"]["pose"]["pose"]["position"]["x"].get<double>(), 2.5);
  c.send(Json{{"op", "subscribe"}, {"topic", rig.topic("robot/odometry")}, {"compression", "png"}});
  auto r = c.receive_until([](const Json& j) { return j.value("op", "") == "status"; });
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(is_error(*r));
}

TEST(GatewayService, AClientMayAskForPositionsInSr) {
  // T_SR^W: SR sits at (1, 2, 0) in W, turned 90 degrees: W (1, 3, 1) is SR (1, 0, 1).
  GatewayRig rig("  sr_to_world: {translation_m: [1, 2, 0], yaw_rad: 1.5707963267948966}\n");
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  Client sr(rig.port), world(rig.port);
  sr.send(Json{{"op", "subscribe"}, {"topic", rig.topic("robot/odometry")}, {"frame", "sr"}});
  world.send(Json{{"op", "subscribe"}, {"topic", rig.topic("robot/odometry")}});
  std::this_thread::sleep_for(300ms);
  nav_msgs::msg::Odometry o;
  o.pose().pose().position().x(1);
  o.pose().pose().position().y(3);
  o.pose().pose().position().z(1);
  o.pose().pose().orientation().w(1);
  mri::test::Repeat feeder(20ms, [&] {
    odom.write(o);
  });
  auto in_sr = sr.receive_until([&](const Json& j) { return j.value("topic", "") == rig.topic("robot/odometry"); });
  auto in_w = world.receive_until([&](const Json& j) { return j.value("topic", "") == rig.topic("robot/odometry"); });
  feeder.stop();
  ASSERT_TRUE(in_sr && in_w);
  const auto& ps = (*in_sr)["msg"]["pose"]["pose"];
  EXPECT_NEAR(ps["position"]["x"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(ps["position"]["y"].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(ps["position"]["z"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(ps["orientation"]["z"].get<double>(), -std::sin(M_PI / 4), 1e-9);  // the drone's yaw 0 in W is -90 deg in SR
  EXPECT_NEAR((*in_w)["msg"]["pose"]["pose"]["position"]["y"].get<double>(), 3.0, 1e-9);
}

namespace {
sensor_msgs::msg::PointCloud2 voxel_cloud(const std::vector<std::array<float, 4>>& v) {
  sensor_msgs::msg::PointCloud2 pc;
  pc.header().frame_id("world");
  pc.height(1);
  pc.width(static_cast<uint32_t>(v.size()));
  pc.point_step(16);
  pc.row_step(16 * pc.width());
  pc.data().resize(16 * v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::memcpy(&pc.data()[16 * i], v[i].data(), 12);
    const uint32_t s = static_cast<uint32_t>(v[i][3]);
    std::memcpy(&pc.data()[16 * i + 12], &s, 4);
  }
  return pc;
}

// Base64 decoded here, apart from the gateway's own code.
std::vector<uint8_t> from_base64(const std::string& b64) {
  static const std::string abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<uint8_t> bytes;
  for (std::size_t i = 0; i + 3 < b64.size(); i += 4) {
    uint32_t v = 0;
    int pad = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = b64[i + k];
      v = (v << 6) | (c == '=' ? (++pad, 0u) : static_cast<uint32_t>(abc.find(c)));
    }
    bytes.push_back(static_cast<uint8_t>(v >> 16));
    if (pad < 2) bytes.push_back(static_cast<uint8_t>(v >> 8));
    if (pad < 1) bytes.push_back(static_cast<uint8_t>(v));
  }
  return bytes;
}

// (x, source) of each point of a map/voxels message.
std::vector<std::pair<float, uint32_t>> voxel_points(const Json& msg) {
  const std::vector<uint8_t> bytes = from_base64(msg["data"].get<std::string>());
  std::vector<std::pair<float, uint32_t>> out;
  for (std::size_t i = 0; i + 16 <= bytes.size(); i += 16) {
    float x;
    uint32_t s;
    std::memcpy(&x, &bytes[i], 4);
    std::memcpy(&s, &bytes[i + 12], 4);
    out.emplace_back(x, s);
  }
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

TEST(GatewayService, VoxelsGoOutAsWhatChangedSinceTheClientsLastCopy) {
  GatewayRig rig;
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<sensor_msgs::msg::PointCloud2> voxels(p, topics::map_voxels);
  voxels.write(voxel_cloud({{1, 0, 0, 1}, {2, 0, 0, 1}, {3, 0, 0, 2}}));
  std::this_thread::sleep_for(500ms);
  Client c(rig.port);
  c.send(Json{{"op", "subscribe"}, {"topic", rig.topic("map/voxels")}});
  auto first = c.receive_until([&](const Json& j) { return j.value("topic", "") == rig.topic("map/voxels"); });
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(voxel_points((*first)["msg"]), (std::vector<std::pair<float, uint32_t>>{{1, 1}, {2, 1}, {3, 2}}));
  // Voxel 2 goes, voxel 3 is now seen by both, voxel 4 is new: only those three go out.
  voxels.write(voxel_cloud({{1, 0, 0, 1}, {3, 0, 0, 3}, {4, 0, 0, 1}}));
  auto delta = c.receive_until([&](const Json& j) { return j.value("topic", "") == rig.topic("map/voxels"); });
  ASSERT_TRUE(delta.has_value());
  EXPECT_EQ(voxel_points((*delta)["msg"]), (std::vector<std::pair<float, uint32_t>>{{2, 0}, {3, 3}, {4, 1}}));
  // A client that opts out gets the whole set.
  Client whole(rig.port);
  whole.send(Json{{"op", "subscribe"}, {"topic", rig.topic("map/voxels")}, {"delta", false}});
  auto all = whole.receive_until([&](const Json& j) { return j.value("topic", "") == rig.topic("map/voxels"); });
  ASSERT_TRUE(all.has_value());
  EXPECT_EQ(voxel_points((*all)["msg"]).size(), 3u);
}

TEST(GatewayService, ACoLocalisationMessageMovesSrAndTheHeadsetPoseReachesDds) {
  GatewayRig rig;
  md::Participant p(mri::test::dds_config(), "test");
  std::mutex mutex;
  std::optional<mri_msgs::msg::Goal> goal;
  std::optional<geometry_msgs::msg::PoseStamped> head;
  md::Reader<mri_msgs::msg::Goal> gr(p, topics::planning_goal, [&](const auto& m, const auto&) { std::lock_guard<std::mutex> l(mutex); goal = m; });
  md::Reader<geometry_msgs::msg::PoseStamped> hr(p, topics::headset_pose, [&](const auto& m, const auto&) { std::lock_guard<std::mutex> l(mutex); head = m; });
  Client c(rig.port);
  // T_SR^W: SR at (1, 2, 0) in W, turned 90 degrees about z.
  Json coloc = pose(1, 2, 0, "world");
  coloc["pose"]["orientation"] = {{"x", 0}, {"y", 0}, {"z", std::sin(M_PI / 4)}, {"w", std::cos(M_PI / 4)}};
  c.send(Json{{"op", "publish"}, {"topic", rig.topic("headset/colocalization")}, {"msg", coloc}});
  std::this_thread::sleep_for(200ms);
  c.send(Json{{"op", "publish"}, {"topic", rig.topic("headset/goal")}, {"msg", pose(1, 0, 1, "sr")}});
  const auto end = std::chrono::steady_clock::now() + 3s;
  while (std::chrono::steady_clock::now() < end && !eventually([&] { std::lock_guard<std::mutex> l(mutex); return goal && head; }, 100ms))
    c.send(Json{{"op", "publish"}, {"topic", rig.topic("headset/pose")}, {"msg", pose(0, 0, 1.6, "sr")}});
  std::lock_guard<std::mutex> l(mutex);
  ASSERT_TRUE(goal && head);
  EXPECT_NEAR(goal->position().x(), 1.0, 1e-9);  // R90 (1, 0, 1) + (1, 2, 0) = (1, 3, 1)
  EXPECT_NEAR(goal->position().y(), 3.0, 1e-9);
  EXPECT_NEAR(goal->position().z(), 1.0, 1e-9);
  EXPECT_NEAR(head->pose().position().x(), 1.0, 1e-9);
  EXPECT_NEAR(head->pose().position().y(), 2.0, 1e-9);
  EXPECT_NEAR(head->pose().orientation().z(), std::sin(M_PI / 4), 1e-9);  // the headset looks along SR's x: W's +y
}

TEST(GatewayService, BadInputGetsAStatusErrorAndTheConnectionGoesOn) {
  GatewayRig rig;
  Client c(rig.port);
  const std::vector<std::string> bad = {
      "{not json",
      "[1, 2, 3]",
      R"({"op": "fly_away"})",
      R"({"topic": "/x"})",
      R"({"op": 7})",
      R"({"op": "publish", "topic": ")" + rig.topic("headset/marker") + R"(", "msg": 5})",
      R"({"op": "publish", "topic": ")" + rig.topic("headset/marker") + R"(", "msg": {"pose": {"position": {"x": "a", "y": 0, "z": 0}}}})",
      R"({"op": "publish", "topic": ")" + rig.topic("headset/marker") + R"(", "msg": {"pose": {"position": {"x": NaN, "y": 0, "z": 0}}}})",
      R"({"op": "publish", "topic": ")" + rig.topic("headset/pinch") + R"(", "msg": {"data": "yes"}})",
      R"({"op": "publish", "topic": ")" + rig.topic("headset/mode") + R"(", "msg": {"mode": 9}})",
      R"({"op": "publish", "topic": ")" + rig.topic("headset/spatial_points") + R"(", "msg": {"width": 10, "height": 1, "point_step": 12, "data": "AAAA"}})",
      R"({"op": "publish", "topic": "/elsewhere", "msg": {}})",
      R"({"op": "advertise", "topic": ")" + rig.topic("headset/marker") + R"(", "type": "std_msgs/String"})",
      R"({"op": "subscribe", "topic": "/nothing"})",
      R"({"op": "subscribe", "topic": ")" + rig.topic("robot/odometry") + R"(", "throttle_rate": -5})",
      R"({"op": "call_service", "service": "/rosapi/launch_missiles"})",
      std::string(70000, ' '),  // oversize
  };
  for (const auto& b : bad) {
    c.send(b);
    auto reply = c.receive();
    ASSERT_TRUE(reply.has_value()) << b.substr(0, 80);
    EXPECT_TRUE(is_error(*reply)) << b.substr(0, 80) << " -> " << reply->dump();
  }
  // Still serving: the topic list through rosapi.
  c.send(Json{{"op", "call_service"}, {"service", "/rosapi/topics"}, {"id", "q1"}});
  auto topics = c.receive();
  ASSERT_TRUE(topics.has_value());
  EXPECT_EQ((*topics)["op"], "service_response");
  EXPECT_EQ((*topics)["id"], "q1");
  const auto names = (*topics)["values"]["topics"];
  EXPECT_NE(std::find(names.begin(), names.end(), rig.topic("robot/odometry")), names.end());
  EXPECT_TRUE(rig.gateway->running());
}

// The rosbridge client the scripted person uses (mri_rosbridge_client), against the real gateway: it
// opens, asks rosapi for the topics, survives a dropped link by opening again, and names what failed
// when nothing listens.
TEST(GatewayService, ThePersonsRosbridgeClientTalksToTheGatewayAndOpensAgainAfterADrop) {
  GatewayRig rig;
  mri::sim::BlockingRosbridgeClient c;
  ASSERT_EQ(c.open("127.0.0.1", rig.port), "");
  auto ask_topics = [&](const std::string& id) -> std::optional<Json> {
    if (!c.send(Json{{"op", "call_service"}, {"service", "/rosapi/topics"}, {"id", id}}.dump())) return std::nullopt;
    const auto end = std::chrono::steady_clock::now() + 5s;
    while (std::chrono::steady_clock::now() < end) {
      const auto text = c.next(200ms);
      if (!text) continue;
      const Json j = Json::parse(*text, nullptr, false);
      if (j.is_object() && j.value("op", "") == "service_response" && j.value("id", "") == id) return j;
    }
    return std::nullopt;
  };
  auto first = ask_topics("t1");
  ASSERT_TRUE(first.has_value());
  const auto names = (*first)["values"]["topics"];
  EXPECT_NE(std::find(names.begin(), names.end(), rig.topic("headset/marker")), names.end());
  // A radio link's drop: no close handshake. The client is no longer open, and sends nothing.
  mri::sim::BlockingRosbridgeClient d;
  ASSERT_EQ(d.open("127.0.0.1", rig.port), "");
  d.close();
  EXPECT_FALSE(d.send("{}"));
  ASSERT_EQ(d.open("127.0.0.1", rig.port), "");  // and opens again
  c.close();
  ASSERT_EQ(c.open("127.0.0.1", rig.port), "");
  EXPECT_TRUE(ask_topics("t2").has_value());
  // Nothing listening: the error says which step failed.
  mri::sim::BlockingRosbridgeClient none;
  const std::string error = none.open("127.0.0.1", 1, "", 3s);
  EXPECT_NE(error, "");
  EXPECT_NE(error.find("connect"), std::string::npos) << error;
  EXPECT_TRUE(rig.gateway->running());
}

TEST(GatewayService, ManyClientsComeAndGoAndAStalledOneDoesNotSlowTheOthers) {
  GatewayRig rig;
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  for (int i = 0; i < 100; ++i) {
    Client c(rig.port);
    c.send(Json{{"op", "subscribe"}, {"topic", rig.topic("robot/odometry")}});
  }
  ASSERT_TRUE(rig.gateway->running());
  nav_msgs::msg::Odometry o;
  o.pose().pose().orientation().w(1);
  o.child_frame_id(std::string(2000, 'b'));  // make frames big enough to fill a stalled socket
  mri::test::Repeat feeder(5ms, [&] {
    odom.write(o);
  });
  Client stalled(rig.port);
  stalled.send(Json{{"op", "subscribe"}, {"topic", rig.topic("robot/odometry")}});  // and never reads
  Client reader(rig.port);
  reader.send(Json{{"op", "subscribe"}, {"topic", rig.topic("robot/odometry")}});
  std::this_thread::sleep_for(3s);  // the stalled client's socket and queue fill up
  int got = 0;
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < 2s)
    if (reader.receive(1s)) ++got;
  feeder.stop();
  EXPECT_GT(got, 100);  // odometry at ~200 Hz keeps flowing to the client that reads
  EXPECT_TRUE(rig.gateway->running());
}

TEST(GatewayService, ATokenIsRequiredWhenConfigured) {
  GatewayRig rig("  token: s3cret\n");
  {
    Client anonymous(rig.port);
    anonymous.send(Json{{"op", "call_service"}, {"service", "/rosapi/topics"}});
    auto r = anonymous.receive();
    ASSERT_TRUE(r.has_value());
    EXPECT_TRUE(is_error(*r));
  }
  Client with_token(rig.port, "/?token=s3cret");
  with_token.send(Json{{"op", "call_service"}, {"service", "/rosapi/topics"}});
  auto r = with_token.receive();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ((*r)["op"], "service_response");
  Client auth(rig.port);
  auth.send(Json{{"op", "auth"}, {"token", "s3cret"}});
  auth.send(Json{{"op", "call_service"}, {"service", "/rosapi/topics"}});
  r = auth.receive();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ((*r)["op"], "service_response");
}

namespace {
long rss_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}
}  // namespace

// A client that does not read while the map changes loses frames from its queue (max_queue 2 here);
// when it reads again, its copy of the voxels, built from the deltas it got, equals the map.
TEST(GatewayService, ASlowClientsCopyOfTheVoxelsEndsEqualToTheMap) {
  GatewayRig rig("  max_queue: 2\n");
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<sensor_msgs::msg::PointCloud2> voxels(p, topics::map_voxels);
  std::mutex mutex;
  long lost_frames = 0;
  md::Reader<mri_msgs::msg::ServiceStatus> diag(p, topics::diagnostics, [&](const auto& m, const auto&) {
    if (m.service() != "headset_gateway") return;
    for (const auto& c : m.counters())
      if (c.name() == "clients.voxel_frames_lost") {
        std::lock_guard<std::mutex> l(mutex);
        lost_frames = std::max<long>(lost_frames, static_cast<long>(c.value()));
      }
  });
  Client c(rig.port);
  c.send(Json{{"op", "subscribe"}, {"topic", rig.topic("map/voxels")}});
  std::this_thread::sleep_for(300ms);
  // 40 maps of up to 12 000 voxels, each differing from the last in sources and presence.
  std::mt19937 rng(7);
  std::vector<std::array<float, 4>> last;
  for (int k = 0; k < 40; ++k) {
    last.clear();
    for (int i = 0; i < 12000; ++i)
      if (rng() % 5 != 0) last.push_back({0.01f * float(i % 400), 0.01f * float(i / 400), 0.5f, float(1 + rng() % 3)});
    voxels.write(voxel_cloud(last));
    std::this_thread::sleep_for(50ms);  // the client reads nothing meanwhile
  }
  // The path under test ran: frames were lost on the way (a sanitizer build takes longer to get there).
  ASSERT_TRUE(eventually([&] { std::lock_guard<std::mutex> l(mutex); return lost_frames > 0; }, mri::test::start_wait(10s)))
      << "no voxel frame was lost";
  // Now it reads. A request's answer queues behind every frame queued before it; a second request,
  // sent when the first is answered, comes after what the gateway sends once the queue has drained.
  std::map<std::pair<int, int>, uint32_t> copy;
  auto key = [](float x, float y) { return std::make_pair(static_cast<int>(std::lround(x * 100)), static_cast<int>(std::lround(y * 100))); };
  std::this_thread::sleep_for(1s);
  c.send(Json{{"op", "call_service"}, {"service", "/rosapi/get_time"}, {"id", "end"}});
  for (;;) {
    auto j = c.receive(10s);
    ASSERT_TRUE(j.has_value());
    if (j->value("id", "") == "end") c.send(Json{{"op", "call_service"}, {"service", "/rosapi/get_time"}, {"id", "end2"}});
    if (j->value("id", "") == "end2") break;
    if (j->value("topic", "") != rig.topic("map/voxels")) continue;
    const Json& msg = (*j)["msg"];
    const std::vector<uint8_t> bytes = from_base64(msg["data"].get<std::string>());
    for (std::size_t i = 0; i + 16 <= bytes.size(); i += 16) {
      float x, y;
      uint32_t s;
      std::memcpy(&x, &bytes[i], 4);
      std::memcpy(&y, &bytes[i + 4], 4);
      std::memcpy(&s, &bytes[i + 12], 4);
      if (s == 0) copy.erase(key(x, y));
      else copy[key(x, y)] = s;
    }
  }
  std::map<std::pair<int, int>, uint32_t> truth;
  for (const auto& v : last) truth[key(v[0], v[1])] = static_cast<uint32_t>(v[3]);
  EXPECT_EQ(copy.size(), truth.size());
  EXPECT_TRUE(copy == truth);
}

// headset/force flows only while the headset streams its marker, pinched or not.
TEST(GatewayService, NoMarkerMeansNoForcePinchedOrNot) {
  GatewayRig rig;
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  std::atomic<int> forces{0};
  md::Reader<mri_msgs::msg::VirtualForce> fr(p, topics::headset_force, [&](const auto&, const auto&) { forces++; });
  nav_msgs::msg::Odometry o;
  o.pose().pose().orientation().w(1);
  mri::test::Repeat feeder(10ms, [&] { odom.write(o); });
  Client c(rig.port);
  c.send(Json{{"op", "publish"}, {"topic", rig.topic("headset/pinch")}, {"msg", {{"data", false}}}});
  auto stream = [&](std::chrono::milliseconds how_long) {
    const auto end = std::chrono::steady_clock::now() + how_long;
    while (std::chrono::steady_clock::now() < end) {
      c.send(Json{{"op", "publish"}, {"topic", rig.topic("headset/marker")}, {"msg", pose(0.3, 0, 0.8, "world")}});
      std::this_thread::sleep_for(20ms);
    }
  };
  stream(1500ms);
  ASSERT_TRUE(eventually([&] { return forces.load() > 10; }, 3s)) << "no zero force while the released marker streams";
  std::this_thread::sleep_for(600ms);  // beyond marker_timeout_s (0.25 s) and the last samples in flight
  const int at = forces.load();
  std::this_thread::sleep_for(1s);
  EXPECT_EQ(forces.load(), at) << "force without a marker";
  stream(500ms);
  EXPECT_GT(forces.load(), at);  // and it comes back with the marker
  feeder.stop();
}

// Junk that names no topic leaves nothing behind: 400 subscribes and unsubscribes of 60 KiB names,
// then a disconnect, three times over.
TEST(GatewayService, JunkTopicNamesLeaveNothingBehind) {
  GatewayRig rig;
  const std::string junk(60 * 1024, 'j');
  int rounds = 0;
  auto round = [&] {
    Client c(rig.port);
    ++rounds;
    for (int i = 0; i < 400; ++i) {
      const std::string name = "/" + std::to_string(rounds) + "/" + std::to_string(i) + junk;  // never the same twice
      c.send(Json{{"op", i % 2 ? "subscribe" : "unsubscribe"}, {"topic", name}, {"id", std::to_string(i)}});
      std::this_thread::sleep_for(6ms);  // within the rate limit of 200 messages a second
    }
    c.send(Json{{"op", "call_service"}, {"service", "/rosapi/topics"}, {"id", "done"}});
    EXPECT_TRUE(c.receive_until([](const Json& j) { return j.value("id", "") == "done"; }, 20s).has_value());
  };
  round();  // warm-up: the allocator's own pools
  std::this_thread::sleep_for(300ms);
  const long before = rss_kib(rig.gateway->pid());
  for (int k = 0; k < 3; ++k) round();
  std::this_thread::sleep_for(300ms);
  const long after = rss_kib(rig.gateway->pid());
  ASSERT_GT(before, 0);
  // 1 200 names of 60 KiB are 70 MiB; what they leave must be far below one round of them.
  EXPECT_LT(after - before, 8 * 1024) << "resident memory grew from " << before << " to " << after << " KiB";
  EXPECT_TRUE(rig.gateway->running());
}

// A frame beyond 16 times max_frame_bytes is never read into memory: the connection closes with
// 1009 (message too big); one within it is refused with a status and the connection goes on.
TEST(GatewayService, AFrameBeyondSixteenTimesTheLimitClosesTheConnection) {
  GatewayRig rig;  // max_frame_bytes 65536
  Client within(rig.port);
  within.send(std::string(2 * 65536, ' '));
  auto r = within.receive(5s);
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(is_error(*r));
  within.send(Json{{"op", "call_service"}, {"service", "/rosapi/get_time"}, {"id", "after"}});
  EXPECT_TRUE(within.receive_until([](const Json& j) { return j.value("id", "") == "after"; }).has_value());
  Client beyond(rig.port);
  beyond.send(std::string(17 * 65536, ' '));
  EXPECT_FALSE(beyond.receive(5s).has_value());
  EXPECT_TRUE(beyond.closed());  // closed, not merely silent
  EXPECT_TRUE(rig.gateway->running());
}

// Binary frames that are not CBOR, or CBOR that claims a map of 2^61 entries (which makes
// nlohmann's decoder throw even when told not to), get a status error; the gateway goes on.
TEST(GatewayService, GarbageInBinaryFramesGetsAnErrorAndTheGatewayGoesOn) {
  GatewayRig rig;
  Client c(rig.port);
  const std::string huge_map("\xbb\x22\x65\x65\x6c\x65\x6c\x65\x76\x6f", 10);
  for (const std::string& b : {huge_map, std::string("\xff\xfe\x00", 3), std::string("\x01", 1)}) {
    c.send_binary(b);
    auto r = c.receive(5s);
    ASSERT_TRUE(r.has_value());
    EXPECT_TRUE(is_error(*r)) << r->dump();
  }
  const auto cbor = Json::to_cbor(Json{{"op", "call_service"}, {"service", "rosapi/get_time"}, {"id", 3}});
  c.send_binary(std::string(cbor.begin(), cbor.end()));
  EXPECT_TRUE(c.receive_until([](const Json& j) { return j.value("op", "") == "service_response" && j.value("id", 0) == 3; }).has_value());
  EXPECT_TRUE(rig.gateway->running());
}

// queue_length with throttle_rate, as rosbridge has them: a throttled stream with a queue holds up
// to queue_length messages and sends them one per throttle period after the source has stopped; one
// without a queue drops what the throttle holds back. Odometry carries its covariances.
TEST(GatewayService, AThrottledStreamWithAQueueSendsWhatItHeldAfterTheSourceStops) {
  GatewayRig rig;
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  Client queued(rig.port), dropping(rig.port);
  queued.send(Json{{"op", "subscribe"}, {"topic", rig.topic("robot/odometry")}, {"throttle_rate", 300}, {"queue_length", 3}});
  dropping.send(Json{{"op", "subscribe"}, {"topic", rig.topic("robot/odometry")}, {"throttle_rate", 300}});
  nav_msgs::msg::Odometry o;
  o.pose().pose().orientation().w(1);
  o.pose().covariance()[0] = 0.25;
  o.twist().covariance()[35] = 0.5;
  {
    mri::test::Repeat feeder(10ms, [&] { odom.write(o); });
    auto first = queued.receive(5s);
    ASSERT_TRUE(first.has_value());
    ASSERT_EQ((*first)["msg"]["pose"]["covariance"].size(), 36u);
    EXPECT_EQ((*first)["msg"]["pose"]["covariance"][0].get<double>(), 0.25);
    EXPECT_EQ((*first)["msg"]["twist"]["covariance"][35].get<double>(), 0.5);
    ASSERT_TRUE(dropping.receive(5s).has_value());
    // Read what comes while the source runs (one per 300 ms on each).
    const auto end = std::chrono::steady_clock::now() + 1200ms;
    while (std::chrono::steady_clock::now() < end) {
      queued.receive(20ms);
      dropping.receive(20ms);
    }
    feeder.stop();
  }
  // Then count what comes after the source stopped, on both at once.
  int after_queued = 0, after_dropping = 0;
  const auto end = std::chrono::steady_clock::now() + 2500ms;
  while (std::chrono::steady_clock::now() < end) {
    if (queued.receive(20ms)) ++after_queued;
    if (dropping.receive(20ms)) ++after_dropping;
  }
  // The queue's three held messages, one per throttle period (and at most one more in flight as the
  // source stopped); without a queue, at most that one.
  EXPECT_GE(after_queued, 3);
  EXPECT_LE(after_queued, 4);
  EXPECT_LE(after_dropping, 1);
}

// A latched topic reaches a new subscriber in SR at once, in SR.
TEST(GatewayService, ALatchedTopicReachesANewSrSubscriberInSr) {
  GatewayRig rig("  sr_to_world: {translation_m: [1, 2, 0], yaw_rad: 0}\n");
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<nav_msgs::msg::Path> path(p, topics::planning_path);
  nav_msgs::msg::Path m;
  geometry_msgs::msg::PoseStamped ps;
  ps.pose().position().x(3);
  ps.pose().position().y(5);
  ps.pose().orientation().w(1);
  m.poses().push_back(ps);
  path.write(m);
  // Let the gateway receive it before anyone subscribes.
  Client world(rig.port);
  world.send(Json{{"op", "subscribe"}, {"topic", rig.topic("planning/path")}});
  auto w = world.receive_until([&](const Json& j) { return j.value("topic", "") == rig.topic("planning/path"); });
  ASSERT_TRUE(w.has_value());
  EXPECT_EQ((*w)["msg"]["poses"][0]["pose"]["position"]["x"].get<double>(), 3.0);
  Client sr(rig.port);
  sr.send(Json{{"op", "subscribe"}, {"topic", rig.topic("planning/path")}, {"frame", "sr"}});
  auto s = sr.receive_until([&](const Json& j) { return j.value("topic", "") == rig.topic("planning/path"); });
  ASSERT_TRUE(s.has_value()) << "an SR subscriber got no latched path";
  EXPECT_NEAR((*s)["msg"]["poses"][0]["pose"]["position"]["x"].get<double>(), 2.0, 1e-9);  // W (3, 5) is SR (2, 3)
  EXPECT_NEAR((*s)["msg"]["poses"][0]["pose"]["position"]["y"].get<double>(), 3.0, 1e-9);
}

// Stopped while samples keep arriving (here every service's diagnostics, as when the whole pipeline
// stops at once and each service sends its last status), the gateway stops cleanly: exit status 0.
// Its DDS callbacks once ran on into members already destroyed, and the gateway died of SIGSEGV.
TEST(GatewayService, AStopWhileSamplesKeepArrivingIsClean) {
  for (int round = 0; round < 5; ++round) {
    GatewayRig rig;
    ASSERT_GT(rig.port, 0);
    md::Participant p(mri::test::dds_config(), "test");
    md::Writer<mri_msgs::msg::ServiceStatus> status(p, topics::diagnostics);
    ASSERT_TRUE(status.wait_for_matched(1, 20s)) << rig.gateway->output();
    std::atomic<bool> go{true};
    std::thread flood([&] {
      for (int i = 0; go.load(); ++i) {
        mri_msgs::msg::ServiceStatus s;
        s.service("flood_" + std::to_string(i % 50));
        status.write(s);
      }
    });
    std::this_thread::sleep_for(200ms);
    rig.gateway->signal(SIGTERM);
    const int rc = rig.gateway->wait(20s);
    go.store(false);
    flood.join();
    ASSERT_EQ(rc, 0) << "round " << round << "\n" << rig.gateway->output();
  }
}
