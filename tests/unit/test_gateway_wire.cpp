// The gateway's wire unit: the table of bridged topics against the DDS topics, and the codecs of what
// goes out, in W and in SR. The SR frame here: T_W^SR with SR at (1, 2, 0) in W and turned 90 degrees
// about z, so a point (x, y, z) of W is (y - 2, 1 - x, z) in SR and a vector (x, y, z) is (y, -x, z).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>

#include "dds/topics.hpp"
#include "gateway_wire.hpp"
#include "headset_messages.hpp"

using namespace mri::gateway;
using Eigen::Vector3d;
namespace topics = mri::dds::topics;

namespace {

wire::OutFrame sr() {
  const Eigen::Isometry3d sr_to_world = Eigen::Translation3d(1, 2, 0) * Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ());
  return wire::OutFrame{sr_to_world.inverse()};
}

Vector3d xyz(const Json& j) { return {j.at("x").get<double>(), j.at("y").get<double>(), j.at("z").get<double>()}; }

geometry_msgs::msg::Vector3 v3(double x, double y, double z) {
  geometry_msgs::msg::Vector3 v;
  v.x(x), v.y(y), v.z(z);
  return v;
}
geometry_msgs::msg::Point pt(double x, double y, double z) {
  geometry_msgs::msg::Point p;
  p.x(x), p.y(y), p.z(z);
  return p;
}

// "nav_msgs::msg::dds_::Odometry_" -> "nav_msgs/msg/Odometry"
template <class Msg>
std::string ros_type_of() {
  std::string n = typename mri::dds::PubSubTypeOf<Msg>::type().getName();
  const std::string dds = "::dds_::";
  const auto at = n.find(dds);
  if (at != std::string::npos) n.replace(at, dds.size(), "::");
  if (!n.empty() && n.back() == '_') n.pop_back();
  std::string out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (n.compare(i, 2, "::") == 0) {
      out += '/';
      ++i;
    } else {
      out += n[i];
    }
  }
  return out;
}

template <class Msg>
void expect_output_row(const mri::dds::TopicDef<Msg>& def) {
  const wire::BridgedTopic* row = wire::bridged(def.name);
  ASSERT_NE(row, nullptr) << def.name;
  EXPECT_EQ(row->direction, wire::Direction::out) << def.name;
  EXPECT_EQ(std::string(row->ros_type), ros_type_of<Msg>()) << def.name;
}

}  // namespace

TEST(GatewayWire, TheTableNamesEachTopicOnceAndItsOutputsMatchTheirDdsTopicAndType) {
  std::set<std::string> names;
  for (const auto& t : wire::kBridgedTopics) EXPECT_TRUE(names.insert(t.name).second) << t.name << " twice";
  expect_output_row(topics::robot_odometry);
  expect_output_row(topics::planning_path);
  expect_output_row(topics::control_state);
  expect_output_row(topics::planning_status);
  expect_output_row(topics::map_voxels);
  expect_output_row(topics::map_mesh);
  expect_output_row(topics::diagnostics);
  expect_output_row(topics::headset_force);
  EXPECT_EQ(wire::bridged("control/setpoint"), nullptr);  // the control path is not for clients
  EXPECT_EQ(ros_type_of<nav_msgs::msg::Odometry>(), "nav_msgs/msg/Odometry");
}

TEST(GatewayWire, TheInputsAreTheHeadsetsAndOnlyTheCommandsAreLatched) {
  std::set<std::string> in, latched;
  for (const auto& t : wire::kBridgedTopics)
    if (t.direction == wire::Direction::in) {
      in.insert(t.name);
      if (t.latched) latched.insert(t.name);
    }
  EXPECT_EQ(in.size(), 9u);
  for (const auto& n : in) EXPECT_EQ(n.rfind("headset/", 0), 0u) << n;
  EXPECT_EQ(latched, (std::set<std::string>{"headset/goal", "headset/cancel_goal", "headset/mode", "headset/clear_map"}));
}

