// The mapping library: fusion, provenance, ray clearing, persistence, the mesh and bad clouds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <algorithm>
#include <array>
#include <random>
#include <set>
#include <sstream>
#include <tuple>

#include "cloud.hpp"
#include "cloud_queue.hpp"
#include "local_pacer.hpp"
#include "map_store.hpp"
#include "ply.hpp"
#include "preprocess.hpp"

using namespace mri::mapping;
using Eigen::Vector3d;
using Eigen::Vector3f;

namespace {
// Points on the inside walls, floor and ceiling of an axis-aligned box room, every `step` metres.
std::vector<Vector3d> box_room(const Vector3d& lo, const Vector3d& hi, double step) {
  std::vector<Vector3d> pts;
  for (double a = lo.x(); a <= hi.x() + 1e-9; a += step)
    for (double b = lo.y(); b <= hi.y() + 1e-9; b += step) {
      pts.emplace_back(a, b, lo.z());
      pts.emplace_back(a, b, hi.z());
    }
  for (double a = lo.x(); a <= hi.x() + 1e-9; a += step)
    for (double c = lo.z(); c <= hi.z() + 1e-9; c += step) {
      pts.emplace_back(a, lo.y(), c);
      pts.emplace_back(a, hi.y(), c);
    }
  for (double b = lo.y(); b <= hi.y() + 1e-9; b += step)
    for (double c = lo.z(); c <= hi.z() + 1e-9; c += step) {
      pts.emplace_back(lo.x(), b, c);
      pts.emplace_back(hi.x(), b, c);
    }
  return pts;
}

// World points seen from a sensor at T (all of them: the room is convex), in the sensor frame.
std::vector<Vector3f> in_sensor_frame(const std::vector<Vector3d>& world, const Eigen::Isometry3d& T) {
  std::vector<Vector3f> out;
  for (const auto& w : world) out.push_back((T.inverse() * w).cast<float>());
  return out;
}

Eigen::Isometry3d pose(double x, double y, double z, double yaw, double pitch) {
  return Eigen::Translation3d(x, y, z) * Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) *
         Eigen::AngleAxisd(pitch, Vector3d::UnitY());
}

// Distance from p to the surface of the box [lo, hi] (p inside or near it).
double distance_to_box_surface(const Vector3d& p, const Vector3d& lo, const Vector3d& hi) {
  double d = 1e9;
  for (int a = 0; a < 3; ++a) {
    d = std::min(d, std::abs(p[a] - lo[a]));
    d = std::min(d, std::abs(p[a] - hi[a]));
  }
  return d;
}

PreprocessParams wide() {
  PreprocessParams p;
  p.min_range_m = 0.1;
  p.max_range_m = 20;
  return p;
}

struct Bytes {
  std::vector<std::uint8_t> data;
  CloudView view;
};

Bytes float_cloud(const std::vector<Vector3f>& pts) {
  Bytes b;
  b.data.resize(pts.size() * 12);
  std::memcpy(b.data.data(), pts.data(), b.data.size());
  b.view.width = static_cast<std::uint32_t>(pts.size());
  b.view.height = 1;
  b.view.point_step = 12;
  b.view.row_step = 12 * b.view.width;
  b.view.fields = {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}};
  b.view.data = b.data.data();
  b.view.size = b.data.size();
  return b;
}
}  // namespace

TEST(Mapping, BoxRoomLandsWhereItShouldUnderRotatedPoses) {
  const Vector3d lo(-2, -1.5, 0), hi(2, 1.5, 2.5);
  const auto world = box_room(lo, hi, 0.02);
  FusedMap map;
  // The drone (B) turned 30 deg and pitched 10 deg; the headset (SR) turned -120 deg elsewhere in the room.
  const auto tb = pose(0.7, -0.3, 1.2, 0.52, 0.17), tsr = pose(-1.0, 0.6, 1.6, -2.1, -0.05);
  for (const auto& [T, src] : {std::pair{tb, kRobot}, std::pair{tsr, kDevice}}) {
    const Prepared p = preprocess(in_sensor_frame(world, T), T, wide());
    map.insert(p.hits_w, p.max_range_w, T.translation(), src);
  }
  const VoxelList v = map.occupied();
  ASSERT_GT(v.sources.size(), 1000u);
  for (std::size_t i = 0; i < v.sources.size(); ++i) {
    const Vector3d c(v.xyz[3 * i], v.xyz[3 * i + 1], v.xyz[3 * i + 2]);
    ASSERT_LE(distance_to_box_surface(c, lo, hi), 0.05 + 1e-6) << c.transpose();  // within one voxel
  }
  // Nearly every wall sample is in an occupied voxel (samples exactly on a voxel boundary may round
  // into the free neighbour).
  std::size_t found = 0;
  for (const auto& w : world) found += map.is_occupied(w);
  EXPECT_GT(static_cast<double>(found) / static_cast<double>(world.size()), 0.97);
  // The interior is free, not unknown.
  EXPECT_EQ(map.occupancy_at(Vector3d(0.0, 0.0, 1.2)), 0);
  EXPECT_EQ(map.occupancy_at(Vector3d(1.0, 0.5, 0.8)), 0);
}

