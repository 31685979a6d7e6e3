// The Foxglove bridge as a real process over real DDS, with Foxglove's own client library (npm
// @foxglove/ws-protocol) on the other side: every topic advertised with its ros2msg schema, the raw
// CDR forwarded and decoded by @foxglove/rosmsg2-serialization, a latched topic's last sample for a
// late subscriber, clientPublish of a goal onto DDS, the server's time, and bad input refused.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "dds/raw.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "process.hpp"

namespace md = mri::dds;
namespace topics = mri::dds::topics;
using mri::test::bin_dir;
using mri::test::eventually;
using mri::test::Process;
using mri::test::test_env;
using mri::test::test_namespace;
using nlohmann::json;
using namespace std::chrono_literals;

namespace {

const std::string kNodeDir = std::string(MRI_SOURCE_DIR) + "/tests/dds/node";

int port_of(Process& p) {
  if (!p.wait_for_output(" channels", mri::test::start_wait(20s))) return 0;
  std::smatch m;
  const std::string out = p.output();
  return std::regex_search(out, m, std::regex("ws://[0-9.]+:([0-9]+)")) ? std::stoi(m[1]) : 0;
}

std::string config_file() {
  const std::string path = ::testing::TempDir() + "foxglove_" + std::to_string(::getpid()) + ".yaml";
  std::ofstream(path) << "foxglove_bridge:\n  port: 0\n";
  return path;
}

}  // namespace

TEST(FoxgloveBridge, FoxglovesClientSeesEveryTopicDecodesTheCdrAndPublishesAGoal) {
  struct stat st {};
  ASSERT_EQ(::stat((kNodeDir + "/node_modules/@foxglove/ws-protocol").c_str(), &st), 0) << "run tests/run (it installs the npm test clients)";
  md::Participant p(mri::test::dds_config(), "foxglove_test");
  // A path written before anyone listens: latched, so the client gets it when it subscribes.
  md::Writer<nav_msgs::msg::Path> paths(p, topics::planning_path);
  nav_msgs::msg::Path path;
  path.header().frame_id("world");
  path.poses().resize(3);
  path.poses()[2].pose().position().x(2.5);
  paths.write(path);
  // The mesh as the mapping service sends it for viewers: a TRIANGLE_LIST Marker, latched too.
  md::Writer<visualization_msgs::msg::Marker> markers(p, topics::map_mesh_marker);
  visualization_msgs::msg::Marker marker;
  marker.header().frame_id("world");
  marker.type(visualization_msgs::msg::Marker_Constants::TRIANGLE_LIST);
  marker.points().resize(3);
  marker.points()[1].x(1.0);
  marker.colors().resize(3);
  marker.colors()[1].r(1.0f);
  markers.write(marker);
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  std::mutex m;
  std::vector<mri_msgs::msg::Goal> goals;
  md::Reader<mri_msgs::msg::Goal> goal_reader(p, topics::planning_goal, [&](const mri_msgs::msg::Goal& g, const auto&) {
    std::lock_guard<std::mutex> lock(m);
    goals.push_back(g);
  });
  Process bridge({bin_dir() + "/mri_foxglove", "--config", config_file()}, test_env());
  const int port = port_of(bridge);
  ASSERT_GT(port, 0) << bridge.output();
  ASSERT_TRUE(paths.wait_for_matched(1, 20s)) << bridge.output();
  ASSERT_TRUE(markers.wait_for_matched(1, 20s)) << bridge.output();
  ASSERT_TRUE(odom.wait_for_matched(1, 20s)) << bridge.output();
  std::atomic<bool> stop{false};
  std::thread drone([&] {
    nav_msgs::msg::Odometry o;
    o.header().frame_id("world");
    o.child_frame_id("base_link");
    o.pose().pose().position().z(1.25);
    o.pose().pose().orientation().w(1);
    while (!stop.load()) {
      odom.write(o);
      std::this_thread::sleep_for(20ms);
    }
  });
  Process client({"node", kNodeDir + "/foxglove_client.mjs", std::to_string(port), test_namespace(), "3"});
  const int rc = client.wait(30s);
  stop.store(true);
  drone.join();
  ASSERT_EQ(rc, 0) << client.output() << bridge.output();
  const std::string out = client.output();
  const json j = json::parse(out.substr(out.rfind("{\"serverInfo\"")), nullptr, false);
  ASSERT_TRUE(j.is_object()) << out;
  EXPECT_TRUE(j["errors"].empty()) << j["errors"].dump();
  EXPECT_EQ(j["subprotocol"], "foxglove.websocket.v1");
  EXPECT_EQ(j["serverInfo"]["capabilities"], (json{"clientPublish", "time"}));
  EXPECT_EQ(j["channels"], md::pipeline_topics().size());
  const std::string ns = test_namespace();
  const json& odo = j["topics"][ns + "/robot/odometry"];
  EXPECT_GE(odo["count"], 10);
  EXPECT_EQ(odo["schemaName"], "nav_msgs/msg/Odometry");
  EXPECT_EQ(odo["schemaEncoding"], "ros2msg");
  EXPECT_EQ(odo["encoding"], "cdr");
  EXPECT_EQ(odo["first"]["child_frame_id"], "base_link");
  EXPECT_EQ(odo["first"]["pose"]["pose"]["position"]["z"], 1.25);
  const json& pth = j["topics"][ns + "/planning/path"];
  EXPECT_EQ(pth["count"], 1);
  EXPECT_EQ(pth["first"]["poses"][2]["pose"]["position"]["x"], 2.5);
  const json& mk = j["topics"][ns + "/map/mesh_marker"];
  EXPECT_EQ(mk["schemaName"], "visualization_msgs/msg/Marker");
  EXPECT_EQ(mk["first"]["type"], 11);
  EXPECT_EQ(mk["first"]["points"][1]["x"], 1.0);
  EXPECT_EQ(mk["first"]["colors"][1]["r"], 1.0);
  EXPECT_GE(j["times"], 10);  // 10 Hz for 3 s
  EXPECT_TRUE(j["published"].get<bool>());
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(m);
    return !goals.empty();
  })) << bridge.output();
  std::lock_guard<std::mutex> lock(m);
  EXPECT_EQ(goals[0].goal_id(), 77u);
  EXPECT_EQ(goals[0].position().x(), 1.25);
  EXPECT_EQ(goals[0].header().frame_id(), "world");
}