TEST(GatewayWire, PointsTakeTheTranslationAndVectorsOnlyTheRotation) {
  mri_msgs::msg::AdmittanceState m;
  m.commanded_position(pt(1, 0, 1));
  m.reference_position(pt(0, 0, 0));
  m.commanded_velocity(v3(1, 0, 0));
  m.user_force(v3(0, 2, 0));
  m.damping(v3(5, 6, 7));
  const Json w = wire::to_json(m, wire::OutFrame{}), s = wire::to_json(m, sr());
  EXPECT_TRUE(xyz(w["commanded_position"]).isApprox(Vector3d(1, 0, 1)));
  EXPECT_TRUE(xyz(s["commanded_position"]).isApprox(Vector3d(-2, 0, 1), 1e-12));
  EXPECT_TRUE(xyz(s["reference_position"]).isApprox(Vector3d(-2, 1, 0), 1e-12));
  EXPECT_TRUE(xyz(s["commanded_velocity"]).isApprox(Vector3d(0, -1, 0), 1e-12));
  EXPECT_TRUE(xyz(s["user_force"]).isApprox(Vector3d(2, 0, 0), 1e-12));
  EXPECT_TRUE(xyz(s["damping"]).isApprox(Vector3d(5, 6, 7)));  // per axis, not a vector: as it is
}

TEST(GatewayWire, OdometryTurnsItsPoseAndKeepsItsBodyTwistAndCovariances) {
  nav_msgs::msg::Odometry m;
  m.pose().pose().position(pt(1, 3, 0.5));
  m.pose().pose().orientation().w(1.0);
  m.twist().twist().linear(v3(0.5, 0, 0));
  m.pose().covariance()[0] = 0.01;
  m.twist().covariance()[35] = 0.2;
  const Json s = wire::to_json(m, sr());
  EXPECT_TRUE(xyz(s["pose"]["pose"]["position"]).isApprox(Vector3d(1, 0, 0.5), 1e-12));
  // The identity attitude of W seen from SR: turned by -90 degrees about z.
  const Json& q = s["pose"]["pose"]["orientation"];
  EXPECT_NEAR(q["w"].get<double>(), std::cos(M_PI / 4), 1e-12);
  EXPECT_NEAR(q["z"].get<double>(), -std::sin(M_PI / 4), 1e-12);
  EXPECT_TRUE(xyz(s["twist"]["twist"]["linear"]).isApprox(Vector3d(0.5, 0, 0)));
  EXPECT_EQ(s["pose"]["covariance"][0].get<double>(), 0.01);
  EXPECT_EQ(s["twist"]["covariance"][35].get<double>(), 0.2);
  EXPECT_EQ(s["pose"]["covariance"].size(), 36u);
}

TEST(GatewayWire, PathStatusAndForceGoIntoTheFrame) {
  nav_msgs::msg::Path path;
  geometry_msgs::msg::PoseStamped p;
  p.pose().position(pt(3, 2, 1));
  path.poses().push_back(p);
  EXPECT_TRUE(xyz(wire::to_json(path, sr())["poses"][0]["pose"]["position"]).isApprox(Vector3d(0, -2, 1), 1e-12));
  mri_msgs::msg::PlannerStatus st;
  st.goal(pt(1, 2, 1));
  st.state(2);
  const Json js = wire::to_json(st, sr());
  EXPECT_TRUE(xyz(js["goal"]).isApprox(Vector3d(0, 0, 1), 1e-12));
  EXPECT_EQ(js["state"].get<int>(), 2);
  mri_msgs::msg::VirtualForce f;
  f.force(v3(0, 0, 3));
  f.marker_position(pt(1, 2, 0));
  f.marker_velocity(v3(1, 1, 0));
  const Json jf = wire::to_json(f, sr());
  EXPECT_TRUE(xyz(jf["force"]).isApprox(Vector3d(0, 0, 3)));
  EXPECT_TRUE(xyz(jf["marker_position"]).isApprox(Vector3d(0, 0, 0), 1e-12));
  EXPECT_TRUE(xyz(jf["marker_velocity"]).isApprox(Vector3d(1, -1, 0), 1e-12));
}