TEST(Mapping, RaysClearFreeSpace) {
  FusedMap map;
  // Rays along the row of voxel centres y = 0.025, z = 1.025 (a ray clears the voxels it passes near
  // the centre of).
  const Vector3d origin(0.025, 0.025, 1.025);
  // A ghost obstacle at x = 1 m, then a wall at x = 3 m seen through it many times.
  map.insert({Vector3f(1.025f, 0.025f, 1.025f)}, {}, origin, kRobot);
  ASSERT_TRUE(map.is_occupied(Vector3d(1.0, 0.025, 1.025)));
  std::vector<Vector3f> wall;
  for (float y = -0.475f; y <= 0.5f; y += 0.05f)
    for (float z = 0.525f; z <= 1.5f; z += 0.05f) wall.emplace_back(3.025f, y, z);
  for (int i = 0; i < 5; ++i) map.insert(wall, {}, origin, kRobot);
  EXPECT_FALSE(map.is_occupied(Vector3d(1.0, 0.025, 1.025)));
  EXPECT_EQ(map.occupancy_at(Vector3d(1.0, 0.025, 1.025)), 0);
  EXPECT_TRUE(map.is_occupied(Vector3d(3.0, 0.025, 1.025)));
  // A ray that ended at max range clears without marking an endpoint.
  FusedMap m2;
  m2.insert({}, {Vector3f(2.025f, 0.025f, 1.025f)}, origin, kRobot);
  EXPECT_EQ(m2.occupancy_at(Vector3d(1.5, 0.025, 1.025)), 0);
  EXPECT_EQ(m2.occupied_count(), 0u);
}

TEST(Mapping, ARayClearsAnUnhitVoxelOnlyNearItsCentreAndAHitOneAnywhere) {
  // 5 cm voxels, clear_core_m 0.02 (the default). A wall face at y = 0.12 m crosses the voxel row
  // y in [0.10, 0.15] (centres at y = 0.125). A ray along x at y = 0.102, z = 1.025 travels in that
  // row 1.8 cm in front of the face and passes 0.125 - 0.102 = 0.023 m from the centres: the row stays
  // unobserved. OctoMap's rule (clear_core_m at half the diagonal, 0.0433 m) clears it, and so does a
  // ray at y = 0.11, 0.015 m from the centres.
  const Vector3d origin(0.025, 0.102, 1.025);
  const Vector3f far(2.025f, 0.102f, 1.025f);
  const Vector3d probe(1.025, 0.125, 1.025);
  FusedMap core;
  core.insert({}, {far}, origin, kRobot);
  EXPECT_EQ(core.occupancy_at(probe), -1) << "a grazed voxel was cleared";
  MapParams every;
  every.robot.clear_core_m = 0.5 * std::sqrt(3.0) * every.resolution_m;
  FusedMap crossed(every);
  crossed.insert({}, {far}, origin, kRobot);
  EXPECT_EQ(crossed.occupancy_at(probe), 0);
  FusedMap near;
  near.insert({}, {Vector3f(2.025f, 0.11f, 1.025f)}, Vector3d(0.025, 0.11, 1.025), kRobot);
  EXPECT_EQ(near.occupancy_at(probe), 0) << "0.015 m from the centres: cleared";
  // A voxel a sensor hit once (log-odds +0.847) is cleared by the off-centre ray like any other: three
  // misses (-0.405 each) take it to -0.37, free.
  FusedMap hit;
  hit.insert({Vector3f(1.025f, 0.125f, 1.025f)}, {}, Vector3d(1.025, 1.0, 1.025), kRobot);
  ASSERT_TRUE(hit.is_occupied(probe));
  for (int i = 0; i < 2; ++i) hit.insert({}, {far}, origin, kRobot);
  EXPECT_TRUE(hit.is_occupied(probe)) << "two misses leave +0.04";
  hit.insert({}, {far}, origin, kRobot);
  EXPECT_EQ(hit.occupancy_at(probe), 0);
}

TEST(Mapping, ProvenanceRecordsWhoSawEachVoxel) {
  FusedMap map;
  const Vector3d o(0, 0, 1);
  map.insert({Vector3f(1, 0, 1), Vector3f(1, 1, 1)}, {}, o, kRobot);
  map.insert({Vector3f(-1, 0, 1), Vector3f(1, 1, 1)}, {}, o, kDevice);
  EXPECT_EQ(map.sources_at(Vector3d(1, 0, 1)), kRobot);
  EXPECT_EQ(map.sources_at(Vector3d(-1, 0, 1)), kDevice);
  EXPECT_EQ(map.sources_at(Vector3d(1, 1, 1)), kRobot | kDevice);
  EXPECT_EQ(map.occupied_count(kRobot), 2u);   // V_robot
  EXPECT_EQ(map.occupied_count(kDevice), 2u);  // V_dev
  EXPECT_EQ(map.occupied_count(), 3u);         // V^W
}

TEST(Mapping, TwoRoomsOnePerSourceMergeIntoOneLocalMap) {
  // Room A (x in [-4, 0]) seen by the drone, room B (x in [0, 4]) by the headset; they share the wall x = 0.
  const auto room_a = box_room(Vector3d(-4, -1.5, 0), Vector3d(0, 1.5, 2.5), 0.04);
  const auto room_b = box_room(Vector3d(0, -1.5, 0), Vector3d(4, 1.5, 2.5), 0.04);
  FusedMap map;
  const auto ta = pose(-2, 0, 1.2, 0.3, 0), tb = pose(2, 0, 1.5, 2.0, 0);
  Prepared pa = preprocess(in_sensor_frame(room_a, ta), ta, wide());
  Prepared pb = preprocess(in_sensor_frame(room_b, tb), tb, wide());
  map.insert(pa.hits_w, pa.max_range_w, ta.translation(), kRobot);
  map.insert(pb.hits_w, pb.max_range_w, tb.translation(), kDevice);
  // Around the doorway region, the local map holds voxels of both rooms.
  const VoxelList local = map.local(Vector3d(0, 0, 1.2), 3.0);
  std::size_t robot = 0, device = 0;
  for (std::size_t i = 0; i < local.sources.size(); ++i) {
    if (local.xyz[3 * i] < -0.1 && (local.sources[i] & kRobot)) ++robot;
    if (local.xyz[3 * i] > 0.1 && (local.sources[i] & kDevice)) ++device;
  }
  EXPECT_GT(robot, 500u);
  EXPECT_GT(device, 500u);
  EXPECT_TRUE(map.is_occupied(Vector3d(4.02, 0, 1.22)));  // a wall only the headset saw
  EXPECT_EQ(map.sources_at(Vector3d(4.02, 0, 1.22)), kDevice);
  // The headset's room is free space the drone can plan in.
  EXPECT_EQ(map.occupancy_at(Vector3d(2.0, 0.5, 1.0)), 0);
}

