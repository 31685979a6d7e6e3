// The mapping service as a real process over real DDS: synthetic clouds of a known room in, the
// local map, the voxels and the mesh out.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>
#include <signal.h>

#include <cstring>
#include <fstream>
#include <mutex>
#include <optional>
#include <iterator>
#include <sstream>
#include <thread>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "mapping_config.hpp"
#include "msg/stamp.hpp"
#include "process.hpp"
#include "sensor_cloud.hpp"

namespace md = mri::dds;
namespace topics = mri::dds::topics;
using mri::test::bin_dir;
using mri::test::eventually;
using mri::test::Process;
using mri::test::test_env;
using namespace std::chrono_literals;

namespace {
// A 4 x 3 x 2.5 m room centred on the origin, floor at z = 0, seen from a sensor at (0.5, 0.2, 1.2)
// yawed by 40 degrees: the cloud is in the sensor frame, the pose is T_sensor^W.
mri_msgs::msg::SensorCloud room_cloud(std::uint8_t source) {
  const double yaw = 0.7, cx = 0.5, cy = 0.2, cz = 1.2;
  std::vector<float> xyz;
  auto add = [&](double x, double y, double z) {
    const double dx = x - cx, dy = y - cy, dz = z - cz;  // into the sensor frame: R(yaw)^T (p - t)
    xyz.insert(xyz.end(), {float(std::cos(yaw) * dx + std::sin(yaw) * dy), float(-std::sin(yaw) * dx + std::cos(yaw) * dy),
                           float(dz)});
  };
  for (double a = -2; a <= 2.0001; a += 0.03)
    for (double c = 0; c <= 2.5001; c += 0.03) {
      add(a, -1.5, c);
      add(a, 1.5, c);
    }
  for (double b = -1.5; b <= 1.5001; b += 0.03)
    for (double c = 0; c <= 2.5001; c += 0.03) {
      add(-2, b, c);
      add(2, b, c);
    }
  return mri::test::sensor_cloud(xyz, source, cx, cy, cz, std::sin(yaw / 2), std::cos(yaw / 2));
}

double distance_to_walls(double x, double y) { return std::min({std::abs(x + 2), std::abs(x - 2), std::abs(y + 1.5), std::abs(y - 1.5)}); }
}  // namespace