TEST(GatewayWire, AMeshTurnsVerticesAndNormalsAndSendsItsColoursAsBase64) {
  mri_msgs::msg::Mesh m;
  m.vertices({1.0f, 2.0f, 0.0f, 2.0f, 2.0f, 0.0f});
  m.normals({0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f});
  m.colors({255, 0, 16});
  m.triangles({0, 1, 0});
  const Json j = wire::to_json(m, sr());
  const auto v = j["vertices"].get<std::vector<float>>(), n = j["normals"].get<std::vector<float>>();
  ASSERT_EQ(v.size(), 6u);
  EXPECT_NEAR(v[0], 0.0f, 1e-6);
  EXPECT_NEAR(v[1], 0.0f, 1e-6);
  EXPECT_NEAR(v[3], 0.0f, 1e-6);
  EXPECT_NEAR(v[4], -1.0f, 1e-6);
  EXPECT_NEAR(n[0], 1.0f, 1e-6);  // (0, 1, 0) -> (1, 0, 0): no translation
  EXPECT_NEAR(n[1], 0.0f, 1e-6);
  EXPECT_NEAR(n[5], 1.0f, 1e-6);
  EXPECT_EQ(j["colors"].get<std::string>(), "/wAQ");
  EXPECT_EQ(std::string(wire::bridged("map/mesh")->binary_field), "colors");
}

TEST(GatewayWire, VoxelsGoOutAsAPointCloud2OfSixteenBytesAPoint) {
  std::vector<Voxel> voxels(2);
  voxels[0].x = 1, voxels[0].y = 2, voxels[0].z = 0.5f, voxels[0].source = 1;
  voxels[1].x = 3, voxels[1].y = 2, voxels[1].z = 1.0f, voxels[1].source = 3;
  const Json j = wire::voxels_json(voxels, std_msgs::msg::Header(), sr());
  EXPECT_EQ(j["width"].get<int>(), 2);
  EXPECT_EQ(j["point_step"].get<int>(), 16);
  EXPECT_EQ(j["row_step"].get<int>(), 32);
  EXPECT_EQ(j["fields"][3]["name"].get<std::string>(), "source");
  std::vector<std::uint8_t> data;
  ASSERT_TRUE(base64_decode(j["data"].get<std::string>(), data));
  ASSERT_EQ(data.size(), 32u);
  float p[3];
  std::uint32_t source;
  std::memcpy(p, &data[16], 12);
  std::memcpy(&source, &data[28], 4);
  EXPECT_NEAR(p[0], 0.0f, 1e-6);  // (3, 2, 1) in W -> (0, -2, 1) in SR
  EXPECT_NEAR(p[1], -2.0f, 1e-6);
  EXPECT_NEAR(p[2], 1.0f, 1e-6);
  EXPECT_EQ(source, 3u);
  EXPECT_EQ(std::string(wire::bridged("map/voxels")->binary_field), "data");
}