TEST(Mapping, SaveAndLoadKeepEveryVoxelAndItsSource) {
  MapStore a(MapParams{}, TsdfParams{}, true);
  const auto world = box_room(Vector3d(-1, -1, 0), Vector3d(1, 1, 2), 0.03);
  const auto T = pose(0.2, 0.1, 1.0, 0.4, 0.0);
  Prepared p = preprocess(in_sensor_frame(world, T), T, wide());
  a.insert(p, T.translation(), kRobot);
  a.map.insert({Vector3f(0.5f, 0.5f, 1.0f)}, {}, T.translation(), kDevice);
  const std::string path = ::testing::TempDir() + "roundtrip.mrimap";
  ASSERT_TRUE(a.save(path));
  MapStore b(MapParams{}, TsdfParams{}, true);
  ASSERT_EQ(b.load(path), "");
  const VoxelList va = a.map.occupied(), vb = b.map.occupied();
  ASSERT_EQ(va.sources.size(), vb.sources.size());
  std::set<std::tuple<float, float, float, int>> sa, sb;
  for (std::size_t i = 0; i < va.sources.size(); ++i) sa.insert({va.xyz[3 * i], va.xyz[3 * i + 1], va.xyz[3 * i + 2], va.sources[i]});
  for (std::size_t i = 0; i < vb.sources.size(); ++i) sb.insert({vb.xyz[3 * i], vb.xyz[3 * i + 1], vb.xyz[3 * i + 2], vb.sources[i]});
  EXPECT_EQ(sa, sb);
  EXPECT_EQ(b.map.occupancy_at(Vector3d(0, 0, 1)), a.map.occupancy_at(Vector3d(0, 0, 1)));
  a.tsdf.update_mesh();
  EXPECT_EQ(a.tsdf.triangle_count(), b.tsdf.triangle_count());
  // Every bad file is refused with its reason and leaves the store as it was.
  const std::string good = a.serialize();
  auto refused = [&](std::string bytes, const std::string& reason) {
    { std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes; }
    const std::string why = b.load(path);
    EXPECT_NE(why.find(reason), std::string::npos) << "got '" << why << "', expected '" << reason << "'";
    EXPECT_EQ(b.map.occupied_count(), va.sources.size());
  };
  refused("MRIMAP01garbage", "not an MRI map file");
  refused(good.substr(0, 20), "truncated");
  refused(good.substr(0, good.size() - 1), "truncated");
  refused(good + "x", "padded");
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;  // one bit, in the middle of the octree
  refused(flipped, "damaged: its checksum does not match");
  flipped = good;
  flipped[40] ^= 0x01;  // one bit just past the header
  refused(flipped, "damaged");
  std::string version = good;
  version[8] = 7;
  refused(version, "format version 7; this build reads version 2");
  MapParams coarse;
  coarse.resolution_m = 0.1;
  MapStore c(coarse, TsdfParams{}, true);
  c.map.insert({Vector3f(0.5f, 0.5f, 1.0f)}, {}, T.translation(), kDevice);
  refused(c.serialize(), "made at a resolution of 0.1 m; this map is at 0.05 m");
  EXPECT_EQ(b.load(::testing::TempDir() + "missing.mrimap"), "no such file");
  // The checksum is zlib's CRC-32: the standard check value of "123456789".
  EXPECT_EQ(crc32("123456789", 9), 0xCBF43926u);
}

