// A run's Recording read from an MCAP file as the recorder writes it: the messages' CDR decoded,
// each taken at its log time. Numbers worked by hand: the recorder starts at 10 s on the pipeline's
// clock, so a message logged at 12.5 s is at t = 2.5 s.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "dds/topics.hpp"
#include "dds/types.hpp"
#include "mcap/mcap.hpp"
#include "msg/stamp.hpp"
#include "recording_mcap.hpp"
#include "ros_types.hpp"

using namespace mri::sim;
namespace topics = mri::dds::topics;

namespace {

constexpr std::int64_t kSecond = 1'000'000'000;

struct File {
  std::string path = (std::filesystem::temp_directory_path() / ("mri_recording_" + std::to_string(::getpid()) + ".mcap")).string();
  mri::mcap::Writer w{path};
  std::map<std::string, std::uint16_t> channels;

  explicit File(const std::string& ns, bool with_metadata = true) {
    if (with_metadata) w.write_metadata("mri.recording", {{"namespace", ns}, {"start_ns", std::to_string(10 * kSecond)}});
    for (const auto* def : {topics::robot_odometry.name, topics::control_state.name, topics::headset_force.name, topics::planning_goal.name,
                            topics::map_local.name, topics::map_voxels.name, topics::diagnostics.name, topics::control_setpoint.name})
      channels[def] = w.add_channel(0, ns + "/" + def, "cdr");
  }
  ~File() { std::filesystem::remove(path); }
  template <class Msg>
  void put(const char* topic, const Msg& m, std::int64_t log_ns) {
    const auto bytes = mri::dds::to_cdr(m);
    w.write(channels.at(topic), static_cast<std::uint64_t>(log_ns), 0, bytes.data(), bytes.size());
  }
};

builtin_interfaces::msg::Time stamp(std::int64_t ns) { return mri::msg::to_time(ns); }

}  // namespace