TEST(GatewayWire, TheHeadsetsInputBecomesTheDdsCommands) {
  const mri_msgs::msg::Goal g = wire::goal_set(7, Vector3d(1, 2, 0.5), 3'500'000'000);
  EXPECT_EQ(g.goal_id(), 7u);
  EXPECT_EQ(g.action(), mri_msgs::msg::Goal_Constants::ACTION_SET);
  EXPECT_EQ(g.header().frame_id(), "world");
  EXPECT_EQ(g.header().stamp().sec(), 3);
  EXPECT_EQ(g.header().stamp().nanosec(), 500000000u);
  EXPECT_EQ(g.position().y(), 2.0);
  const mri_msgs::msg::Goal c = wire::goal_cancel(7, 0);
  EXPECT_EQ(c.goal_id(), 7u);
  EXPECT_EQ(c.action(), mri_msgs::msg::Goal_Constants::ACTION_CANCEL);
  const auto m = wire::interaction_mode(1, kDampingAsConfigured, 0);
  EXPECT_EQ(m.mode(), 1);
  EXPECT_EQ(m.damping_function(), mri_msgs::msg::InteractionMode_Constants::DAMPING_CONFIGURED);
  EXPECT_EQ(wire::clear_map(0).command(), mri_msgs::msg::MapCommand_Constants::COMMAND_CLEAR);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Vector3d::UnitZ()));
  const auto ps = wire::pose_in_world(Vector3d(1, 2, 3), q, 0);
  EXPECT_EQ(ps.header().frame_id(), "world");
  EXPECT_EQ(ps.pose().position().z(), 3.0);
  EXPECT_NEAR(ps.pose().orientation().z(), q.z(), 1e-15);
  EXPECT_NEAR(ps.pose().orientation().w(), q.w(), 1e-15);
}

TEST(GatewayWire, EveryInputRowSaysOnceWhatItStandsFor) {
  std::set<wire::Input> seen;
  for (const wire::BridgedTopic& t : wire::kBridgedTopics) {
    if (t.direction == wire::Direction::out) {
      EXPECT_EQ(t.input, wire::Input::none) << t.name;
      continue;
    }
    EXPECT_NE(t.input, wire::Input::none) << t.name;
    EXPECT_TRUE(seen.insert(t.input).second) << t.name << " stands for what another input does";
  }
  EXPECT_EQ(seen.size(), 9u);
}

