// Real headset clients against the gateway: the npm roslib client under Node, and the gateway's own
// page in headless Chromium.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "process.hpp"

namespace md = mri::dds;
namespace topics = mri::dds::topics;
using mri::test::bin_dir;
using mri::test::eventually;
using mri::test::Process;
using mri::test::test_env;
using namespace std::chrono_literals;

namespace {
bool exists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0;
}

// The JSON object a node client prints last (discarded when there is none).
nlohmann::json last_json_line(const std::string& out) {
  const auto brace = out.rfind("\n{");
  return nlohmann::json::parse(brace == std::string::npos ? out : out.substr(brace + 1), nullptr, false);
}

const std::string kNodeDir = std::string(MRI_SOURCE_DIR) + "/tests/dds/node";
const std::string kWebDir = std::string(MRI_SOURCE_DIR) + "/services/headset_gateway/web";

// The gateway and a drone: odometry at 100 Hz and a few latched voxels.
struct Rig {
  int port;
  std::unique_ptr<Process> gateway;
  md::Participant p{mri::test::dds_config(), "drone"};
  md::Writer<nav_msgs::msg::Odometry> odom{p, topics::robot_odometry};
  md::Writer<sensor_msgs::msg::PointCloud2> voxels{p, topics::map_voxels};
  std::atomic<bool> stop{false};
  std::thread feeder;
  // token: the gateway's, "" for none (YAML-quoted here).
  explicit Rig(const std::string& token = "", double odometry_x = 0.5) {
    const std::string cfg = ::testing::TempDir() + "gw_clients_" + std::to_string(::getpid()) + "_" + std::to_string(mri::test::test_domain()) + ".yaml";
    std::ofstream(cfg) << "headset_gateway:\n  port: 0\n  web_root: " << kWebDir << "\n  token: \"" << token << "\"\n";
    gateway = std::make_unique<Process>(std::vector<std::string>{bin_dir() + "/mri_headset_gateway", "--config", cfg}, test_env());
    EXPECT_TRUE(gateway->wait_for_output("rosbridge v2 on ws://127.0.0.1:", mri::test::start_wait(20s)))
        << gateway->output() << "\nthe gateway's threads:\n" << mri::test::thread_stacks(gateway->pid());
    const std::string out = gateway->output();  // port 0: the gateway picks a free one and logs it
    const auto at = out.find("rosbridge v2 on ws://127.0.0.1:");
    port = at == std::string::npos ? 0 : std::stoi(out.substr(at + 31));
    sensor_msgs::msg::PointCloud2 v;
    v.header().frame_id("world");
    v.height(1);
    v.width(200);
    v.point_step(16);
    v.row_step(3200);
    const char* names[4] = {"x", "y", "z", "source"};
    for (uint32_t i = 0; i < 4; ++i) {
      sensor_msgs::msg::PointField f;
      f.name(names[i]);
      f.offset(4 * i);
      f.datatype(i < 3 ? 7 : 6);
      f.count(1);
      v.fields().push_back(f);
    }
    v.data().resize(3200);
    for (uint32_t i = 0; i < 200; ++i) {
      const float xyz[3] = {2.0f, -1.0f + 0.05f * float(i % 40), 0.05f * float(i / 40)};
      const uint32_t src = i < 100 ? 1 : 2;
      std::memcpy(&v.data()[16 * i], xyz, 12);
      std::memcpy(&v.data()[16 * i + 12], &src, 4);
    }
    voxels.write(v);
    feeder = std::thread([this, odometry_x] {
      nav_msgs::msg::Odometry o;
      o.header().frame_id("world");
      o.child_frame_id("base_link");
      o.pose().pose().position().x(odometry_x);
      o.pose().pose().position().z(0.8);
      o.pose().pose().orientation().w(1);
      while (!stop) {
        odom.write(o);
        std::this_thread::sleep_for(10ms);
      }
    });
  }
  ~Rig() {
    stop = true;
    feeder.join();
  }
};
}  // namespace

TEST(GatewayClients, TheNpmRoslibClientDrivesTheDrone) {
  ASSERT_TRUE(exists(kNodeDir + "/node_modules/roslib")) << "run tests/run (it installs the npm test clients)";
  Rig rig;
  std::mutex mutex;
  std::optional<mri_msgs::msg::VirtualForce> force;
  std::optional<mri_msgs::msg::Goal> goal;
  std::optional<mri_msgs::msg::InteractionMode> mode;
  md::Reader<mri_msgs::msg::VirtualForce> fr(rig.p, topics::headset_force, [&](const auto& m, const auto&) {
    std::lock_guard<std::mutex> l(mutex);
    if (m.active()) force = m;
  });
  md::Reader<mri_msgs::msg::Goal> gr(rig.p, topics::planning_goal, [&](const auto& m, const auto&) { std::lock_guard<std::mutex> l(mutex); goal = m; });
  md::Reader<mri_msgs::msg::InteractionMode> mr(rig.p, topics::control_mode, [&](const auto& m, const auto&) { std::lock_guard<std::mutex> l(mutex); mode = m; });
  Process node({"node", kNodeDir + "/roslib_client.mjs", std::to_string(rig.port), mri::test::test_namespace()});
  ASSERT_EQ(node.wait(30s), 0) << node.output() << rig.gateway->output();
  EXPECT_NE(node.output().find("odometry x=0.5"), std::string::npos) << node.output();
  EXPECT_NE(node.output().find("include odometry true"), std::string::npos) << node.output();
  ASSERT_TRUE(eventually([&] { std::lock_guard<std::mutex> l(mutex); return force && goal && mode; }, 5s));
  std::lock_guard<std::mutex> l(mutex);
  // The marker held 0.5 m ahead of the drone: F_usr = K_p * 0.5 = 15 N along x once the filter settled.
  EXPECT_NEAR(force->force().x(), 15.0, 0.5);
  EXPECT_NEAR(goal->position().x(), 3.0, 1e-9);
  EXPECT_EQ(mode->mode(), 1);
  EXPECT_EQ(mode->damping_function(), 1);
}