TEST(MappingService, KnownRoomBecomesALocalMapOfItsWallsAndALateJoinerGetsVoxelsAndMesh) {
  const std::string state = ::testing::TempDir() + "mapping_state_" + std::to_string(::getpid());
  const std::string cfg = state + ".yaml";
  std::ofstream(cfg) << "mapping:\n  map_path: " << state << ".mrimap\n  save_period_s: 1\n";
  Process svc({bin_dir() + "/mri_mapping", "--config", cfg}, test_env());
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<mri_msgs::msg::SensorCloud> clouds(p, topics::robot_points);
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  std::mutex mutex;
  mri_msgs::msg::LocalMap local;
  bool have_local = false;
  md::Reader<mri_msgs::msg::LocalMap> local_reader(p, topics::map_local, [&](const auto& m, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    if (m.occupied_xyz().size() > local.occupied_xyz().size() || !have_local) local = m;
    have_local = true;
  });
  ASSERT_TRUE(clouds.wait_for_matched(1, 20s)) << svc.output();
  const auto cloud = room_cloud(1);
  nav_msgs::msg::Odometry o;
  o.pose().pose().position().z(1.2);
  o.pose().pose().orientation().w(1);
  for (int i = 0; i < 10; ++i) {
    clouds.write(cloud);
    odom.write(o);
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_TRUE(eventually(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return local.occupied_xyz().size() > 3000;
      },
      15s))
      << svc.output();
  {
    std::lock_guard<std::mutex> lock(mutex);
    const auto& v = local.occupied_xyz();
    std::size_t interior = 0;
    for (std::size_t i = 0; i < v.size(); i += 3) {
      ASSERT_LE(distance_to_walls(v[i], v[i + 1]), 0.05 + 1e-4) << v[i] << " " << v[i + 1];  // walls within a voxel
      if (distance_to_walls(v[i], v[i + 1]) > 0.1) ++interior;
    }
    EXPECT_EQ(interior, 0u);  // nothing in the free interior
    EXPECT_EQ(local.radius_m(), mri::mapping::MappingConfig{}.local_radius_m);  // the default: the config sets none
    for (auto s : local.sources()) ASSERT_EQ(s, 1);
  }
  // A late joiner gets the latched voxels (with a source field) and the mesh.
  md::Participant late(mri::test::dds_config(), "late");
  md::Reader<sensor_msgs::msg::PointCloud2> voxels(late, topics::map_voxels);
  md::Reader<mri_msgs::msg::Mesh> mesh(late, topics::map_mesh);
  md::Reader<octomap_msgs::msg::Octomap> octo(late, topics::map_octomap);
  std::optional<sensor_msgs::msg::PointCloud2> vx;
  std::optional<mri_msgs::msg::Mesh> ms;
  std::optional<octomap_msgs::msg::Octomap> om;
  // The service publishes these at voxels_rate_hz when the map has changed, so the latched sample a
  // late joiner first gets may predate the clouds (the empty map of the start): keep the newest until
  // it holds the room.
  const auto newest = [](auto& reader, auto& kept) {
    while (auto m = reader.take()) kept = std::move(m);
  };
  eventually([&] {
    newest(voxels, vx);
    newest(mesh, ms);
    newest(octo, om);
    return vx && ms && om && vx->width() > 3000u && ms->triangles().size() > 3000u && om->data().size() > 1000u;
  }, 15s);
  ASSERT_TRUE(vx && ms && om);
  EXPECT_EQ(vx->fields().size(), 4u);
  EXPECT_EQ(vx->fields()[3].name(), "source");
  EXPECT_GT(vx->width(), 3000u);
  EXPECT_GT(ms->triangles().size(), 3000u);
  EXPECT_EQ(ms->colors().size(), ms->vertices().size());
  EXPECT_TRUE(om->binary());
  EXPECT_EQ(om->id(), "OcTree");
  EXPECT_GT(om->data().size(), 1000u);
  // The data is octomap's binary node stream (no file header), as octomap_msgs' binaryMsgToMap reads it.
  octomap::OcTree decoded(om->resolution());
  std::istringstream stream(std::string(om->data().begin(), om->data().end()));
  decoded.readBinaryData(stream);
  EXPECT_TRUE(static_cast<bool>(stream));
  EXPECT_GT(decoded.getNumLeafNodes(), 1000u);

  // Bad clouds are counted, never crash the service.
  auto bad = cloud;
  bad.cloud().row_step(5);
  clouds.write(bad);
  auto nan_pose = cloud;
  nan_pose.sensor_pose().position().x(NAN);
  clouds.write(nan_pose);
  auto wrong_source = cloud;
  wrong_source.source(9);
  clouds.write(wrong_source);
  std::this_thread::sleep_for(1500ms);
  EXPECT_TRUE(svc.running());

  // `mri map save` writes the live octree and mesh; the service saves its own file.
  const std::string out = state + "_live";
  Process save({bin_dir() + "/mri", "map", "save", out}, test_env());
  ASSERT_EQ(save.wait(), 0) << save.output();
  EXPECT_NE(save.output().find("map.bt"), std::string::npos);
  EXPECT_GT(std::ifstream(out + "/mesh.ply", std::ios::ate | std::ios::binary).tellg(), 1000);
  {
    std::ifstream bt(out + "/map.bt");
    std::string first;
    std::getline(bt, first);
    EXPECT_EQ(first.rfind("# Octomap OcTree binary file", 0), 0u) << first;
  }

  // Restart: the map comes back from its save.
  svc.signal(SIGTERM);
  ASSERT_EQ(svc.wait(), 0) << svc.output();
  Process again({bin_dir() + "/mri_mapping", "--config", cfg}, test_env());
  ASSERT_TRUE(again.wait_for_output("occupied voxels from", 10s)) << again.output();
  again.signal(SIGTERM);
  EXPECT_EQ(again.wait(), 0);

  // `mri map export` turns the saved file into octovis and mesh files.
  const std::string exported = state + "_export";
  Process exp({bin_dir() + "/mri", "map", "export", state + ".mrimap", exported});
  ASSERT_EQ(exp.wait(), 0) << exp.output();
  EXPECT_NE(exp.output().find("occupied voxels (robot"), std::string::npos) << exp.output();
  for (const char* f : {"/map.bt", "/map.ot", "/mesh.ply"})
    EXPECT_GT(std::ifstream(exported + f, std::ios::ate | std::ios::binary).tellg(), 100) << f;

  // One bit flipped in the saved file: the export refuses it, and a restarted service says why, keeps
  // the file aside instead of overwriting it, starts empty and serves.
  std::string bytes;
  {
    std::ifstream in(state + ".mrimap", std::ios::binary);
    bytes.assign((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  ASSERT_GT(bytes.size(), 1000u);
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x04);
  { std::ofstream(state + ".mrimap", std::ios::binary | std::ios::trunc) << bytes; }
  Process refused_export({bin_dir() + "/mri", "map", "export", state + ".mrimap", exported + "_2"});
  EXPECT_NE(refused_export.wait(), 0);
  EXPECT_NE(refused_export.output().find("damaged: its checksum does not match"), std::string::npos) << refused_export.output();
  Process third({bin_dir() + "/mri_mapping", "--config", cfg}, test_env());
  ASSERT_TRUE(third.wait_for_output("refused: damaged: its checksum does not match", 10s)) << third.output();
  EXPECT_NE(third.output().find("kept as " + state + ".mrimap.refused"), std::string::npos) << third.output();
  {
    std::ifstream aside(state + ".mrimap.refused", std::ios::binary);
    const std::string kept((std::istreambuf_iterator<char>(aside)), std::istreambuf_iterator<char>());
    EXPECT_EQ(kept, bytes) << "the refused file is kept as it was";
  }
  md::Participant watcher(mri::test::dds_config(), "watcher");
  std::mutex status_mutex;
  std::optional<mri_msgs::msg::ServiceStatus> mapping_status;
  md::Reader<mri_msgs::msg::ServiceStatus> statuses(watcher, topics::diagnostics, [&](const auto& m, const auto&) {
    std::lock_guard<std::mutex> lock(status_mutex);
    if (m.service() == "mapping") mapping_status = m;
  });
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(status_mutex);
    if (!mapping_status) return false;
    for (const auto& kv : mapping_status->counters())
      if (kv.name() == "map_file.refused" && kv.value() == 1) return true;
    return false;
  }, 10s)) << third.output();
  third.signal(SIGTERM);
  EXPECT_EQ(third.wait(), 0);
}