TEST(RecordingMcap, TheRunIsReadBackAtItsLogTimesWithItsLatencies) {
  File f("/mri");
  // Odometry at 100 Hz for 0.1 s: kept at most 50 Hz, so every other one.
  for (int i = 0; i < 10; ++i) {
    nav_msgs::msg::Odometry o;
    o.header().stamp(stamp(11 * kSecond + i * 10'000'000));
    o.pose().pose().position().x(i);
    f.put(topics::robot_odometry.name, o, 11 * kSecond + i * 10'000'000);
  }
  // The pull's chain, twice. A marker reached the gateway at 11.9995 s; the force it made is stamped
  // 12.000 s; the step stamped 12.010 s used it, and the vehicle received that step's setpoint at
  // 12.0115 s (its trace, below). A keepalive of the same input (12.020 s) and a second step with the
  // same force start no chain. Then an input at 12.030 s, its force at 12.031 s, the step at 12.040 s,
  // its setpoint at the vehicle at 12.0425 s.
  mri_msgs::msg::VirtualForce force;
  force.header().stamp(stamp(12 * kSecond));
  force.input_stamp(stamp(12 * kSecond - 500'000));
  force.force().x(4);
  force.active(true);
  f.put(topics::headset_force.name, force, 12 * kSecond + 2'000'000);
  mri_msgs::msg::AdmittanceState s;
  s.header().stamp(stamp(12 * kSecond + 10'000'000));
  s.force_stamp(stamp(12 * kSecond));
  s.user_force().x(4);
  s.commanded_position().y(0.25);
  f.put(topics::control_state.name, s, 12 * kSecond + 12'000'000);
  mri_msgs::msg::VirtualForce keepalive = force;
  keepalive.header().stamp(stamp(12 * kSecond + 20'000'000));
  f.put(topics::headset_force.name, keepalive, 12 * kSecond + 20'500'000);
  mri_msgs::msg::AdmittanceState again = s;
  again.header().stamp(stamp(12 * kSecond + 20'000'000));
  f.put(topics::control_state.name, again, 12 * kSecond + 21'000'000);
  mri_msgs::msg::VirtualForce second = force;
  second.header().stamp(stamp(12 * kSecond + 31'000'000));
  second.input_stamp(stamp(12 * kSecond + 30'000'000));
  f.put(topics::headset_force.name, second, 12 * kSecond + 31'500'000);
  mri_msgs::msg::AdmittanceState later = s;
  later.header().stamp(stamp(12 * kSecond + 40'000'000));
  later.force_stamp(stamp(12 * kSecond + 31'000'000));
  f.put(topics::control_state.name, later, 12 * kSecond + 41'000'000);
  // A goal at 12.5 s; a local map of the cloud captured at 12.4 s, logged at 12.45 s.
  mri_msgs::msg::Goal g;
  g.goal_id(3);
  g.action(mri_msgs::msg::Goal_Constants::ACTION_SET);
  f.put(topics::planning_goal.name, g, 12 * kSecond + 500'000'000);
  mri_msgs::msg::LocalMap local;
  local.header().stamp(stamp(12 * kSecond + 400'000'000));
  local.resolution_m(0.1f);
  f.put(topics::map_local.name, local, 12 * kSecond + 450'000'000);
  // Voxels: two, one occupied.
  sensor_msgs::msg::PointCloud2 vox;
  const char* names[4] = {"x", "y", "z", "source"};
  for (std::uint32_t i = 0; i < 4; ++i) {
    sensor_msgs::msg::PointField pf;
    pf.name(names[i]);
    pf.offset(4 * i);
    pf.datatype(i < 3 ? sensor_msgs::msg::PointField_Constants::FLOAT32 : sensor_msgs::msg::PointField_Constants::UINT32);
    pf.count(1);
    vox.fields().push_back(pf);
  }
  vox.point_step(16);
  vox.width(2);
  vox.height(1);
  vox.data().resize(32, 0);
  const float x = 1.5f;
  const std::uint32_t src = 1;
  std::memcpy(&vox.data()[0], &x, 4);
  std::memcpy(&vox.data()[12], &src, 4);
  f.put(topics::map_voxels.name, vox, 13 * kSecond);
  // A service that restarted: two pids.
  mri_msgs::msg::ServiceStatus st;
  st.service("mapping");
  st.pid(100);
  f.put(topics::diagnostics.name, st, 13 * kSecond);
  st.pid(200);
  f.put(topics::diagnostics.name, st, 14 * kSecond);
  for (int i = 0; i < 3; ++i) f.put(topics::control_setpoint.name, mri_msgs::msg::Setpoint(), 14 * kSecond + i);
  f.w.write_metadata("mri.recorder", {{"end_ns", std::to_string(15 * kSecond)}, {"setpoints_received", "3"}, {"setpoints_lost", "0"}});
  f.w.close();

  RecordingReadStats stats;
  const Recording r = recording_from_mcap(f.path, 50, &stats);
  EXPECT_EQ(stats.undecodable, 0u);
  EXPECT_FALSE(stats.truncated);
  EXPECT_EQ(r.start_ns, 10 * kSecond);
  EXPECT_EQ(r.end_ns, 15 * kSecond);
  ASSERT_EQ(r.odometry.t.size(), 5u);  // 50 Hz of 100 Hz
  EXPECT_DOUBLE_EQ(r.odometry.t[0], 1.0);
  EXPECT_DOUBLE_EQ(r.odometry.p[1].x(), 2.0);
  ASSERT_EQ(r.state.t.size(), 3u);
  EXPECT_NEAR(r.state.t[0], 2.010, 1e-9);  // its own stamp
  EXPECT_EQ(r.state.commanded[0].y(), 0.25);
  using V = std::vector<double>;
  auto near = [](const V& got, const V& want) {
    if (got.size() != want.size()) return false;
    for (std::size_t i = 0; i < got.size(); ++i)
      if (std::abs(got[i] - want[i]) > 1e-9) return false;
    return true;
  };
  EXPECT_PRED2(near, r.pull.input_to_force_s, (V{0.0005, 0.001}));
  EXPECT_PRED2(near, r.pull.force_to_step_s, (V{0.010, 0.009}));
  EXPECT_TRUE(r.pull.step_to_setpoint_s.empty());  // the vehicle's trace is not joined yet
  // The vehicle's trace: the two steps' setpoints, the one of the step that started no chain, and a
  // line cut short.
  const std::string trace = f.path + ".trace";
  std::ofstream(trace) << 12 * kSecond + 10'000'000 << "," << 12 * kSecond + 11'500'000 << "\n"
                       << 12 * kSecond + 20'000'000 << "," << 12 * kSecond + 21'000'000 << "\n"
                       << 12 * kSecond + 40'000'000 << "," << 12 * kSecond + 42'500'000 << "\n"
                       << "12040";
  Recording joined = r;
  EXPECT_EQ(join_setpoint_trace(joined, trace), 1u);
  std::filesystem::remove(trace);
  EXPECT_PRED2(near, joined.pull.step_to_setpoint_s, (V{0.0015, 0.0025}));
  EXPECT_PRED2(near, joined.pull.input_to_setpoint_s, (V{0.012, 0.0125}));
  ASSERT_EQ(r.cloud_to_local_s.size(), 1u);
  EXPECT_NEAR(r.cloud_to_local_s[0], 0.050, 1e-9);
  EXPECT_FLOAT_EQ(static_cast<float>(r.resolution_m), 0.1f);
  ASSERT_EQ(r.goals.size(), 1u);
  EXPECT_NEAR(r.goals[0].t_s, 2.5, 1e-9);
  EXPECT_EQ(r.goals[0].id, 3u);
  ASSERT_EQ(r.voxels.size(), 2u);
  EXPECT_EQ(r.voxels[0].x, 1.5f);
  ASSERT_EQ(r.map_occupied.size(), 1u);
  EXPECT_EQ(r.map_occupied[0], 1u);
  EXPECT_EQ(r.services.at("mapping").pids, (std::vector<std::uint32_t>{100, 200}));
  EXPECT_EQ(r.setpoints_received, 3u);
}

TEST(RecordingMcap, AKilledRecordersFileIsReadAsFarAsItGoesAndItsTopicsFoundWithoutItsNamespace) {
  File f("/e2e_x", false);  // no metadata: the topics are found by the names they end with
  nav_msgs::msg::Odometry o;
  o.header().stamp(stamp(11 * kSecond));
  f.put(topics::robot_odometry.name, o, 11 * kSecond);
  f.put(topics::control_setpoint.name, mri_msgs::msg::Setpoint(), 11 * kSecond);
  const std::vector<std::uint8_t> junk{0, 1, 0, 0, 0xff};
  f.w.write(f.channels.at(topics::control_state.name), 11 * kSecond, 0, junk.data(), junk.size());
  f.w.flush();
  std::filesystem::copy_file(f.path, f.path + ".cut");  // as the writer left it: no summary yet
  f.w.close();
  RecordingReadStats stats;
  const Recording r = recording_from_mcap(f.path + ".cut", 50, &stats);
  std::filesystem::remove(f.path + ".cut");
  EXPECT_TRUE(stats.truncated);
  EXPECT_EQ(stats.undecodable, 1u);  // the junk, counted, not fatal
  EXPECT_EQ(r.start_ns, 11 * kSecond);  // the first message's time
  EXPECT_EQ(r.odometry.t.size(), 1u);
  EXPECT_EQ(r.setpoints_received, 1u);
}
