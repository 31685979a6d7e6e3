// The PX4 bridge as a real process against a stand-in autopilot written here from PX4's layouts:
// the pipeline's ENU setpoints arrive in NED, PX4's NED/FRD odometry comes back as ENU/FLU
// robot/odometry on the pipeline's clock, the proof of life follows the setpoints, and offboard is
// requested once they stream. Expected numbers are worked out by hand. The captured wire bytes of
// fmu/in/trajectory_setpoint and fmu/in/vehicle_command are decoded with a CDR walker driven by the
// field lists of PX4 v1.16's px4_msgs definitions, independently of the project's generated code.
#include <gtest/gtest.h>

#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <Eigen/Core>
#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <thread>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "msg/stamp.hpp"
#include "process.hpp"

namespace md = mri::dds;
namespace topics = mri::dds::topics;
using mri::test::bin_dir;
using mri::test::eventually;
using mri::test::Process;
using mri::test::test_env;
using namespace std::chrono_literals;

namespace {

constexpr double kPi = M_PI;
const std::string kPx4Ns = "/px4_t";

// A reader type that keeps each sample's serialized bytes as they came off the wire.
struct RawSample {
  std::vector<std::uint8_t> bytes;
};
class RawType : public eprosima::fastdds::dds::TopicDataType {
 public:
  explicit RawType(const std::string& name) {
    setName(name.c_str());
    m_typeSize = 65536;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    auto* s = static_cast<RawSample*>(data);
    std::memcpy(payload->data, s->bytes.data(), s->bytes.size());
    payload->length = static_cast<std::uint32_t>(s->bytes.size());
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    auto* s = static_cast<RawSample*>(data);
    s->bytes.assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size()); };
  }
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

// XCDR1 (what ROS 2 and PX4's agent speak): a 4-byte encapsulation header, then each primitive at an
// offset that is a multiple of its size, counted from the end of the header.
struct Field {
  const char* name;
  const char* type;  // px4_msgs .msg primitive: uint64 float32 float64 uint32 uint16 uint8 bool
  int count;         // array length (1 for a scalar)
};
std::size_t size_of(const std::string& t) {
  if (t == "uint64" || t == "float64") return 8;
  if (t == "float32" || t == "uint32") return 4;
  if (t == "uint16") return 2;
  return 1;
}
std::map<std::string, std::vector<double>> decode(const std::vector<std::uint8_t>& wire, const std::vector<Field>& fields,
                                                  std::size_t* body_size) {
  EXPECT_GE(wire.size(), 4u);
  EXPECT_EQ(wire[0], 0x00);
  EXPECT_EQ(wire[1], 0x01);  // CDR_LE
  std::size_t at = 0;
  const std::uint8_t* body = wire.data() + 4;
  std::map<std::string, std::vector<double>> out;
  for (const auto& f : fields) {
    const std::size_t n = size_of(f.type);
    at = (at + n - 1) / n * n;
    for (int i = 0; i < f.count; ++i, at += n) {
      EXPECT_LE(4 + at + n, wire.size()) << f.name;
      if (4 + at + n > wire.size()) return out;
      const std::string t = f.type;
      double v = 0;
      if (t == "uint64") { std::uint64_t x; std::memcpy(&x, body + at, 8); v = static_cast<double>(x); }
      else if (t == "float64") std::memcpy(&v, body + at, 8);
      else if (t == "float32") { float x; std::memcpy(&x, body + at, 4); v = x; }
      else if (t == "uint32") { std::uint32_t x; std::memcpy(&x, body + at, 4); v = x; }
      else if (t == "uint16") { std::uint16_t x; std::memcpy(&x, body + at, 2); v = x; }
      else v = body[at];
      out[f.name].push_back(v);
    }
  }
  *body_size = at;
  return out;
}
// px4_msgs/msg/TrajectorySetpoint.msg and VehicleCommand.msg of PX4 v1.16, field by field.
const std::vector<Field> kTrajectorySetpointMsg = {{"timestamp", "uint64", 1},     {"position", "float32", 3},
                                                   {"velocity", "float32", 3},     {"acceleration", "float32", 3},
                                                   {"jerk", "float32", 3},         {"yaw", "float32", 1},
                                                   {"yawspeed", "float32", 1}};