// Payloads that pass the checksum yet are hostile, as fuzz_map_file found them (a leaf the size of a
// city, which took the unobserved-space grid hours; a voxel count of billions, reserved before
// reading): refused at once, and the store is as it was.
TEST(Mapping, AMapFileThatPassesTheChecksumYetClaimsTooMuchIsRefused) {
  for (const char* name : {"huge_leaf_timeout-d2d92eb044e24b404117876b778b27ee9cc9ff2d",
                           "huge_count_oom-c004463a3cac927f0079f283249af99a8d8f46af"}) {
    std::ifstream in(std::string(MRI_SOURCE_DIR) + "/tests/fuzz/regressions/map_file/" + name, std::ios::binary);
    ASSERT_TRUE(in) << name;
    const std::string input((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_EQ(input[0], 0) << "an input the fuzz target wraps in a correct header";
    const std::string file = map_file(input.substr(1), MapParams{}.resolution_m);
    MapStore s(MapParams{}, TsdfParams{}, true);
    s.map.insert({Vector3f(0.5f, 0.5f, 1.0f)}, {}, Vector3d(0, 0, 1), kDevice);
    const std::string why = s.load_bytes(file);
    EXPECT_NE(why.find("damaged"), std::string::npos) << name << ": " << why;
    EXPECT_EQ(s.map.occupied_count(), 1u);
  }
}

TEST(Mapping, ClearForgetsEverything) {
  MapStore s(MapParams{}, TsdfParams{}, true);
  Prepared p;
  p.hits_w = {Vector3f(1, 0, 1)};
  s.insert(p, Vector3d(0, 0, 1), kRobot);
  const auto before = s.map.revision();
  s.clear();
  EXPECT_EQ(s.map.occupied_count(), 0u);
  EXPECT_GT(s.map.revision(), before);
  EXPECT_EQ(s.tsdf.block_count(), 0u);
}

TEST(Mesh, PlaneIsMeshedWhereItIsWithNormalsTowardTheSensor) {
  Tsdf tsdf;
  std::vector<Vector3f> plane;  // the wall x = 2 m, seen from the origin
  for (float y = -0.6f; y <= 0.6f; y += 0.02f)
    for (float z = -0.6f; z <= 0.6f; z += 0.02f) plane.emplace_back(2.0f, y, z);
  tsdf.integrate(plane, Vector3d::Zero(), kRobot);
  EXPECT_GT(tsdf.update_mesh(), 0u);
  const MeshData m = tsdf.mesh();
  ASSERT_GT(m.triangles.size(), 300u);
  for (std::size_t v = 0; v < m.vertices.size() / 3; ++v) {
    ASSERT_NEAR(m.vertices[3 * v], 2.0, 0.05);
    ASSERT_LT(m.normals[3 * v], -0.5f);  // toward the sensor (-x)
    ASSERT_EQ(m.colors[3 * v], 225);     // robot colour
  }
  // Triangles are oriented: their face normal agrees with the vertex normals.
  for (std::size_t t = 0; t < m.triangles.size(); t += 3) {
    const Vector3f a(&m.vertices[3 * m.triangles[t]]), b(&m.vertices[3 * m.triangles[t + 1]]),
        c(&m.vertices[3 * m.triangles[t + 2]]);
    ASSERT_LT((b - a).cross(c - a).x(), 0.0f);
  }
  // Nothing changed: nothing is meshed again. A far cloud only meshes its own blocks.
  EXPECT_EQ(tsdf.update_mesh(), 0u);
  const std::size_t blocks = tsdf.block_count();
  tsdf.integrate({Vector3f(-3, 0, 0)}, Vector3d::Zero(), kDevice);
  const std::size_t remeshed = tsdf.update_mesh();
  EXPECT_GT(remeshed, 0u);
  EXPECT_LT(remeshed, blocks / 4);
}

TEST(Mesh, PlyFileHasTheMesh) {
  Tsdf tsdf;
  std::vector<Vector3f> plane;
  for (float y = -0.3f; y <= 0.3f; y += 0.02f)
    for (float z = -0.3f; z <= 0.3f; z += 0.02f) plane.emplace_back(1.5f, y, z);
  tsdf.integrate(plane, Vector3d::Zero(), kDevice);
  tsdf.update_mesh();
  const MeshData m = tsdf.mesh();
  const std::string path = ::testing::TempDir() + "mesh.ply";
  ASSERT_TRUE(write_ply(path, m));
  std::ifstream in(path, std::ios::binary);
  std::string header, line;
  while (std::getline(in, line) && line != "end_header") header += line + "\n";
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("element vertex " + std::to_string(m.vertices.size() / 3)), std::string::npos);
  EXPECT_NE(header.find("element face " + std::to_string(m.triangles.size() / 3)), std::string::npos);
  const auto body_start = in.tellg();
  in.seekg(0, std::ios::end);
  const auto body = static_cast<std::size_t>(in.tellg() - body_start);
  EXPECT_EQ(body, (m.vertices.size() / 3) * 27 + (m.triangles.size() / 3) * 13);
}

TEST(CloudDecode, AcceptsFloatAndDoubleAndDropsNonFinitePoints) {
  auto b = float_cloud({Vector3f(1, 2, 3), Vector3f(NAN, 0, 0), Vector3f(4, 5, 6)});
  const auto r = decode_xyz(b.view);
  ASSERT_TRUE(r.error.empty()) << r.error;
  ASSERT_EQ(r.points.size(), 2u);
  EXPECT_EQ(r.nonfinite, 1u);
  EXPECT_EQ(r.points[1], Vector3f(4, 5, 6));
  // FLOAT64 with padding and an extra field.
  std::vector<std::uint8_t> data(32, 0);
  const double xyz[3] = {1.5, -2.5, 0.25};
  std::memcpy(data.data(), xyz, 24);
  CloudView v;
  v.width = 1;
  v.height = 1;
  v.point_step = 32;
  v.row_step = 32;
  v.fields = {{"x", 0, 8, 1}, {"y", 8, 8, 1}, {"z", 16, 8, 1}, {"intensity", 24, 7, 1}};
  v.data = data.data();
  v.size = data.size();
  const auto d = decode_xyz(v);
  ASSERT_TRUE(d.error.empty()) << d.error;
  EXPECT_EQ(d.points[0], Vector3f(1.5f, -2.5f, 0.25f));
}

TEST(CloudDecode, RejectsEveryInconsistentLayout) {
  auto good = float_cloud({Vector3f(1, 2, 3), Vector3f(4, 5, 6)});
  auto expect = [](CloudView v, const std::string& counter) {
    const auto r = decode_xyz(v);
    EXPECT_EQ(r.counter, counter) << r.error;
    EXPECT_TRUE(r.points.empty());
    EXPECT_FALSE(r.error.empty());
  };
  CloudView v = good.view;
  v.width = 0;
  expect(v, "rejected.cloud_empty");
  v = good.view;
  v.fields.pop_back();
  expect(v, "rejected.cloud_fields");  // no z
  v = good.view;
  v.fields[2].offset = 10;
  expect(v, "rejected.cloud_fields");  // z runs past point_step
  v = good.view;
  v.fields[0].datatype = 5;
  expect(v, "rejected.cloud_fields");  // INT32 x
  v = good.view;
  v.fields[1].datatype = 42;
  expect(v, "rejected.cloud_fields");  // unknown type
  v = good.view;
  v.row_step = 12;
  expect(v, "rejected.cloud_strides");  // row shorter than its points
  v = good.view;
  v.size -= 1;
  expect(v, "rejected.cloud_size");
  v = good.view;
  v.height = 2;
  expect(v, "rejected.cloud_size");  // claims more rows than data
  v = good.view;
  v.width = 0xffffffffu;
  v.height = 0xffffffffu;
  expect(v, "rejected.cloud_strides");  // no overflow into a small size
  v = good.view;
  v.is_bigendian = true;
  expect(v, "rejected.cloud_bigendian");
}

TEST(Preprocess, RangesAndDownsampling) {
  PreprocessParams p;
  p.min_range_m = 0.3;
  p.max_range_m = 4.0;
  p.voxel_m = 0.05;
  std::vector<Vector3f> pts{Vector3f(0.1f, 0, 0), Vector3f(6, 0, 0)};
  for (int i = 0; i < 100; ++i) pts.emplace_back(2.0f + 0.0001f * i, 0.01f, 0.01f);  // one voxel
  const auto T = pose(1, 2, 3, M_PI / 2, 0);
  const Prepared r = preprocess(pts, T, p);
  EXPECT_EQ(r.too_close, 1u);
  ASSERT_EQ(r.max_range_w.size(), 1u);
  EXPECT_TRUE(r.max_range_w[0].isApprox(Vector3f(1, 6, 3), 1e-5f));  // cut at 4 m, rotated 90 deg
  ASSERT_EQ(r.hits_w.size(), 1u);                                     // 100 points in one voxel
  EXPECT_NEAR(r.hits_w[0].y(), 4.0f, 0.01f);
}

TEST(Mapping, TheBorderOfUnobservedSpaceAndTheTakeOffVolume) {
  // Nothing observed: no border (there is no observed free cell to border on).
  MapParams params;  // 5 cm voxels
  FusedMap map(params);
  EXPECT_TRUE(map.unknown_border(Vector3d(0, 0, 0.6), 2.0, 100000).empty());
  // The take-off volume: a 1 m sphere around (0.02, 0.03, 0.6) taken as free, except the ground's
  // voxel layer [0, 0.05) and below. Its border is a shell of 0.1 m cells just outside it, and none
  // inside; the ground layer under it stays unobserved.
  const Vector3d c(0.02, 0.03, 0.6);
  const std::size_t set = map.assume_free(c, 1.0, 0.0);
  EXPECT_GT(set, 28000u);  // 4/3 pi (1 / 0.05)^3 = 33510 voxels less the cap below z = 0.05
  EXPECT_LT(set, 32000u);
  EXPECT_EQ(map.occupancy_at(Vector3d(0.5, 0, 0.8)), 0);
  EXPECT_EQ(map.occupancy_at(Vector3d(0.0, 0, 0.1)), 0);
  EXPECT_EQ(map.occupancy_at(Vector3d(0.0, 0, 0.02)), -1);  // the ground layer: not assumed
  EXPECT_EQ(map.occupancy_at(Vector3d(0.0, 0, -0.2)), -1);
  EXPECT_EQ(map.occupancy_at(Vector3d(1.5, 0, 0.6)), -1);
  const std::vector<float> border = map.unknown_border(Vector3d(0, 0, 0.6), 2.0, 100000);
  ASSERT_GT(border.size(), 0u);
  double farthest = 0;
  for (std::size_t i = 0; i < border.size(); i += 3) {
    const Vector3d b(border[i], border[i + 1], border[i + 2]);
    const double d = (b - c).norm();
    EXPECT_TRUE(d > 0.9 || b.z() < 0.1) << b.transpose();  // outside the sphere, or the ground layer
    farthest = std::max(farthest, d);
  }
  EXPECT_LT(farthest, 1.0 + 0.1 * std::sqrt(3.0) + 1e-6);
  // The size limit keeps the nearest cells and says so.
  bool truncated = false;
  const std::vector<float> few = map.unknown_border(Vector3d(0, 0, 0.6), 2.0, 10, &truncated);
  EXPECT_EQ(few.size(), 30u);
  EXPECT_TRUE(truncated);
  // Observed cells are left alone: an occupied voxel inside a second take-off volume stays occupied.
  FusedMap wall(params);
  for (int i = 0; i < 3; ++i) wall.insert({Vector3f(0.5f, 0.0f, 1.0f)}, {}, Vector3d(0, 0, 1), kRobot);
  ASSERT_TRUE(wall.is_occupied(Vector3d(0.5, 0, 1.0)));
  wall.assume_free(Vector3d(0, 0, 1), 1.0, 0.0);
  EXPECT_TRUE(wall.is_occupied(Vector3d(0.5, 0, 1.0)));
}

TEST(Mapping, ARayClearsUpToAWallAndTheBorderLiesBeyondWhatItSaw) {
  // One ray along +x from (0, 0, 1) to a wall at x = 2: free cells up to the wall, the border around
  // the ray's corridor, and no border cell on the far side of the hit.
  MapParams params;
  FusedMap map(params);
  map.insert({Vector3f(2.025f, 0.025f, 1.025f)}, {}, Vector3d(0.025, 0.025, 1.025), kRobot);
  const std::vector<float> border = map.unknown_border(Vector3d(0, 0, 1), 3.0, 100000);
  ASSERT_GT(border.size(), 0u);
  for (std::size_t i = 0; i < border.size(); i += 3) {
    EXPECT_LT(border[i], 2.0f + 0.1f) << "a border cell behind the wall";
    EXPECT_LT(std::abs(border[i + 1]) + std::abs(border[i + 2] - 1.0f), 0.35f) << "far from the ray";
  }
}

namespace {
// The border of unobserved space from its definition, by brute force over the tree: a 0.1 m cell is
// seen when the tree holds any of its eight voxels and free when one of them is free now; the border
// is the unseen cells within radius that have a free 6-neighbour.
std::set<std::tuple<int, int, int>> brute_border(const FusedMap& map, const Vector3d& c, double radius) {
  const auto& tree = map.tree();
  const double cell = 0.1;
  auto state = [&](int i, int j, int k) {  // 0 unseen, 1 seen, 2 seen free
    int s = 0;
    for (int d = 0; d < 8; ++d) {
      const double x = (i + 0.25 + 0.5 * (d & 1)) * cell, y = (j + 0.25 + 0.5 * ((d >> 1) & 1)) * cell,
                   z = (k + 0.25 + 0.5 * ((d >> 2) & 1)) * cell;
      const octomap::OcTreeNode* n = tree.search(x, y, z);
      if (!n) continue;
      s = std::max(s, tree.isNodeOccupied(n) ? 1 : 2);
    }
    return s;
  };
  std::set<std::tuple<int, int, int>> out;
  const int r = static_cast<int>(std::ceil(radius / cell)) + 1;
  const int ci = static_cast<int>(std::floor(c.x() / cell)), cj = static_cast<int>(std::floor(c.y() / cell)),
            ck = static_cast<int>(std::floor(c.z() / cell));
  for (int k = ck - r; k <= ck + r; ++k)
    for (int j = cj - r; j <= cj + r; ++j)
      for (int i = ci - r; i <= ci + r; ++i) {
        if ((Vector3d(i + 0.5, j + 0.5, k + 0.5) * cell - c).norm() > radius) continue;
        if (state(i, j, k) != 0) continue;
        if (state(i - 1, j, k) == 2 || state(i + 1, j, k) == 2 || state(i, j - 1, k) == 2 || state(i, j + 1, k) == 2 ||
            state(i, j, k - 1) == 2 || state(i, j, k + 1) == 2)
          out.insert({i, j, k});
      }
  return out;
}

std::set<std::tuple<int, int, int>> as_cells(const std::vector<float>& xyz) {
  std::set<std::tuple<int, int, int>> out;
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3)
    out.insert({static_cast<int>(std::floor(xyz[i] / 0.1)), static_cast<int>(std::floor(xyz[i + 1] / 0.1)),
                static_cast<int>(std::floor(xyz[i + 2] / 0.1))});
  return out;
}
}  // namespace