TEST(FoxgloveBridge, BadFramesGetAnErrorStatusAndTheBridgeGoesOn) {
  Process bridge({bin_dir() + "/mri_foxglove", "--config", config_file()}, test_env());
  const int port = port_of(bridge);
  ASSERT_GT(port, 0) << bridge.output();
  // A raw WebSocket client (npm ws) sends what a broken or hostile client might.
  const std::string script = R"(
import WebSocket from "ws";
const ws = new WebSocket("ws://127.0.0.1:)" + std::to_string(port) + R"(", ["foxglove.websocket.v1"]);
const statuses = [];
ws.on("message", (d, binary) => { if (!binary) { const m = JSON.parse(d.toString()); if (m.op === "status") statuses.push(m.message); } });
ws.on("open", () => {
  ws.send("not json");
  ws.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: 1, channelId: 9999 }] }));
  ws.send(JSON.stringify({ op: "advertise", channels: [{ id: 1, topic: ")" + test_namespace() + R"(/control/setpoint", encoding: "cdr" }] }));
  ws.send(JSON.stringify({ op: "advertise", channels: [{ id: 2, topic: ")" + test_namespace() + R"(/planning/goal", encoding: "cdr", schemaName: "mri_msgs/msg/Goal" }] }));
  ws.send(Buffer.from([1, 2, 0, 0, 0, 0, 1, 0, 0, 0xff]));  // a Goal that is not one
  ws.send(Buffer.from([7]));
  setTimeout(() => { console.log(JSON.stringify({ statuses })); process.exit(0); }, 1000);
});
)";
  const std::string file = kNodeDir + "/.foxglove_bad_" + std::to_string(::getpid()) + ".mjs";
  std::ofstream(file) << script;
  Process client({"node", file});
  ASSERT_EQ(client.wait(30s), 0) << client.output();
  std::remove(file.c_str());
  const std::string out = client.output();
  const json j = json::parse(out.substr(out.rfind("{\"statuses\"")), nullptr, false);
  ASSERT_TRUE(j.is_object()) << out;
  const std::string all = j["statuses"].dump();
  EXPECT_EQ(j["statuses"].size(), 5u) << all;
  EXPECT_NE(all.find("not a JSON object"), std::string::npos) << all;
  EXPECT_NE(all.find("no channel 9999"), std::string::npos) << all;
  EXPECT_NE(all.find("may not publish"), std::string::npos) << all;
  EXPECT_NE(all.find("not a CDR mri_msgs/msg/Goal"), std::string::npos) << all;
  EXPECT_NE(all.find("opcode 7"), std::string::npos) << all;
  EXPECT_TRUE(bridge.running());
}
