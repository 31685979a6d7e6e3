// The pipeline's large samples (clouds, the local map, the map's products) between processes of one
// host: by Fast DDS data sharing when the participants have shared memory, each process mapping the
// writer's own segment (so no transport carries them, and nothing fragments them); by the transports
// when they have none (mri_lan); and never above their type's declared bound.
#include <gtest/gtest.h>

#include <fstream>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "dds/reader.hpp"
#include "dds/shared_bound.hpp"
#include "dds/writer.hpp"
#include "process.hpp"
#include "sensor_cloud.hpp"
#include "util/counters.hpp"

namespace md = mri::dds;
namespace topics = mri::dds::topics;
using mri::test::bin_dir;
using mri::test::eventually;
using mri::test::Process;
using mri::test::test_env;
using namespace std::chrono_literals;

namespace {

// The /dev/shm file of a data-sharing writer's segment, as Fast DDS 2.9 names it.
std::string segment_of(const eprosima::fastrtps::rtps::GUID_t& writer) {
  std::ostringstream prefix, entity;
  prefix << writer.guidPrefix;
  entity << writer.entityId;
  return "/dev/shm/fast_datasharing_" + prefix.str() + "_" + entity.str();
}

// The data-sharing segments a process has mapped.
std::set<std::string> mapped_segments(pid_t pid) {
  std::ifstream maps("/proc/" + std::to_string(pid) + "/maps");
  std::set<std::string> out;
  std::string line;
  while (std::getline(maps, line)) {
    const auto at = line.find("/dev/shm/fast_datasharing_");
    if (at != std::string::npos) out.insert(line.substr(at));
  }
  return out;
}

std::string listing(const std::set<std::string>& s) {
  std::string out;
  for (const auto& x : s) out += x + " ";
  return out.empty() ? "(none)" : out;
}

// A wall of points 2 m ahead of a sensor at 1.2 m: enough for mapping to publish a local map.
mri_msgs::msg::SensorCloud wall_cloud() {
  std::vector<float> xyz;
  for (float y = -1; y <= 1; y += 0.02f)
    for (float z = -1; z <= 1; z += 0.02f) xyz.insert(xyz.end(), {2.0f, y, z});
  return mri::test::sensor_cloud(xyz, 1, 0, 0, 1.2);
}

struct MappingRun {
  std::optional<eprosima::fastrtps::rtps::GUID_t> local_writer;  // who wrote the map/local we got
  std::size_t local_samples = 0;
};

// Runs mri_mapping with env, feeds it clouds from this process's participant (profile: the DDS
// participant profile, empty for the default) until a local map came back, and calls check while
// both still run.
void with_mapping(const std::string& profile, const std::function<void(Process&, md::Writer<mri_msgs::msg::SensorCloud>&, MappingRun&)>& check) {
  auto env = test_env();
  if (!profile.empty()) env["MRI_DDS_PROFILE"] = profile;
  Process svc({bin_dir() + "/mri_mapping"}, env);
  auto cfg = mri::test::dds_config();
  if (!profile.empty()) cfg.participant_profile = profile;
  md::Participant p(cfg, "test");
  md::Writer<mri_msgs::msg::SensorCloud> clouds(p, topics::robot_points);
  md::Writer<nav_msgs::msg::Odometry> odom(p, topics::robot_odometry);
  std::mutex mutex;
  MappingRun run;
  md::Reader<mri_msgs::msg::LocalMap> local(p, topics::map_local, [&](const mri_msgs::msg::LocalMap& m, const auto& info) {
    std::lock_guard<std::mutex> lock(mutex);
    if (m.occupied_xyz().empty()) return;
    run.local_writer = info.sample_identity.writer_guid();
    ++run.local_samples;
  });
  ASSERT_TRUE(clouds.wait_for_matched(1, mri::test::start_wait(20s))) << svc.output();
  const auto cloud = wall_cloud();
  nav_msgs::msg::Odometry o;
  o.pose().pose().position().z(1.2);
  o.pose().pose().orientation().w(1);
  ASSERT_TRUE(eventually(
      [&] {
        clouds.write(cloud);
        odom.write(o);
        std::lock_guard<std::mutex> lock(mutex);
        return run.local_samples >= 3;
      },
      20s))
      << svc.output();
  std::lock_guard<std::mutex> lock(mutex);
  check(svc, clouds, run);
}

}  // namespace

TEST(DataSharing, CloudsInAndTheLocalMapOutGoThroughTheWritersOwnSharedMemory) {
  with_mapping("", [](Process& svc, md::Writer<mri_msgs::msg::SensorCloud>& clouds, MappingRun& run) {
    ASSERT_TRUE(run.local_writer.has_value());
    // The service reads this process's clouds from the segment of this process's writer ...
    const std::string ours = segment_of(clouds.native()->guid());
    const auto theirs = mapped_segments(svc.pid());
    EXPECT_TRUE(theirs.count(ours)) << "mri_mapping maps " << listing(theirs) << ", not " << ours;
    // ... and this process reads the local map from the service's writer's segment.
    const std::string local = segment_of(*run.local_writer);
    const auto mine = mapped_segments(::getpid());
    EXPECT_TRUE(mine.count(local)) << "this process maps " << listing(mine) << ", not " << local;
  });
}

TEST(DataSharing, WithoutSharedMemoryTheSameSamplesGoByTheTransport) {
  with_mapping("mri_lan", [](Process& svc, md::Writer<mri_msgs::msg::SensorCloud>&, MappingRun& run) {
    EXPECT_GE(run.local_samples, 3u);
    EXPECT_TRUE(mapped_segments(svc.pid()).empty()) << listing(mapped_segments(svc.pid()));
    EXPECT_TRUE(mapped_segments(::getpid()).empty()) << listing(mapped_segments(::getpid()));
  });
}

TEST(DataSharing, ASampleOverItsTypesBoundIsRefusedAndCountedAndTheNextOneGoes) {
  mri::Counters counters;
  md::Participant p(mri::test::dds_config(), "test", &counters);
  md::Writer<mri_msgs::msg::SensorCloud> clouds(p, topics::headset_points);
  const std::uint32_t bound = md::shared_bound_bytes("mri_msgs::msg::dds_::SensorCloud_");
  ASSERT_EQ(bound, 16u << 20);
  mri_msgs::msg::SensorCloud big = wall_cloud();
  big.cloud().data().assign(bound, 0);  // the cloud's own bytes alone fill the bound; the header is more
  EXPECT_FALSE(clouds.write(big));
  EXPECT_EQ(counters.value("samples_oversize.headset/points"), 1u);
  EXPECT_EQ(counters.value("write_errors.headset/points"), 1u);
  big.cloud().data().resize(bound - 4096);  // within it, with room for the rest of the sample
  EXPECT_TRUE(clouds.write(big));
  EXPECT_TRUE(clouds.write(wall_cloud()));
  EXPECT_EQ(counters.value("samples_oversize.headset/points"), 1u);
  EXPECT_EQ(counters.value("samples_out.headset/points"), 2u);
}