TEST(Mapping, TheKeptBorderIsTheBorderByDefinition) {
  // Scans of a box room from several poses, with a box that later leaves (its cells turn free again)
  // and one that arrives where free space was seen (free cells turn occupied). The border kept by the
  // updates holds every cell of the brute-force border, and each extra cell is next to a cell that
  // was seen free once and is occupied now. After a save and a load, rebuilt from the tree, the two are
  // the same.
  MapParams params;
  FusedMap map(params);
  const Vector3d lo(-2, -1.5, 0), hi(2.5, 1.8, 2.2);
  std::vector<Vector3f> room;
  for (const Vector3d& p : box_room(lo, hi, 0.04)) room.push_back(p.cast<float>());
  auto visible = [&](const Vector3d& o, double yaw, const std::vector<Vector3f>& extra) {
    std::vector<Vector3f> out;
    const Vector3d fwd(std::cos(yaw), std::sin(yaw), 0);
    for (const auto& p : room)
      if ((p.cast<double>() - o).normalized().dot(fwd) > 0.5) out.push_back(p);
    for (const auto& p : extra) out.push_back(p);
    return out;
  };
  std::vector<Vector3f> crate;  // a crate's face at x = 1.0
  for (double y = -0.3; y <= 0.3; y += 0.03)
    for (double z = 0.4; z <= 1.2; z += 0.03) crate.emplace_back(1.0f, static_cast<float>(y), static_cast<float>(z));
  const Vector3d o1(-1.0, 0.2, 0.9), o2(0.5, -0.8, 1.3);
  for (int i = 0; i < 3; ++i) map.insert(visible(o1, 0.2, crate), {}, o1, kRobot);
  for (int i = 0; i < 3; ++i) map.insert(visible(o2, 2.0, {}), {}, o2, kDevice);
  for (int i = 0; i < 6; ++i) map.insert(visible(o1, 0.2, {}), {}, o1, kRobot);  // the crate has left
  std::vector<Vector3f> arrived;  // a panel where free space was seen
  for (double y = 0.5; y <= 1.0; y += 0.03)
    for (double z = 0.6; z <= 1.0; z += 0.03) arrived.emplace_back(0.0f, static_cast<float>(y), static_cast<float>(z));
  for (int i = 0; i < 4; ++i) map.insert(visible(o1, 0.8, arrived), {}, o1, kRobot);

  const Vector3d c(0, 0, 1);
  const auto kept = as_cells(map.unknown_border(c, 2.5, 1000000));
  const auto brute = brute_border(map, c, 2.5);
  ASSERT_GT(brute.size(), 500u);
  for (const auto& b : brute) EXPECT_TRUE(kept.count(b)) << std::get<0>(b) << " " << std::get<1>(b) << " " << std::get<2>(b);
  std::size_t extra = 0;
  for (const auto& k : kept)
    if (!brute.count(k)) ++extra;
  EXPECT_LT(extra, brute.size() / 10) << "extra cells are only those next to free-then-occupied cells";

  std::stringstream file;
  ASSERT_TRUE(map.save(file));
  FusedMap loaded(params);
  ASSERT_TRUE(loaded.load(file));
  EXPECT_EQ(as_cells(loaded.unknown_border(c, 2.5, 1000000)), brute);
}