TEST(GatewayWire, SpatialPointsGoOutWithTheSensorsPoseInW) {
  const Eigen::Isometry3d sensor = Eigen::Translation3d(1, 2, 1.5) * Eigen::AngleAxisd(0.5, Vector3d::UnitZ());
  const std::vector<float> xyz{0.5f, 0.0f, 0.0f, 1.0f, -1.0f, 0.25f};
  const auto c = wire::device_cloud(xyz, sensor, true, 2'250'000'000);
  EXPECT_EQ(c.header().frame_id(), "headset");
  EXPECT_EQ(c.header().stamp().sec(), 2);
  EXPECT_EQ(c.source(), mri_msgs::msg::SensorCloud_Constants::SOURCE_DEVICE);
  EXPECT_EQ(c.sensor_pose().position().y(), 2.0);
  EXPECT_NEAR(c.sensor_pose().orientation().z(), std::sin(0.25), 1e-12);
  EXPECT_NEAR(c.sensor_pose().orientation().w(), std::cos(0.25), 1e-12);
  EXPECT_EQ(c.cloud().width() * c.cloud().height(), 2u);
  EXPECT_EQ(c.cloud().header().frame_id(), "headset");
  float last[3];
  std::memcpy(last, c.cloud().data().data() + c.cloud().point_step(), sizeof last);
  EXPECT_EQ(last[0], 1.0f);
  EXPECT_EQ(last[2], 0.25f);
  EXPECT_EQ(wire::device_cloud(xyz, sensor, false, 0).header().frame_id(), "sr");
}

TEST(GatewayWire, VoxelsComeInFromTheMappingLayoutAndNonFinitePointsAreLeftOut) {
  sensor_msgs::msg::PointCloud2 m;
  m.header().frame_id("world");
  m.point_step(16);
  m.height(1);
  m.width(3);
  const float pts[3][3] = {{0.05f, 0.15f, 0.25f}, {NAN, 0, 0}, {1.0f, -2.0f, 0.5f}};
  const std::uint32_t sources[3] = {1, 2, 3};
  m.data().resize(48);
  for (int i = 0; i < 3; ++i) {
    std::memcpy(m.data().data() + 16 * i, pts[i], 12);
    std::memcpy(m.data().data() + 16 * i + 12, &sources[i], 4);
  }
  const std::optional<wire::VoxelSet> set = wire::decode_voxels(m);
  ASSERT_TRUE(set);
  EXPECT_EQ(set->header.frame_id(), "world");
  ASSERT_EQ(set->voxels.size(), 2u);
  EXPECT_EQ(set->voxels[1].x, 1.0f);
  EXPECT_EQ(set->voxels[1].y, -2.0f);
  EXPECT_EQ(set->voxels[1].source, 3u);
  EXPECT_EQ(set->voxels[1].key, voxel_key(1.0f, -2.0f, 0.5f));
  // Twelve bytes a point (no source), or data that does not fill width x height: refused.
  sensor_msgs::msg::PointCloud2 short_step = m;
  short_step.point_step(12);
  short_step.data().resize(36);
  EXPECT_FALSE(wire::decode_voxels(short_step));
  sensor_msgs::msg::PointCloud2 truncated = m;
  truncated.data().resize(47);
  EXPECT_FALSE(wire::decode_voxels(truncated));
}

TEST(GatewayWire, OdometryGivesTheVelocityInWAndRefusesWhatIsNoState) {
  nav_msgs::msg::Odometry m;
  m.pose().pose().position(pt(1, 2, 3));
  // Yawed 90 degrees, at 90 % of unit length: normalised. Forward in the body (x) is +y in W.
  const double h = 0.9 * std::sqrt(0.5);
  m.pose().pose().orientation().w(h);
  m.pose().pose().orientation().z(h);
  m.twist().twist().linear(v3(1, 0, 0));
  const char* refused = "unset";
  const std::optional<wire::DroneState> d = wire::decode_odometry(m, refused);
  ASSERT_TRUE(d);
  EXPECT_EQ(refused, nullptr);
  EXPECT_TRUE(d->position_w.isApprox(Vector3d(1, 2, 3)));
  EXPECT_TRUE(d->velocity_w.isApprox(Vector3d(0, 1, 0)));
  nav_msgs::msg::Odometry zero_q = m;
  zero_q.pose().pose().orientation().w(0);
  zero_q.pose().pose().orientation().z(0.3);  // |q| = 0.3
  EXPECT_FALSE(wire::decode_odometry(zero_q, refused));
  EXPECT_STREQ(refused, rejected::odometry_bad_quaternion);
  nav_msgs::msg::Odometry nan_twist = m;
  nan_twist.twist().twist().angular(v3(0, NAN, 0));
  EXPECT_FALSE(wire::decode_odometry(nan_twist, refused));
  EXPECT_STREQ(refused, rejected::odometry_nonfinite);
}

TEST(GatewayWire, AForceSampleGoesOutInWFromTheHeadset) {
  ForceSample s;
  s.force_n = Vector3d(15, -1, 0.5);
  s.marker_position_m = Vector3d(1.5, 0, 1);
  s.marker_velocity_m_s = Vector3d(0.2, 0, 0);
  s.active = true;
  const mri_msgs::msg::VirtualForce f = wire::virtual_force(s, 1'500'000'000, 1'499'250'000);
  EXPECT_EQ(f.header().frame_id(), "world");
  EXPECT_EQ(f.header().stamp().sec(), 1);
  EXPECT_EQ(f.header().stamp().nanosec(), 500'000'000u);
  EXPECT_EQ(f.input_stamp().sec(), 1);  // the marker it reflects arrived 0.75 ms before
  EXPECT_EQ(f.input_stamp().nanosec(), 499'250'000u);
  EXPECT_EQ(f.user_id(), "headset");
  EXPECT_TRUE(wire::vec(f.force()).isApprox(s.force_n));
  EXPECT_EQ(f.marker_position().x(), 1.5);
  EXPECT_EQ(f.marker_velocity().x(), 0.2);
  EXPECT_TRUE(f.active());
}
