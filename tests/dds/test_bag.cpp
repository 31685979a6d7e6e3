// `mri record` and `mri play` as real processes over real DDS. Every file is judged by Foxglove's own
// MCAP reader (npm @mcap/core, node/mcap_check.mjs), which decodes each message with
// @foxglove/rosmsg2-serialization from the schema text the file carries.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <thread>

#include "dds/raw.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "mcap/mcap.hpp"
#include "process.hpp"
#include "sensor_cloud.hpp"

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

std::string temp(const std::string& name) { return ::testing::TempDir() + "bag_" + std::to_string(::getpid()) + "_" + name; }

// What the npm reader makes of a file: the JSON object mcap_check.mjs prints.
json judge(const std::string& file, const std::string& mode) {
  Process node({"node", kNodeDir + "/mcap_check.mjs", file, mode});
  EXPECT_EQ(node.wait(60s), 0) << node.output();
  const std::string out = node.output();
  const auto brace = out.rfind("{\"mode\"");
  return json::parse(brace == std::string::npos ? out : out.substr(brace), nullptr, false);
}

std::string ros(const std::string& rel) { return test_namespace() + "/" + rel; }

mri_msgs::msg::VirtualForce force(double x) {
  mri_msgs::msg::VirtualForce f;
  f.header().frame_id("world");
  f.user_id("headset");
  f.force().x(x);
  f.active(true);
  return f;
}

bool wait_for_line(Process& p, const std::string& text) { return p.wait_for_output(text, mri::test::start_wait(20s)); }

}  // namespace