TEST(Mapping, AVoxelAtTheFreeClampThatIsHitThenSeenThroughIsFreeAgain) {
  // Rays from (0, 0, 1) through (1, 0, 1) to a wall at x = 2: the voxel at x = 1 reaches the lower
  // clamp. Something arrives there and is hit until occupied; it leaves, and rays through it make it
  // free again, in as many scans as OctoMap's log-odds take from the upper clamp (the skipped updates
  // of clamped voxels must not outlive the hit).
  MapParams params;
  FusedMap map(params);
  const Vector3d o(0.025, 0.025, 1.025);  // rays along a row of voxel centres
  const std::vector<Vector3f> wall{Vector3f(2.025f, 0.025f, 1.025f)}, box{Vector3f(1.025f, 0.025f, 1.025f)};
  for (int i = 0; i < 20; ++i) map.insert(wall, {}, o, kRobot);
  EXPECT_EQ(map.occupancy_at(Vector3d(1.0, 0, 1)), 0);
  for (int i = 0; i < 20; ++i) map.insert(box, {}, o, kRobot);
  EXPECT_TRUE(map.is_occupied(Vector3d(1.0, 0, 1)));
  // From the upper clamp (0.97: log-odds 3.48) at a miss of 0.4 (log-odds -0.405), 9 misses take it
  // below even odds: 3 are not enough, 20 are.
  for (int i = 0; i < 3; ++i) map.insert(wall, {}, o, kRobot);
  EXPECT_TRUE(map.is_occupied(Vector3d(1.0, 0, 1)));
  for (int i = 0; i < 17; ++i) map.insert(wall, {}, o, kRobot);
  EXPECT_FALSE(map.is_occupied(Vector3d(1.0, 0, 1)));
  EXPECT_EQ(map.occupancy_at(Vector3d(1.0, 0, 1)), 0);
}