TEST(MappingService, BadCloudsAreCountedOnDiagnostics) {
  Process svc({bin_dir() + "/mri_mapping"}, test_env());
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<mri_msgs::msg::SensorCloud> clouds(p, topics::robot_points);
  std::mutex mutex;
  std::map<std::string, uint64_t> counters;
  md::Reader<mri_msgs::msg::ServiceStatus> diag(p, topics::diagnostics, [&](const auto& s, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& c : s.counters()) counters[c.name()] = c.value();
  });
  ASSERT_TRUE(clouds.wait_for_matched(1, 20s));
  auto cloud = room_cloud(1);
  auto sizes = cloud;
  sizes.cloud().data().resize(100);
  auto pose = cloud;
  pose.sensor_pose().orientation().w(0);
  pose.sensor_pose().orientation().z(0);
  auto source = cloud;
  source.source(2);  // a device cloud on the robot topic
  mri_msgs::msg::SensorCloud empty;
  empty.source(1);
  empty.sensor_pose().orientation().w(1);
  auto has = [&](const char* name) {
    std::lock_guard<std::mutex> lock(mutex);
    return counters.count(name) && counters[name] >= 1;
  };
  // Best effort: a sample written before the service's reader has matched is lost, so the batch is
  // sent again until every rejection shows up on diagnostics.
  EXPECT_TRUE(eventually([&] {
    for (const auto* m : {&sizes, &pose, &source, &empty}) {
      clouds.write(*m);
      std::this_thread::sleep_for(50ms);
    }
    return has("rejected.cloud_size") && has("rejected.cloud_pose_not_unit") && has("rejected.cloud_source") &&
           has("rejected.cloud_empty");
  }, 20s));
  EXPECT_TRUE(svc.running());
}