TEST(GatewayClients, TheHeadsetPageShowsTheSceneAndADragMakesAForce) {
  ASSERT_TRUE(exists(kNodeDir + "/node_modules/playwright-core")) << "run tests/run (it installs the npm test clients)";
  ASSERT_TRUE(exists(kWebDir + "/node_modules/three")) << "run tests/run (it installs the page's npm packages)";
  ASSERT_TRUE(exists("/usr/bin/chromium")) << "deploy/install-deps.sh installs Debian's chromium";
  // A token with the characters a URL must encode: the page passes it on with encodeURIComponent.
  const std::string token = "k+/=9Z";
  Rig rig(token);
  std::mutex mutex;
  double max_force = 0;
  md::Reader<mri_msgs::msg::VirtualForce> fr(rig.p, topics::headset_force, [&](const auto& m, const auto&) {
    std::lock_guard<std::mutex> l(mutex);
    if (m.active()) max_force = std::max(max_force, std::hypot(m.force().x(), m.force().y()));
  });
  const std::string shot = ::testing::TempDir() + "headset_page.png";
  Process node({"node", kNodeDir + "/browser.mjs", std::to_string(rig.port), mri::test::test_namespace(), shot, token});
  ASSERT_EQ(node.wait(90s), 0) << node.output() << rig.gateway->output();
  EXPECT_NE(node.output().find("voxels=200"), std::string::npos) << node.output();
  // The screenshot is a real rendering, not a blank canvas.
  std::ifstream png(shot, std::ios::binary | std::ios::ate);
  EXPECT_GT(static_cast<long>(png.tellg()), 20000);
  std::lock_guard<std::mutex> l(mutex);
  EXPECT_GT(max_force, 1.0);  // the drag pulled the drone
}

// roslib, op by op, on a gateway that requires a token with '+', '/' and '='.
TEST(GatewayClients, TheNpmRoslibClientGetsRosapiTwoTopicsCborFragmentsAndRosauth) {
  ASSERT_TRUE(exists(kNodeDir + "/node_modules/roslib")) << "run tests/run (it installs the npm test clients)";
  const std::string token = "t0k+e/n=";
  Rig rig(token, 1.25);
  Process node({"node", kNodeDir + "/roslib_conformance.mjs", std::to_string(rig.port), mri::test::test_namespace(), token});
  ASSERT_EQ(node.wait(60s), 0) << node.output() << rig.gateway->output();
  const nlohmann::json seen = last_json_line(node.output());
  ASSERT_FALSE(seen.is_discarded()) << node.output();
  const std::string ns = mri::test::test_namespace(), odom = ns + "/robot/odometry";
  EXPECT_TRUE(seen["connected_with_encoded_token"].get<bool>());
  EXPECT_TRUE(seen["topics_has_odometry"].get<bool>()) << seen.dump();
  EXPECT_EQ(seen["odometry_type_listed"], "nav_msgs/msg/Odometry");
  EXPECT_EQ(seen["topics_for_type"], nlohmann::json::array({odom}));
  EXPECT_EQ(seen["topics_for_ros1_type"], nlohmann::json::array({odom}));
  EXPECT_EQ(seen["topic_type"], "nav_msgs/msg/Odometry");
  const auto& nodes = seen["nodes"];
  EXPECT_NE(std::find(nodes.begin(), nodes.end(), ns + "/headset_gateway"), nodes.end()) << nodes.dump();
  const auto& services = seen["services"];
  EXPECT_NE(std::find(services.begin(), services.end(), "/rosapi/topics"), services.end()) << services.dump();
  // A service that does not exist settles roslib's call as a failure, with the reason.
  ASSERT_TRUE(seen["missing_service"].contains("error")) << seen["missing_service"].dump();
  EXPECT_NE(seen["missing_service"]["error"].get<std::string>().find("no service"), std::string::npos);
  EXPECT_GT(seen["get_time"]["time"]["sec"].get<long long>(), 1600000000LL);
  // Two Topic objects on one topic: both get the ~100 Hz odometry; after the later one unsubscribes,
  // the first still does and the later gets nothing.
  EXPECT_GT(seen["both_topics"]["a"].get<int>(), 50) << seen.dump();
  EXPECT_GT(seen["both_topics"]["b"].get<int>(), 50) << seen.dump();
  EXPECT_GT(seen["after_unsubscribe"]["a"].get<int>(), 50) << seen.dump();
  EXPECT_EQ(seen["after_unsubscribe"]["b"].get<int>(), 0) << seen.dump();
  // CBOR decoded by roslib's own decoder; cbor-raw carries the CDR, read here by hand.
  EXPECT_GT(seen["cbor"]["count"].get<int>(), 10);
  EXPECT_EQ(seen["cbor"]["x"].get<double>(), 1.25);
  ASSERT_TRUE(seen["cbor_raw"].is_object()) << seen.dump();
  EXPECT_GT(seen["cbor_raw"]["count"].get<int>(), 10);
  EXPECT_TRUE(seen["cbor_raw"]["bytes_is_binary"].get<bool>());
  EXPECT_EQ(seen["cbor_raw"]["encapsulation"], nlohmann::json::array({0, 1, 0, 0}));  // CDR, little endian
  EXPECT_EQ(seen["cbor_raw"]["x"].get<double>(), 1.25);
  EXPECT_GT(seen["cbor_raw"]["secs"].get<long long>(), 1600000000LL);
  // Fragments of 64 characters, reassembled by roslib.
  EXPECT_GT(seen["fragments"]["count"].get<int>(), 10) << seen.dump();
  EXPECT_EQ(seen["fragments"]["x"].get<double>(), 1.25);
  // rosauth: the right MAC opens the connection; a MAC of another secret closes it.
  EXPECT_EQ(seen["rosauth_right_mac"], "topics");
  EXPECT_EQ(seen["rosauth_wrong_mac"], "closed");
}