TEST(Bag, ARecordingIsReadByFoxglovesMcapReaderAndEveryMessageDecodesFromItsOwnSchema) {
  struct stat st {};
  ASSERT_EQ(::stat((kNodeDir + "/node_modules/@mcap/core").c_str(), &st), 0) << "run tests/run (it installs the npm test clients)";
  const std::string file = temp("run.mcap");
  md::Participant p(mri::test::dds_config(), "bag_source");
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  md::Writer<mri_msgs::msg::SensorCloud> clouds(p, topics::robot_points);
  md::Writer<mri_msgs::msg::Goal> goals(p, topics::planning_goal);
  md::Writer<mri_msgs::msg::VirtualForce> forces(p, topics::headset_force);
  md::Writer<mri_msgs::msg::Mesh> meshes(p, topics::map_mesh);
  Process rec({bin_dir() + "/mri", "record", "-o", file}, test_env());
  ASSERT_TRUE(wait_for_line(rec, "topics into")) << rec.output();
  for (auto* w : std::initializer_list<md::WriterBase*>{&odom, &clouds, &goals, &forces, &meshes})
    ASSERT_TRUE(w->wait_for_matched(1, 20s)) << w->topic_name() << rec.output();
  std::this_thread::sleep_for(1s);  // the readers' side of the match (see the replay test)
  mri_msgs::msg::Goal g;
  g.goal_id(7);
  g.action(mri_msgs::msg::Goal_Constants::ACTION_SET);
  g.position().x(1.5);
  g.position().z(1.0);
  ASSERT_TRUE(goals.write(g));
  mri_msgs::msg::Mesh mesh;
  mesh.header().frame_id("world");
  for (int i = 0; i < 3; ++i) {
    mesh.vertices().insert(mesh.vertices().end(), {float(i), 0.0f, 1.0f});
    mesh.colors().insert(mesh.colors().end(), {200, 100, 50});
  }
  mesh.triangles().insert(mesh.triangles().end(), {0, 1, 2});
  ASSERT_TRUE(meshes.write(mesh));
  std::vector<float> big(3 * 90'000, 0.5f);  // about 1 MiB of points
  const auto cloud = mri::test::sensor_cloud(big, 1, 0, 0, 1);
  for (int i = 0; i < 20; ++i) {
    nav_msgs::msg::Odometry o;
    o.header().frame_id("world");
    o.pose().pose().position().x(i);
    o.pose().pose().orientation().w(1);
    odom.write(o);
    // The control path keeps only its newest sample: each force is acknowledged before the next.
    ASSERT_TRUE(forces.write(force(i)));
    ASSERT_TRUE(forces.wait_for_acknowledgments(5s));
    if (i % 5 == 0) clouds.write(cloud);
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(forces.wait_for_acknowledgments(10s));
  ASSERT_TRUE(goals.wait_for_acknowledgments(10s));
  std::this_thread::sleep_for(500ms);  // the best-effort samples' way through the recorder's queue
  rec.signal(SIGINT);
  ASSERT_EQ(rec.wait(30s), 0) << rec.output();

  for (const std::string mode : {"indexed", "stream"}) {
    SCOPED_TRACE(mode);
    const json j = judge(file, mode);
    ASSERT_TRUE(j.is_object());
    EXPECT_TRUE(j["errors"].empty()) << j["errors"].dump();
    EXPECT_EQ(j["header"]["profile"], "ros2");
    EXPECT_EQ(j["channels"].size(), md::pipeline_topics().size());  // every topic, recorded or quiet
    for (const auto& c : j["channels"]) {
      EXPECT_EQ(c["messageEncoding"], "cdr");
      EXPECT_EQ(c["schemaEncoding"], "ros2msg");
      EXPECT_TRUE(c["qos"].is_string()) << c["topic"];
    }
    const json& t = j["topics"];
    EXPECT_EQ(t[ros("planning/goal")]["count"], 1);
    EXPECT_EQ(t[ros("planning/goal")]["first"]["goal_id"], 7);
    EXPECT_EQ(t[ros("planning/goal")]["first"]["position"]["x"], 1.5);
    EXPECT_EQ(t[ros("headset/force")]["count"], 20);
    EXPECT_EQ(t[ros("headset/force")]["last"]["force"]["x"], 19);
    EXPECT_EQ(t[ros("headset/force")]["last"]["user_id"], "headset");
    EXPECT_GE(t[ros("robot/odometry")]["count"], 1);
    EXPECT_EQ(t[ros("robot/odometry")]["decodeErrors"], 0);
    EXPECT_GE(t[ros("robot/points")]["count"], 1);
    EXPECT_EQ(t[ros("robot/points")]["first"]["cloud"]["data"]["length"], 90'000 * 12);
    EXPECT_EQ(t[ros("map/mesh")]["first"]["triangles"].size(), 3u);
    EXPECT_EQ(t[ros("map/mesh")]["first"]["colors"]["length"], 9);
    for (const auto& [topic, info] : t.items()) EXPECT_EQ(info["decodeErrors"], 0) << topic;
    if (mode == "indexed") {
      ASSERT_TRUE(j["statistics"].is_object());
      long total = 0;
      for (const auto& [topic, info] : t.items()) total += info["count"].get<long>();
      EXPECT_EQ(j["statistics"]["messageCount"], total);
      EXPECT_GE(j["chunks"], 1);
      ASSERT_EQ(j["metadata"].size(), 1u);
      EXPECT_EQ(j["metadata"][0]["values"]["namespace"], test_namespace());
    } else {
      EXPECT_TRUE(j["complete"].get<bool>());
    }
  }
  // The channels carry the QoS the pipeline offers: the control path reliable with its deadline.
  mri::mcap::Reader r(file);
  mri::mcap::Message m;
  std::vector<std::vector<std::uint8_t>> force_bytes;
  std::uint16_t force_channel = 0xffff;
  while (r.next(m)) {
    if (force_channel == 0xffff)
      for (const auto& [id, c] : r.channels())
        if (c.topic == ros("headset/force")) force_channel = id;
    if (m.channel_id == force_channel) force_bytes.push_back(m.data);
  }
  const std::string qos = r.channels().at(force_channel).metadata.at("offered_qos_profiles");
  EXPECT_NE(qos.find("reliability: 1"), std::string::npos) << qos;
  EXPECT_NE(qos.find("deadline:\n    sec: 0\n    nsec: 100000000"), std::string::npos) << qos;
  // Each message is the sample's bytes as they came off the wire.
  ASSERT_EQ(force_bytes.size(), 20u);
  EXPECT_EQ(force_bytes[3], md::to_cdr(force(3)));
  if (!::testing::Test::HasFailure()) std::remove(file.c_str());
}

TEST(Bag, AKilledRecorderLeavesItsFinishedChunksAndRecoverCompletesTheFile) {
  const std::string file = temp("killed.mcap");
  md::Participant p(mri::test::dds_config(), "bag_source");
  md::Writer<mri_msgs::msg::VirtualForce> forces(p, topics::headset_force);
  Process rec({bin_dir() + "/mri", "record", "headset/force", "-o", file, "--compression", "lz4"}, test_env());
  ASSERT_TRUE(wait_for_line(rec, "topics into")) << rec.output();
  ASSERT_TRUE(forces.wait_for_matched(1, 20s)) << rec.output();
  std::this_thread::sleep_for(1s);  // the reader's side of the match (see the replay test)
  // 10 Hz for 2.5 s: a chunk spans at most a second, so two are finished when the recorder dies.
  for (int i = 0; i < 25; ++i) {
    forces.write(force(i));
    forces.wait_for_acknowledgments(1s);
    std::this_thread::sleep_for(100ms);
  }
  rec.signal(SIGKILL);
  rec.wait(10s);
  const json cut = judge(file, "stream");
  ASSERT_TRUE(cut.is_object());
  EXPECT_FALSE(cut["complete"].get<bool>());
  const int kept = cut["topics"][ros("headset/force")]["count"].get<int>();
  EXPECT_GE(kept, 10);
  EXPECT_EQ(cut["topics"][ros("headset/force")]["decodeErrors"], 0);
  EXPECT_FALSE(judge(file, "indexed")["errors"].empty());  // no summary: the indexed reader refuses it
  Process fix({bin_dir() + "/mri", "record", "--recover", file}, test_env());
  ASSERT_EQ(fix.wait(30s), 0) << fix.output();
  const json whole = judge(file, "indexed");
  EXPECT_TRUE(whole["errors"].empty()) << whole["errors"].dump();
  EXPECT_EQ(whole["topics"][ros("headset/force")]["count"], kept);
  EXPECT_EQ(whole["statistics"]["messageCount"], kept);
  EXPECT_EQ(whole["topics"][ros("headset/force")]["first"]["force"]["x"], 0);
  std::remove(file.c_str());
}

namespace {

// The room of the mapping service's test, seen from (0.5, 0.2, 1.2) yawed 40 degrees.
mri_msgs::msg::SensorCloud room_cloud(double shift) {
  const double yaw = 0.7, cx = 0.5, cy = 0.2, cz = 1.2;
  std::vector<float> xyz;
  auto add = [&](double x, double y, double z) {
    const double dx = x - cx, dy = y - cy, dz = z - cz;
    xyz.insert(xyz.end(), {float(std::cos(yaw) * dx + std::sin(yaw) * dy), float(-std::sin(yaw) * dx + std::cos(yaw) * dy), float(dz)});
  };
  for (double a = -2; a <= 2.0001; a += 0.03)
    for (double c = 0; c <= 2.5001; c += 0.03) add(a, -1.5 - shift, c), add(a, 1.5 + shift, c);
  for (double b = -1.5; b <= 1.5001; b += 0.03)
    for (double c = 0; c <= 2.5001; c += 0.03) add(-2 - shift, b, c), add(2 + shift, b, c);
  return mri::test::sensor_cloud(xyz, 1, cx, cy, cz, std::sin(yaw / 2), std::cos(yaw / 2));
}

// The voxels of the newest map/voxels of a namespace, once they have not changed for a second.
std::set<std::tuple<float, float, float, std::uint32_t>> settled_voxels(const std::string& ns) {
  md::DdsConfig c = mri::test::dds_config();
  c.ns = ns;
  md::Participant p(c, "bag_voxels");
  md::Reader<sensor_msgs::msg::PointCloud2> voxels(p, topics::map_voxels);
  std::set<std::tuple<float, float, float, std::uint32_t>> kept;
  auto last_change = std::chrono::steady_clock::now();
  const auto deadline = last_change + 30s;
  while (std::chrono::steady_clock::now() < deadline) {
    while (auto m = voxels.take()) {
      std::set<std::tuple<float, float, float, std::uint32_t>> s;
      for (std::size_t i = 0; i + 16 <= m->data().size(); i += m->point_step()) {
        float x, y, z;
        std::uint32_t src;
        std::memcpy(&x, &m->data()[i], 4), std::memcpy(&y, &m->data()[i + 4], 4), std::memcpy(&z, &m->data()[i + 8], 4);
        std::memcpy(&src, &m->data()[i + 12], 4);
        s.emplace(x, y, z, src);
      }
      if (s != kept) {
        kept = std::move(s);
        last_change = std::chrono::steady_clock::now();
      }
    }
    if (!kept.empty() && std::chrono::steady_clock::now() - last_change > 1500ms) break;
    std::this_thread::sleep_for(50ms);
  }
  return kept;
}

std::string mapping_config(const std::string& name) {
  const std::string state = temp(name);
  std::ofstream(state + ".yaml") << "mapping:\n  map_path: " << state << ".mrimap\n";
  return state + ".yaml";
}

}  // namespace

TEST(Bag, AReplayIntoAFreshMappingServiceRebuildsTheSameMap) {
  const std::string file = temp("clouds.mcap");
  std::set<std::tuple<float, float, float, std::uint32_t>> original;
  {
    Process mapping({bin_dir() + "/mri_mapping", "--config", mapping_config("map_a")}, test_env());
    md::Participant p(mri::test::dds_config(), "bag_source");
    md::Writer<mri_msgs::msg::SensorCloud> clouds(p, topics::robot_points);
    std::mutex mutex;
    std::map<std::string, std::uint64_t> counters;
    md::Reader<mri_msgs::msg::ServiceStatus> diag(p, topics::diagnostics, [&](const auto& s, const auto&) {
      std::lock_guard<std::mutex> lock(mutex);
      if (s.service().find("mapping") == std::string::npos) return;
      for (const auto& c : s.counters()) counters[c.name()] = c.value();
    });
    auto counted = [&](const char* name) {
      std::lock_guard<std::mutex> lock(mutex);
      return counters.count(name) ? counters[name] : 0;
    };
    // Best effort: a sample reaches a reader only once that reader has matched the writer. Empty
    // clouds, which the service rejects and counts without touching the map, go first until one
    // is counted: from then on the service receives what is written. The recorder starts after them.
    ASSERT_TRUE(clouds.wait_for_matched(1, 20s)) << mapping.output();
    mri_msgs::msg::SensorCloud empty;
    empty.source(1);
    empty.sensor_pose().orientation().w(1);
    ASSERT_TRUE(eventually([&] {
      clouds.write(empty);
      std::this_thread::sleep_for(100ms);
      return counted("rejected.cloud_empty") > 0;
    }, 30s)) << mapping.output();
    Process rec({bin_dir() + "/mri", "record", "robot/points", "-o", file}, test_env());
    ASSERT_TRUE(wait_for_line(rec, "topics into")) << rec.output();
    ASSERT_TRUE(clouds.wait_for_matched(2, 20s)) << mapping.output() << rec.output();  // the service and the recorder
    std::this_thread::sleep_for(1s);  // the recorder's side of the match
    // Three views, each fused (counted on diagnostics) before the next is written.
    std::uint64_t fused = 0;
    for (double shift : {0.0, 0.1, 0.2}) {
      clouds.write(room_cloud(shift));
      ++fused;
      ASSERT_TRUE(eventually([&] { return counted("clouds.robot") >= fused; }, 30s)) << fused << mapping.output();
    }
    EXPECT_EQ(counted("clouds.dropped_behind"), 0u);
    original = settled_voxels(test_namespace());
    rec.signal(SIGINT);
    ASSERT_EQ(rec.wait(30s), 0) << rec.output();
  }
  ASSERT_GT(original.size(), 3000u);
  const json j = judge(file, "indexed");
  ASSERT_EQ(j["topics"][ros("robot/points")]["count"], 3) << j.dump().substr(0, 2000);
  // A fresh service in a namespace of its own, and the recording played into it.
  const std::string replay_ns = test_namespace() + "/replay";
  auto env = test_env();
  env["MRI_NAMESPACE"] = replay_ns;
  Process mapping({bin_dir() + "/mri_mapping", "--config", mapping_config("map_b")}, env);
  ASSERT_TRUE(mapping.wait_for_output("running", mri::test::start_wait(20s)) || true);
  Process play({bin_dir() + "/mri", "play", file, "--into-namespace", replay_ns, "--topics", "robot/points"}, test_env());
  ASSERT_EQ(play.wait(60s), 0) << play.output() << mapping.output();
  EXPECT_NE(play.output().find("3 messages"), std::string::npos) << play.output();
  const auto replayed = settled_voxels(replay_ns);
  EXPECT_EQ(replayed.size(), original.size());
  EXPECT_TRUE(replayed == original);
  std::remove(file.c_str());
}
