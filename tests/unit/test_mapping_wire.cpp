// The mapping service's wire unit: what each message decodes to, and which counter refuses it.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "mapping_wire.hpp"

using namespace mri::mapping;

namespace {
mri_msgs::msg::SensorCloud cloud_of(const std::vector<float>& xyz, std::uint8_t source) {
  mri_msgs::msg::SensorCloud m;
  m.source(source);
  m.header().stamp(mri::msg::to_time(3000000005));
  m.sensor_pose().position().x(1);
  m.sensor_pose().orientation().w(1);
  mri::msg::fill_xyz(m.cloud(), xyz.data(), static_cast<std::uint32_t>(xyz.size() / 3));
  return m;
}
const float kNaNf = std::numeric_limits<float>::quiet_NaN();
}  // namespace

TEST(MappingWire, ACloudOnItsOwnTopicIsTakenWithItsNonFinitePointsDropped) {
  auto d = wire::cloud(cloud_of({1, 2, 3, kNaNf, 0, 0, 4, 5, 6}, kRobot), kRobot, 0.01);
  ASSERT_TRUE(d.value) << d.rejected;
  EXPECT_EQ(d.value->points.size(), 2u);
  EXPECT_EQ(d.value->nonfinite, 1u);
  EXPECT_EQ(d.value->stamp_ns, 3000000005);
  EXPECT_EQ(d.value->source, kRobot);
  EXPECT_TRUE(d.value->sensor_to_world.translation().isApprox(Eigen::Vector3d(1, 0, 0)));
}

TEST(MappingWire, ACloudIsRefusedByTheCounterOfItsFault) {
  // Another source than the topic's, or none the map knows.
  EXPECT_STREQ(wire::cloud(cloud_of({1, 2, 3}, kDevice), kRobot, 0.01).rejected, "rejected.cloud_source");
  EXPECT_STREQ(wire::cloud(cloud_of({1, 2, 3}, 7), kDevice, 0.01).rejected, "rejected.cloud_source");
  auto m = cloud_of({1, 2, 3}, kRobot);
  m.sensor_pose().position().y(std::nan(""));
  EXPECT_STREQ(wire::cloud(m, kRobot, 0.01).rejected, "rejected.cloud_pose_nonfinite");
  m = cloud_of({1, 2, 3}, kRobot);
  m.sensor_pose().orientation().w(1.05);
  EXPECT_STREQ(wire::cloud(m, kRobot, 0.01).rejected, "rejected.cloud_pose_not_unit");
  m.sensor_pose().orientation().w(1.005);  // within the tolerance: normalised
  auto d = wire::cloud(m, kRobot, 0.01);
  ASSERT_TRUE(d.value);
  EXPECT_NEAR(Eigen::Quaterniond(d.value->sensor_to_world.linear()).norm(), 1.0, 1e-12);
  // The layout's faults keep the library's counters.
  EXPECT_STREQ(wire::cloud(cloud_of({}, kRobot), kRobot, 0.01).rejected, "rejected.cloud_empty");
  m = cloud_of({1, 2, 3}, kRobot);
  m.cloud().is_bigendian(true);
  EXPECT_STREQ(wire::cloud(m, kRobot, 0.01).rejected, "rejected.cloud_bigendian");
  m = cloud_of({1, 2, 3}, kRobot);
  m.cloud().data().pop_back();
  EXPECT_STREQ(wire::cloud(m, kRobot, 0.01).rejected, "rejected.cloud_size");
  m = cloud_of({1, 2, 3}, kRobot);
  m.cloud().fields()[1].datatype(sensor_msgs::msg::PointField_Constants::INT32);
  const auto fields = wire::cloud(m, kRobot, 0.01);
  EXPECT_STREQ(fields.rejected, "rejected.cloud_fields");
  EXPECT_EQ(fields.detail, "field 'y' is not FLOAT32 or FLOAT64");  // for the log
  m = cloud_of({1, 2, 3}, kRobot);
  m.cloud().row_step(4);
  EXPECT_STREQ(wire::cloud(m, kRobot, 0.01).rejected, "rejected.cloud_strides");
}

TEST(MappingWire, ClearAndSaveAreCommandsAndAnythingElseIsRefused) {
  mri_msgs::msg::MapCommand c;
  c.command(mri_msgs::msg::MapCommand_Constants::COMMAND_CLEAR);
  EXPECT_EQ(wire::command(c).value, wire::Command::clear);
  c.command(mri_msgs::msg::MapCommand_Constants::COMMAND_SAVE);
  EXPECT_EQ(wire::command(c).value, wire::Command::save);
  c.command(0);
  EXPECT_STREQ(wire::command(c).rejected, "rejected.map_command");
}

TEST(MappingWire, OdometryWithANonFinitePositionIsRefused) {
  nav_msgs::msg::Odometry o;
  o.pose().pose().position().x(0.5);
  EXPECT_EQ(wire::odometry_position(o).value, Eigen::Vector3d(0.5, 0, 0));
  o.pose().pose().position().z(std::numeric_limits<double>::infinity());
  EXPECT_STREQ(wire::odometry_position(o).rejected, "rejected.odometry_nonfinite");
}