const std::vector<Field> kVehicleCommandMsg = {
    {"timestamp", "uint64", 1},     {"param1", "float32", 1},        {"param2", "float32", 1},
    {"param3", "float32", 1},       {"param4", "float32", 1},        {"param5", "float64", 1},
    {"param6", "float64", 1},       {"param7", "float32", 1},        {"command", "uint32", 1},
    {"target_system", "uint8", 1},  {"target_component", "uint8", 1}, {"source_system", "uint8", 1},
    {"source_component", "uint16", 1}, {"confirmation", "uint8", 1}, {"from_external", "bool", 1}};

template <class T>
struct Latest {
  std::mutex mutex;
  std::optional<T> value;
  int count = 0;
  void set(const T& v) {
    std::lock_guard<std::mutex> l(mutex);
    value = v;
    ++count;
  }
  std::optional<T> get() {
    std::lock_guard<std::mutex> l(mutex);
    return value;
  }
  int n() {
    std::lock_guard<std::mutex> l(mutex);
    return count;
  }
};

mri_msgs::msg::Setpoint enu_setpoint() {
  mri_msgs::msg::Setpoint sp;
  sp.position().x(1);
  sp.position().y(2);
  sp.position().z(3);
  sp.velocity().x(0.5);
  sp.velocity().y(-0.5);
  sp.velocity().z(0.2);
  sp.acceleration().x(0.1);
  sp.acceleration().y(0.2);
  sp.acceleration().z(-0.3);
  sp.yaw_rad(0.3);
  sp.yaw_rate_rad_s(0.4);
  return sp;
}

}  // namespace