namespace {
// The triangles of a mesh as a sorted list of their corners (each triangle rotated so its smallest
// corner comes first, the winding kept), rounded to 0.1 mm: two meshes of the same surface compare equal
// whatever the order of blocks and vertices.
std::vector<std::array<long, 9>> triangle_set(const MeshData& m) {
  std::vector<std::array<long, 9>> out;
  for (std::size_t t = 0; t + 2 < m.triangles.size(); t += 3) {
    std::array<std::array<long, 3>, 3> c;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) c[k][a] = std::lround(m.vertices[3 * m.triangles[t + k] + a] * 1e4);
    const int first = static_cast<int>(std::min_element(c.begin(), c.end()) - c.begin());
    std::array<long, 9> tri;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) tri[3 * k + a] = c[(first + k) % 3][a];
    out.push_back(tri);
  }
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

TEST(Mesh, TheIncrementalMeshIsTheFullRemeshAfterRandomUpdates) {
  // Random clouds of a sphere and a slanted plane from random origins, meshed after each cloud; then
  // the field is saved and loaded (every block meshed afresh). The two meshes hold the same triangles.
  // Points near block corners make a change reach blocks that share only an edge or a corner.
  Tsdf incremental(TsdfParams{});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int cloud = 0; cloud < 12; ++cloud) {
    std::vector<Vector3f> pts;
    const Vector3d centre(0.4 + 0.1 * u(rng), 0.4 + 0.1 * u(rng), 0.42 + 0.1 * u(rng));
    for (int i = 0; i < 1500; ++i) {
      Vector3d d(u(rng), u(rng), u(rng));
      if (d.norm() < 1e-3) continue;
      pts.push_back((centre + 0.25 * d.normalized()).cast<float>());
      const double x = 1.2 * u(rng), y = 1.2 * u(rng);
      pts.push_back(Vector3f(float(x), float(y), float(0.8 + 0.2 * x - 0.1 * y)));
    }
    const Vector3d origin(0.4 + 2 * u(rng), 0.4 + 2 * u(rng), 2.0 + 0.5 * u(rng));
    incremental.integrate(pts, origin, cloud % 2 ? kRobot : kDevice);
    incremental.update_mesh();
  }
  // A plane z = 0.42 seen from above, then one ray straight down the voxel column at block-local
  // (0, 0, .) of the blocks at x, y = 0.4 m to a point 8 cm higher: only that column changes, and the
  // cells it shares with the blocks diagonally below (an edge, not a face) change with it.
  std::vector<Vector3f> plane;
  for (double x = 0.0; x <= 0.8; x += 0.02)
    for (double y = 0.0; y <= 0.8; y += 0.02) plane.emplace_back(float(x), float(y), 0.42f);
  for (int i = 0; i < 3; ++i) incremental.integrate(plane, Vector3d(0.41, 0.41, 2.0), kRobot);
  incremental.update_mesh();
  for (int i = 0; i < 5; ++i) incremental.integrate({Vector3f(0.425f, 0.425f, 0.50f)}, Vector3d(0.425, 0.425, 2.0), kRobot);
  incremental.update_mesh();
  std::stringstream file;
  ASSERT_TRUE(incremental.save(file));
  Tsdf full(TsdfParams{});
  ASSERT_TRUE(full.load(file));
  full.update_mesh();
  const auto a = triangle_set(incremental.mesh()), b = triangle_set(full.mesh());
  ASSERT_GT(b.size(), 1000u);
  EXPECT_EQ(a.size(), b.size());
  EXPECT_TRUE(a == b);
}

namespace {
struct QueuedCloud {
  int source;
  int seq;
};
}  // namespace