TEST(MappingWire, TheVoxelsGoOutAsXyzFloatsWithTheirSourceBits) {
  VoxelList v;
  v.xyz = {0.025f, 1.025f, 0.775f, -1.0f, 2.0f, 3.0f};
  v.sources = {kRobot, kRobot | kDevice};
  const auto pc = wire::voxels(v, 1000000000);
  ASSERT_EQ(pc.width(), 2u);
  EXPECT_EQ(pc.point_step(), 16u);
  ASSERT_EQ(pc.fields().size(), 4u);
  EXPECT_EQ(pc.fields()[3].name(), "source");
  EXPECT_EQ(pc.fields()[3].datatype(), sensor_msgs::msg::PointField_Constants::UINT32);
  EXPECT_EQ(pc.header().frame_id(), "world");
  float y = 0;
  std::uint32_t s = 0;
  std::memcpy(&y, &pc.data()[16 + 4], 4);
  std::memcpy(&s, &pc.data()[16 + 12], 4);
  EXPECT_EQ(y, 2.0f);
  EXPECT_EQ(s, 3u);
  // And the mapping library reads its own layout back.
  const DecodeResult back = decode_xyz(wire::cloud_view(pc));
  ASSERT_EQ(back.points.size(), 2u);
  EXPECT_EQ(back.points[0], Eigen::Vector3f(0.025f, 1.025f, 0.775f));
}

TEST(MappingWire, TheLocalMapCarriesTheBorderItsCellAndWhereItIsCentred) {
  VoxelList v;
  v.xyz = {1, 2, 3};
  v.sources = {kDevice};
  const auto m = wire::local_map(v, {4, 5, 6, 7, 8, 9}, 0.05, {0.5, 0.25, 1}, 3.5, 0.05, 17, 2500000000);
  EXPECT_EQ(m.occupied_xyz(), (std::vector<float>{1, 2, 3}));
  EXPECT_EQ(m.unknown_xyz().size(), 6u);
  EXPECT_EQ(m.unknown_cell_m(), 0.05);
  EXPECT_EQ(m.center().y(), 0.25);
  EXPECT_EQ(m.radius_m(), 3.5);
  EXPECT_EQ(m.revision(), 17u);
  EXPECT_EQ(m.header().stamp().sec(), 2);
  EXPECT_EQ(m.header().stamp().nanosec(), 500000000u);
}

TEST(MappingWire, EveryRejectionCounterIsListedOnceByItsOwnName) {
  std::set<std::string> names;
  for (const char* n : wire::rejected::all) {
    EXPECT_EQ(std::string(n).rfind("rejected.", 0), 0u) << n;
    EXPECT_TRUE(names.insert(n).second) << n;
  }
  EXPECT_EQ(names.size(), 10u);
}

TEST(MappingWire, TheMeshGoesOutAsATriangleListMarkerOfTheTrianglesNearTheDrone) {
  mri::mapping::MeshData md;
  // Four vertices: a triangle at the origin, one 10 m away; vertex 1 red, the others grey.
  md.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0, 10, 0, 0};
  md.colors = {128, 128, 128, 255, 0, 0, 128, 128, 128, 128, 128, 128};
  md.triangles = {0, 1, 2, 3, 1, 2, 0, 1, 7};  // the last names a vertex that does not exist
  namespace K = visualization_msgs::msg::Marker_Constants;
  const auto m = mri::mapping::wire::mesh_marker(md, 2'000'000'000, Eigen::Vector3d(0, 0, 0), 3.5, 100);
  EXPECT_EQ(m.type(), K::TRIANGLE_LIST);
  EXPECT_EQ(m.action(), K::ADD);
  EXPECT_EQ(m.header().frame_id(), "world");
  EXPECT_EQ(m.header().stamp().sec(), 2);
  EXPECT_EQ(m.pose().orientation().w(), 1.0);
  EXPECT_EQ(m.scale().x(), 1.0);
  ASSERT_EQ(m.points().size(), 3u);  // the far triangle and the broken one are left out
  EXPECT_EQ(m.points()[1].x(), 1.0);
  ASSERT_EQ(m.colors().size(), 3u);
  EXPECT_FLOAT_EQ(m.colors()[1].r(), 1.0f);
  EXPECT_FLOAT_EQ(m.colors()[1].g(), 0.0f);
  EXPECT_FLOAT_EQ(m.colors()[0].r(), 128 / 255.0f);
  EXPECT_FLOAT_EQ(m.colors()[0].a(), 1.0f);
  // At most max_triangles, in the mesh's order.
  EXPECT_EQ(mri::mapping::wire::mesh_marker(md, 0, Eigen::Vector3d(0, 0, 0), 100.0, 1).points().size(), 3u);
  EXPECT_TRUE(mri::mapping::wire::mesh_marker(md, 0, Eigen::Vector3d(0, 0, 0), 100.0, 0).points().empty());
  EXPECT_EQ(mri::mapping::wire::mesh_marker(md, 0, Eigen::Vector3d(0, 0, 0), 100.0, 10).points().size(), 6u);
}