TEST(Px4Bridge, SetpointsGoOutInNedOdometryComesBackInEnuAndTheProofOfLifeFollowsTheSetpoints) {
  const std::string dir = ::testing::TempDir();
  std::ofstream(dir + "px4_bridge.yaml") << "px4_bridge:\n  px4_namespace: " << kPx4Ns
                                         << "\n  request_offboard: true\n  request_after_s: 0.5\n  request_period_s: 0.5\n";
  Process bridge({bin_dir() + "/mri_px4_bridge", "--config", dir + "px4_bridge.yaml"}, test_env());
  md::Participant p(mri::test::dds_config(), "autopilot");
  auto px4 = [](const char* t) { return kPx4Ns + "/" + t; };
  // The autopilot's side.
  Latest<px4_msgs::msg::TrajectorySetpoint> trajectory;
  Latest<px4_msgs::msg::OffboardControlMode> control_mode;
  Latest<px4_msgs::msg::VehicleCommand> command;
  md::Reader<px4_msgs::msg::TrajectorySetpoint> tr(p, px4("fmu/in/trajectory_setpoint"), md::QosProfile::px4_in,
                                                   [&](const auto& m, const auto&) { trajectory.set(m); });
  md::Reader<px4_msgs::msg::OffboardControlMode> cr(p, px4("fmu/in/offboard_control_mode"), md::QosProfile::px4_in,
                                                    [&](const auto& m, const auto&) { control_mode.set(m); });
  md::Reader<px4_msgs::msg::VehicleCommand> vr(p, px4("fmu/in/vehicle_command"), md::QosProfile::px4_command,
                                               [&](const auto& m, const auto&) { command.set(m); });
  md::Writer<px4_msgs::msg::VehicleOdometry> odometry_out(p, px4("fmu/out/vehicle_odometry"), md::QosProfile::px4_out);
  md::Writer<px4_msgs::msg::VehicleStatus> status_out(p, px4("fmu/out/vehicle_status_v1"), md::QosProfile::px4_out);
  // The raw wire, through a type that only keeps bytes, in a participant of its own (a participant
  // keeps the first type registered under a name, and `tr` registered the generated one).
  md::Participant capture(mri::test::dds_config(), "capture");
  Latest<std::vector<std::uint8_t>> raw_trajectory, raw_command;
  // Data sharing hands a reader the writer's own buffer; these readers want the serialized bytes.
  eprosima::fastdds::dds::DataReaderQos raw_qos = capture.reader_qos(md::QosProfile::px4_in);
  raw_qos.data_sharing().off();
  eprosima::fastdds::dds::DataReaderQos raw_command_qos = capture.reader_qos(md::QosProfile::px4_command);
  raw_command_qos.data_sharing().off();
  md::ReaderBase raw_tr(capture, "rt" + px4("fmu/in/trajectory_setpoint"),
                        eprosima::fastdds::dds::TypeSupport(new RawType("px4_msgs::msg::dds_::TrajectorySetpoint_")), raw_qos,
                        [&](md::ReaderBase& r) {
                          RawSample s;
                          while (r.take_untyped(&s)) raw_trajectory.set(s.bytes);
                        },
                        {});
  md::ReaderBase raw_vc(capture, "rt" + px4("fmu/in/vehicle_command"),
                        eprosima::fastdds::dds::TypeSupport(new RawType("px4_msgs::msg::dds_::VehicleCommand_")),
                        raw_command_qos,
                        [&](md::ReaderBase& r) {
                          RawSample s;
                          while (r.take_untyped(&s)) raw_command.set(s.bytes);
                        },
                        {});
  // The pipeline's side.
  md::Writer<mri_msgs::msg::Setpoint> setpoints(p, topics::control_setpoint);
  Latest<nav_msgs::msg::Odometry> odometry;
  md::Reader<nav_msgs::msg::Odometry> odr(p, topics::robot_odometry, [&](const auto& m, const auto&) { odometry.set(m); });
  Latest<mri_msgs::msg::ServiceStatus> diag;
  md::Reader<mri_msgs::msg::ServiceStatus> dr(p, topics::diagnostics, [&](const auto& m, const auto&) {
    if (m.service() == "px4_bridge") diag.set(m);
  });
  ASSERT_TRUE(setpoints.wait_for_matched(1, 20s)) << bridge.output();
  ASSERT_TRUE(tr.wait_for_matched(1, 10s)) << bridge.output();
  ASSERT_TRUE(odometry_out.wait_for_matched(1, 10s)) << bridge.output();

  // Odometry first, so the bridge knows PX4's clock: PX4 booted 1000 s ago.
  const auto px4_boot = std::chrono::steady_clock::now() - 1000s;
  auto px4_now_us = [&] {
    return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - px4_boot).count());
  };
  px4_msgs::msg::VehicleOdometry o;
  o.pose_frame(1);  // NED
  o.position({2, 1, -3});
  o.q({1, 0, 0, 0});  // facing north, level
  o.velocity_frame(1);
  o.velocity({1, 0, 0.5});  // north 1 m/s, sinking 0.5 m/s
  o.angular_velocity({0.1f, 0.2f, 0.3f});
  px4_msgs::msg::VehicleStatus st;
  st.arming_state(2);
  st.nav_state(4);  // AUTO_LOITER: the pilot has not switched to offboard
  const auto setpoint = enu_setpoint();
  const auto t_end = std::chrono::steady_clock::now() + 2s;
  std::uint64_t stamp_us = 0;
  mri::Nanoseconds sent_local_ns = 0;
  while (std::chrono::steady_clock::now() < t_end) {
    stamp_us = px4_now_us();
    o.timestamp(stamp_us);
    o.timestamp_sample(stamp_us);
    sent_local_ns = mri::SystemClock().now_ns();
    odometry_out.write(o);
    st.timestamp(stamp_us);
    status_out.write(st);
    setpoints.write(setpoint);
    std::this_thread::sleep_for(20ms);
  }

  // TrajectorySetpoint in NED: ENU (1, 2, 3) -> (2, 1, -3); velocity (0.5, -0.5, 0.2) -> (-0.5, 0.5,
  // -0.2); acceleration (0.1, 0.2, -0.3) -> (0.2, 0.1, 0.3); yaw 0.3 from east -> pi/2 - 0.3 from
  // north; yaw rate 0.4 about up -> -0.4 about down; jerk not controlled (NaN).
  const auto t = trajectory.get();
  ASSERT_TRUE(t) << bridge.output();
  EXPECT_FLOAT_EQ(t->position()[0], 2);
  EXPECT_FLOAT_EQ(t->position()[1], 1);
  EXPECT_FLOAT_EQ(t->position()[2], -3);
  EXPECT_FLOAT_EQ(t->velocity()[0], -0.5);
  EXPECT_FLOAT_EQ(t->velocity()[1], 0.5);
  EXPECT_FLOAT_EQ(t->velocity()[2], -0.2);
  EXPECT_FLOAT_EQ(t->acceleration()[0], 0.2);
  EXPECT_FLOAT_EQ(t->acceleration()[1], 0.1);
  EXPECT_FLOAT_EQ(t->acceleration()[2], 0.3);
  EXPECT_FLOAT_EQ(t->yaw(), static_cast<float>(kPi / 2 - 0.3));
  EXPECT_FLOAT_EQ(t->yawspeed(), -0.4f);
  EXPECT_TRUE(std::isnan(t->jerk()[0]));
  // Stamped on PX4's clock (about 1000 s since its boot), not the pipeline's.
  EXPECT_NEAR(static_cast<double>(t->timestamp()) * 1e-6, static_cast<double>(px4_now_us()) * 1e-6, 1.0);

  // Proof of life: position control, and more than the 2 Hz PX4 needs over the 2 s.
  const auto cm = control_mode.get();
  ASSERT_TRUE(cm);
  EXPECT_TRUE(cm->position());
  EXPECT_FALSE(cm->velocity());
  EXPECT_FALSE(cm->attitude());
  EXPECT_GE(control_mode.n(), 5);

  // Offboard requested once the stream ran 0.5 s: DO_SET_MODE, custom mode, PX4 main mode 6.
  const auto c = command.get();
  ASSERT_TRUE(c) << bridge.output();
  EXPECT_EQ(c->command(), 176u);
  EXPECT_FLOAT_EQ(c->param1(), 1);
  EXPECT_FLOAT_EQ(c->param2(), 6);
  EXPECT_EQ(c->target_system(), 1);
  EXPECT_TRUE(c->from_external());

  // robot/odometry in ENU/FLU: position (1, 2, 3); facing north is ENU yaw pi/2 = (w, z) = (cos pi/4,
  // sin pi/4); flying forward 1 m/s and sinking 0.5 m/s is body FLU (1, 0, -0.5); FRD rates (0.1,
  // 0.2, 0.3) are FLU (0.1, -0.2, -0.3).
  const auto od = odometry.get();
  ASSERT_TRUE(od) << bridge.output();
  const auto& pose = od->pose().pose();
  EXPECT_NEAR(pose.position().x(), 1, 1e-6);
  EXPECT_NEAR(pose.position().y(), 2, 1e-6);
  EXPECT_NEAR(pose.position().z(), 3, 1e-6);
  EXPECT_NEAR(std::abs(pose.orientation().w()), std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(std::abs(pose.orientation().z()), std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(pose.orientation().w() * pose.orientation().z(), 0.5, 1e-6);  // same sign: +pi/2, not -pi/2
  const auto& tw = od->twist().twist();
  EXPECT_NEAR(tw.linear().x(), 1, 1e-6);
  EXPECT_NEAR(tw.linear().y(), 0, 1e-6);
  EXPECT_NEAR(tw.linear().z(), -0.5, 1e-6);
  EXPECT_NEAR(tw.angular().x(), 0.1, 1e-6);
  EXPECT_NEAR(tw.angular().y(), -0.2, 1e-6);
  EXPECT_NEAR(tw.angular().z(), -0.3, 1e-6);
  // Its stamp is the sample's PX4 time on the pipeline's clock: close to when it was sent, not 1000 s ago.
  EXPECT_NEAR(static_cast<double>(mri::msg::to_ns(od->header().stamp()) - sent_local_ns) * 1e-9, 0.0, 0.5);

  // The captured bytes decode with px4_msgs' TrajectorySetpoint.msg: 64 bytes of body, the same values.
  const auto wire = raw_trajectory.get();
  ASSERT_TRUE(wire);
  std::size_t body = 0;
  auto f = decode(*wire, kTrajectorySetpointMsg, &body);
  EXPECT_EQ(body, 64u);
  EXPECT_EQ(wire->size(), 4u + 64u);
  EXPECT_FLOAT_EQ(f["position"][0], 2);
  EXPECT_FLOAT_EQ(f["position"][1], 1);
  EXPECT_FLOAT_EQ(f["position"][2], -3);
  EXPECT_FLOAT_EQ(f["velocity"][2], -0.2f);
  EXPECT_FLOAT_EQ(f["acceleration"][0], 0.2f);
  EXPECT_TRUE(std::isnan(f["jerk"][1]));
  EXPECT_FLOAT_EQ(f["yaw"][0], static_cast<float>(kPi / 2 - 0.3));
  EXPECT_FLOAT_EQ(f["yawspeed"][0], -0.4f);
  EXPECT_GT(f["timestamp"][0], 999e6);  // microseconds since PX4's boot
  // ... and VehicleCommand.msg: float64 params on 8-byte offsets, source_component on 2: 56 bytes.
  const auto wire_cmd = raw_command.get();
  ASSERT_TRUE(wire_cmd);
  f = decode(*wire_cmd, kVehicleCommandMsg, &body);
  EXPECT_EQ(body, 56u);
  EXPECT_EQ(f["command"][0], 176);
  EXPECT_EQ(f["param1"][0], 1);
  EXPECT_EQ(f["param2"][0], 6);
  EXPECT_EQ(f["target_system"][0], 1);
  EXPECT_EQ(f["source_component"][0], 1);
  EXPECT_EQ(f["from_external"][0], 1);

  // PX4 reports offboard: the bridge stops asking, and diagnostics say so.
  st.nav_state(14);
  const int commands_before = command.n();
  for (int k = 0; k < 75; ++k) {  // 1.5 s more of everything
    st.timestamp(px4_now_us());
    status_out.write(st);
    setpoints.write(setpoint);
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_LE(command.n(), commands_before + 1);  // at most one was already on its way
  EXPECT_TRUE(eventually([&] {
    const auto d = diag.get();
    return d && d->message().find("PX4 armed, OFFBOARD") != std::string::npos;
  }, 3s)) << (diag.get() ? diag.get()->message() : std::string("no diagnostics"));

  // Setpoints stop: so does the proof of life, and PX4's own fail-safe would act.
  std::this_thread::sleep_for(600ms);  // longer than setpoint_timeout_s (0.3 s)
  const int proofs = control_mode.n();
  std::this_thread::sleep_for(1s);
  EXPECT_EQ(control_mode.n(), proofs);
  EXPECT_TRUE(bridge.wait_for_output("proof of life off", 2s)) << bridge.output();
}

TEST(Px4Bridge, BadInputIsCountedAndNeverForwarded) {
  const std::string dir = ::testing::TempDir();
  std::ofstream(dir + "px4_bridge_bad.yaml") << "px4_bridge:\n  px4_namespace: " << kPx4Ns << "\n";
  Process bridge({bin_dir() + "/mri_px4_bridge", "--config", dir + "px4_bridge_bad.yaml"}, test_env());
  md::Participant p(mri::test::dds_config(), "autopilot");
  auto px4 = [](const char* t) { return kPx4Ns + "/" + t; };
  Latest<px4_msgs::msg::TrajectorySetpoint> trajectory;
  md::Reader<px4_msgs::msg::TrajectorySetpoint> tr(p, px4("fmu/in/trajectory_setpoint"), md::QosProfile::px4_in,
                                                   [&](const auto& m, const auto&) { trajectory.set(m); });
  md::Writer<px4_msgs::msg::VehicleOdometry> odometry_out(p, px4("fmu/out/vehicle_odometry"), md::QosProfile::px4_out);
  md::Writer<mri_msgs::msg::Setpoint> setpoints(p, topics::control_setpoint);
  Latest<nav_msgs::msg::Odometry> odometry;
  md::Reader<nav_msgs::msg::Odometry> odr(p, topics::robot_odometry, [&](const auto& m, const auto&) { odometry.set(m); });
  Latest<mri_msgs::msg::ServiceStatus> diag;
  md::Reader<mri_msgs::msg::ServiceStatus> dr(p, topics::diagnostics, [&](const auto& m, const auto&) {
    if (m.service() == "px4_bridge") diag.set(m);
  });
  ASSERT_TRUE(setpoints.wait_for_matched(1, 20s)) << bridge.output();
  ASSERT_TRUE(odometry_out.wait_for_matched(1, 10s)) << bridge.output();
  ASSERT_TRUE(tr.wait_for_matched(1, 10s)) << bridge.output();
  auto sp = enu_setpoint();
  sp.position().x(NAN);
  px4_msgs::msg::VehicleOdometry nan_position;
  nan_position.pose_frame(1);
  nan_position.position({NAN, 0, 0});
  nan_position.q({1, 0, 0, 0});
  px4_msgs::msg::VehicleOdometry zero_q;
  zero_q.pose_frame(1);
  zero_q.q({0, 0, 0, 0});
  px4_msgs::msg::VehicleOdometry bad_frame;
  bad_frame.pose_frame(9);
  bad_frame.q({1, 0, 0, 0});
  // Odometry is best effort, newest wins: of three back to back, at least one is read each round.
  for (int k = 0; k < 25; ++k) {
    setpoints.write(sp);
    auto yaw_inf = enu_setpoint();
    yaw_inf.yaw_rad(INFINITY);
    setpoints.write(yaw_inf);
    for (auto* m : {&nan_position, &zero_q, &bad_frame}) {
      m->timestamp(1000000 + k * 20000);
      odometry_out.write(*m);
    }
    std::this_thread::sleep_for(20ms);
  }
  auto counter = [&](const std::string& name) -> std::uint64_t {
    const auto d = diag.get();
    if (!d) return 0;
    for (const auto& c : d->counters())
      if (c.name() == name) return c.value();
    return 0;
  };
  EXPECT_TRUE(eventually([&] { return counter("rejected.setpoint_nonfinite") >= 40 && counter("rejected.px4_odometry") >= 25; }, 4s))
      << "setpoints " << counter("rejected.setpoint_nonfinite") << ", odometry " << counter("rejected.px4_odometry") << "\n"
      << bridge.output();
  EXPECT_FALSE(trajectory.get());  // nothing non-finite reached PX4
  EXPECT_FALSE(odometry.get());    // nor the pipeline
  EXPECT_TRUE(bridge.running());
  // And a good setpoint still goes through.
  for (int k = 0; k < 10; ++k) {
    setpoints.write(enu_setpoint());
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(eventually([&] { return trajectory.get().has_value(); }, 2s));
}

// The whole PX4 path with processes only: the simulator as PX4, the bridge, and `mri px4` as the
// pilot's ground station. The pilot switches to offboard; the drone flies the pipeline's setpoints;
// when they stop, the bridge's proof of life stops and the autopilot's own fail-safe holds.
TEST(Px4Bridge, ThePilotSwitchesToOffboardTheDroneFliesAndPx4FailsSafeWhenSetpointsStop) {
  const std::string dir = ::testing::TempDir();
  std::ofstream(dir + "px4_world.yaml") << "world:\n  boxes: []\ndrone:\n  start_m: [0, 0, 1.0]\n";
  std::ofstream(dir + "px4_sim.yaml") << "sim:\n  scenario: " << dir << "px4_world.yaml\n  autopilot: px4\n  camera_rate_hz: 0\n";
  std::ofstream(dir + "px4_bridge_pilot.yaml") << "px4_bridge: {}\n";
  Process sim({bin_dir() + "/mri_sim_drone", "--config", dir + "px4_sim.yaml"}, test_env());
  Process bridge({bin_dir() + "/mri_px4_bridge", "--config", dir + "px4_bridge_pilot.yaml"}, test_env());
  auto mri_px4 = [&](std::vector<std::string> args, std::string* out) {
    std::vector<std::string> argv = {bin_dir() + "/mri", "px4"};
    argv.insert(argv.end(), args.begin(), args.end());
    Process p(argv, test_env());
    const int status = p.wait(std::chrono::seconds(30));
    *out = p.output();
    return status;
  };
  std::string out;
  ASSERT_EQ(mri_px4({"status", "--wait", "10"}, &out), 0) << out << sim.output();
  EXPECT_NE(out.find("PX4: armed, AUTO_LOITER (4)"), std::string::npos) << out;
  // Offboard before any setpoint: PX4 refuses (no OffboardControlMode stream).
  EXPECT_EQ(mri_px4({"offboard", "--wait", "2"}, &out), 1) << out;
  EXPECT_NE(out.find("did not report offboard"), std::string::npos) << out;

  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<mri_msgs::msg::Setpoint> setpoints(p, topics::control_setpoint);
  Latest<nav_msgs::msg::Odometry> odometry;
  md::Reader<nav_msgs::msg::Odometry> odr(p, topics::robot_odometry, [&](const auto& m, const auto&) { odometry.set(m); });
  ASSERT_TRUE(setpoints.wait_for_matched(1, 20s)) << bridge.output();
  ASSERT_TRUE(eventually([&] { return odometry.get().has_value(); }, 10s)) << bridge.output();
  std::atomic<bool> streaming{true};
  std::thread stream([&] {
    mri_msgs::msg::Setpoint sp;
    sp.position().x(1.0);
    sp.position().y(0.5);
    sp.position().z(1.2);
    sp.yaw_rad(0.5);
    while (streaming.load()) {
      setpoints.write(sp);
      std::this_thread::sleep_for(20ms);
    }
  });
  const int offboard = mri_px4({"offboard", "--wait", "5"}, &out);
  EXPECT_EQ(offboard, 0) << out << sim.output();
  EXPECT_NE(out.find("OFFBOARD (14)"), std::string::npos) << out;
  auto position = [&] {
    const auto o = odometry.get();
    return o ? Eigen::Vector3d(o->pose().pose().position().x(), o->pose().pose().position().y(), o->pose().pose().position().z())
             : Eigen::Vector3d::Constant(NAN);
  };
  // The drone goes to the ENU setpoint, seen through PX4's NED odometry and the bridge.
  EXPECT_TRUE(eventually([&] { return (position() - Eigen::Vector3d(1.0, 0.5, 1.2)).norm() < 0.05; }, 10s))
      << position().transpose() << "\n" << sim.output();
  const auto o = odometry.get();
  ASSERT_TRUE(o);
  const double yaw = 2 * std::atan2(o->pose().pose().orientation().z(), o->pose().pose().orientation().w());
  EXPECT_NEAR(std::remainder(yaw - 0.5, 2 * kPi), 0, 0.05);  // ENU yaw 0.5 went out as NED pi/2 - 0.5 and came back

  // Setpoints stop: no more proof of life, and the autopilot leaves offboard on its own.
  streaming.store(false);
  stream.join();
  const Eigen::Vector3d stopped_at = position();
  EXPECT_TRUE(bridge.wait_for_output("proof of life off", 3s)) << bridge.output();
  EXPECT_TRUE(sim.wait_for_output("offboard signal lost: fail-safe, AUTO_LOITER", 5s)) << sim.output();
  ASSERT_EQ(mri_px4({"status"}, &out), 0) << out;
  EXPECT_NE(out.find("AUTO_LOITER (4), FAILSAFE"), std::string::npos) << out;
  std::this_thread::sleep_for(1s);
  EXPECT_LT((position() - stopped_at).norm(), 0.15) << "it holds where it was";
  // The pilot's ground station: disarming in flight is refused, landing works.
  EXPECT_EQ(mri_px4({"disarm", "--wait", "2"}, &out), 1) << out;
  EXPECT_EQ(mri_px4({"arm"}, &out), 64) << out;  // arming needs --yes
  EXPECT_EQ(mri_px4({"land", "--wait", "5"}, &out), 0) << out;
  EXPECT_TRUE(eventually([&] { return position().z() < 0.1; }, 10s)) << position().transpose();
  EXPECT_TRUE(sim.wait_for_output("landed, disarmed", 5s)) << sim.output();
}