// A raw WebSocket client (npm ws, CBOR by npm cbor2): near-miss tokens, a publish before auth,
// binary frames, CBOR and fragments from the client, set_level, integer ids and a partial message.
TEST(GatewayClients, ARawWebSocketClientMeetsTheTokenBinaryFramesCborFragmentsAndDefaults) {
  ASSERT_TRUE(exists(kNodeDir + "/node_modules/cbor2")) << "run tests/run (it installs the npm test clients)";
  const std::string token = "t0k+e/n=";
  Rig rig(token, 1.25);
  std::mutex mutex;
  std::vector<mri_msgs::msg::Goal> goals;
  md::Reader<mri_msgs::msg::Goal> gr(rig.p, topics::planning_goal, [&](const auto& m, const auto&) {
    std::lock_guard<std::mutex> l(mutex);
    goals.push_back(m);
  });
  Process node({"node", kNodeDir + "/raw_client.mjs", std::to_string(rig.port), mri::test::test_namespace(), token});
  ASSERT_EQ(node.wait(60s), 0) << node.output() << rig.gateway->output();
  const nlohmann::json seen = last_json_line(node.output());
  ASSERT_FALSE(seen.is_discarded()) << node.output();
  for (const char* miss : {"longer", "longer_encoded", "other_name", "other_name_encoded", "in_another_value", "prefix", "empty", "case"}) {
    EXPECT_EQ(seen["near_miss"][miss]["reply"], "status:error") << miss << " " << seen["near_miss"].dump();
    EXPECT_TRUE(seen["near_miss"][miss]["closed"].get<bool>()) << miss;
  }
  EXPECT_TRUE(seen["token_raw"].get<bool>());
  EXPECT_TRUE(seen["token_encoded"].get<bool>());
  EXPECT_NE(seen["publish_before_auth"]["reply"].get<std::string>().find("authenticate first"), std::string::npos);
  EXPECT_TRUE(seen["publish_before_auth"]["closed"].get<bool>());
  EXPECT_TRUE(seen["json_in_binary"].get<bool>());
  EXPECT_EQ(seen["cbor_from_client"], "nav_msgs/msg/Odometry");
  EXPECT_EQ(seen["integer_id_on_error"], "number");
  EXPECT_EQ(seen["fragments_from_client"], "sensor_msgs/msg/PointCloud2");
  EXPECT_FALSE(seen["warning_at_default_level"].get<bool>());
  EXPECT_TRUE(seen["warning_after_set_level"].get<bool>());
  ASSERT_TRUE(seen["partial_message"].is_object()) << seen.dump();
  EXPECT_EQ(seen["partial_message"]["level"], "warning");
  EXPECT_NE(seen["partial_message"]["msg"].get<std::string>().find("pose.position.z"), std::string::npos);
  // The partial goal went out with z = 0; the goal published before auth never did.
  ASSERT_TRUE(eventually([&] { std::lock_guard<std::mutex> l(mutex); return !goals.empty(); }, 5s));
  std::lock_guard<std::mutex> l(mutex);
  ASSERT_EQ(goals.size(), 1u);
  EXPECT_DOUBLE_EQ(goals[0].position().x(), 2.5);
  EXPECT_DOUBLE_EQ(goals[0].position().y(), -1.0);
  EXPECT_DOUBLE_EQ(goals[0].position().z(), 0.0);
}