TEST(CloudQueue, AFastSourceIsServedWhileASlowOneKeepsComing) {
  // The camera's clouds every 80 ms, the headset's every 330 ms, and an update that takes 500 ms:
  // the worker takes one cloud per 500 ms. Each source gets about half of them, the newest waiting.
  // Served in arrival order, the camera got none after its first (each newer one dropped the oldest
  // waiting one and joined behind the headset's).
  mri::mapping::CloudQueue<QueuedCloud> q(2);
  int taken[2] = {0, 0}, dropped = 0, seq = 0;
  double next_camera = 0, next_headset = 0, worker_free = 0;
  for (int ms = 0; ms < 100000; ++ms) {
    const double t = ms * 1e-3;
    if (t >= next_camera) {
      dropped += q.push({0, ++seq});
      next_camera += 0.08;
    }
    if (t >= next_headset) {
      dropped += q.push({1, ++seq});
      next_headset += 0.33;
    }
    if (t >= worker_free && !q.empty()) {
      ++taken[q.pop()->source];
      worker_free = t + 0.5;
    }
  }
  EXPECT_GT(dropped, 0);
  EXPECT_GE(taken[0], 95);  // of about 200 updates in 100 s
  EXPECT_GE(taken[1], 95);
  EXPECT_LE(q.size(), 4u);  // at most two of each source wait
}

TEST(CloudQueue, NewestWinsWithinASourceAndOneSourceAloneIsServedInOrder) {
  mri::mapping::CloudQueue<QueuedCloud> q(2);
  EXPECT_FALSE(q.push({0, 1}));
  EXPECT_FALSE(q.push({0, 2}));
  EXPECT_TRUE(q.push({0, 3}));  // 1 dropped
  EXPECT_EQ(q.pop()->seq, 2);
  EXPECT_EQ(q.pop()->seq, 3);
  EXPECT_FALSE(q.pop().has_value());
}

// The blocked flag table is a map from packed key to byte: it agrees with std::map on random keys,
// on both packings the map uses (16 bits per axis for voxels, 21 for border cells), with neighbours
// across block edges; references from at() survive later insertions; and memory follows the blocks
// touched: a dense 2.4 m cube of 5 cm voxels (48^3 keys) is 6^3 = 216 blocks of 512 B.
TEST(BlockFlags, IsAMapFromKeyToByteWithMemoryPerBlockTouched) {
  for (const int bits : {16, 21}) {
    BlockFlags table(bits);
    std::map<std::uint64_t, std::uint8_t> reference;
    std::mt19937_64 rng(bits);
    const std::uint64_t field = (1ull << bits) - 1;
    auto pack = [&](std::uint64_t x, std::uint64_t y, std::uint64_t z) { return x | (y << bits) | (z << (2 * bits)); };
    std::uint8_t& first = table.at(pack(7, 7, 7));  // a block's last key
    first = 42;
    reference[pack(7, 7, 7)] = 42;
    for (int i = 0; i < 20000; ++i) {
      const std::uint64_t x = (field / 2 + rng() % 64) & field, y = (field / 2 + rng() % 64) & field, z = rng() % 64;
      const std::uint64_t k = pack(x, y, z);
      const std::uint8_t v = static_cast<std::uint8_t>(rng() % 255 + 1);
      if (rng() % 3 == 0) {
        ASSERT_EQ(table.get(k), reference.count(k) ? reference[k] : 0) << "bits " << bits;
      } else {
        table.at(k) = v;
        reference[k] = v;
      }
    }
    EXPECT_EQ(first, 42) << "a reference from at() moved";
    EXPECT_EQ(table.get(pack(8, 7, 7)), 0) << "the next block's first key";
    for (const auto& [k, v] : reference) ASSERT_EQ(table.get(k), v);
    table.clear();
    EXPECT_EQ(table.get(pack(7, 7, 7)), 0);
    EXPECT_EQ(table.blocks(), 0u);
  }
  BlockFlags dense(16);
  for (std::uint64_t x = 0; x < 48; ++x)
    for (std::uint64_t y = 0; y < 48; ++y)
      for (std::uint64_t z = 0; z < 48; ++z) dense.at((x + 32768) << 32 | (y + 32768) << 16 | (z + 32768)) = 1;
  EXPECT_EQ(dense.blocks(), 216u);
  EXPECT_LT(dense.memory_bytes(), 216u * 512 + 16384);  // 110 592 bytes of flags and a small index
}

TEST(LocalPacer, MapLocalGoesOutOnANewCloudOrAMoveAtMostTenTimesASecondEachAndEverySecondAnyway) {
  mri::mapping::LocalPacer p(mri::mapping::LocalPacerParams{10.0, 0.1, 1.0});
  const Vector3d o(0, 0, 1);
  EXPECT_TRUE(p.due(0.0, 0, o)) << "the first goes out at once";
  p.published(0.0, 0, o);
  EXPECT_FALSE(p.due(0.05, 1, o)) << "a cloud 50 ms later waits for the 100 ms cap";
  EXPECT_TRUE(p.due(0.10, 1, o));
  p.published(0.10, 1, o);
  EXPECT_FALSE(p.due(0.30, 1, o + Vector3d(0.05, 0, 0))) << "no cloud, moved 5 cm";
  EXPECT_TRUE(p.due(0.30, 1, o + Vector3d(0.15, 0, 0))) << "moved 15 cm";
  EXPECT_TRUE(p.due(0.30, 1, o, true)) << "a clear";
  EXPECT_FALSE(p.due(1.09, 1, o));
  EXPECT_TRUE(p.due(1.10, 1, o)) << "one second after the last, unchanged";
  // A move at 0.30 s does not hold back the cloud of 0.32 s: the last cloud went out at 0.10 s.
  p.published(0.30, 1, o + Vector3d(0.15, 0, 0));
  EXPECT_TRUE(p.due(0.32, 2, o + Vector3d(0.15, 0, 0)));
  EXPECT_FALSE(p.due(0.32, 1, o + Vector3d(0.30, 0, 0))) << "a second move within 100 ms waits";
}
