// The mapping service's messages <-> the mapping library's structs. Every input is decoded and
// validated into one result type that names the rejection counter when it is refused; the library's
// constants are bound to the IDL's here, so a renumbered constant fails the build. No transport: the
// node reads and writes, this converts.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "cloud.hpp"
#include "fused_map.hpp"
#include "mri_msgs/msg/LocalMap.h"
#include "mri_msgs/msg/MapCommand.h"
#include "visualization_msgs/msg/Marker.h"
#include "mri_msgs/msg/Mesh.h"
#include "mri_msgs/msg/SensorCloud.h"
#include "msg/cloud.hpp"
#include "msg/decoded.hpp"
#include "msg/stamp.hpp"
#include "nav_msgs/msg/Odometry.h"
#include "octomap_msgs/msg/Octomap.h"
#include "sensor_msgs/msg/PointCloud2.h"
#include "tsdf.hpp"

namespace mri::mapping::wire {

namespace field_k = sensor_msgs::msg::PointField_Constants;
namespace cloud_k = mri_msgs::msg::SensorCloud_Constants;
namespace command_k = mri_msgs::msg::MapCommand_Constants;

// A cloud's source is its bit in the map's provenance.
static_assert(kRobot == cloud_k::SOURCE_ROBOT);
static_assert(kDevice == cloud_k::SOURCE_DEVICE);
static_assert(static_cast<std::uint8_t>(FieldType::int8) == field_k::INT8);
static_assert(static_cast<std::uint8_t>(FieldType::uint8) == field_k::UINT8);
static_assert(static_cast<std::uint8_t>(FieldType::int16) == field_k::INT16);
static_assert(static_cast<std::uint8_t>(FieldType::uint16) == field_k::UINT16);
static_assert(static_cast<std::uint8_t>(FieldType::int32) == field_k::INT32);
static_assert(static_cast<std::uint8_t>(FieldType::uint32) == field_k::UINT32);
static_assert(static_cast<std::uint8_t>(FieldType::float32) == field_k::FLOAT32);
static_assert(static_cast<std::uint8_t>(FieldType::float64) == field_k::FLOAT64);

template <class T>
using Decoded = msg::Decoded<T>;

// Every rejection counter of the service, as it appears on `diagnostics`.
namespace rejected {
using mapping::rejected::cloud_bigendian;
using mapping::rejected::cloud_empty;
using mapping::rejected::cloud_fields;
using mapping::rejected::cloud_size;
using mapping::rejected::cloud_strides;
inline constexpr const char* cloud_source = "rejected.cloud_source";
inline constexpr const char* cloud_pose_nonfinite = "rejected.cloud_pose_nonfinite";
inline constexpr const char* cloud_pose_not_unit = "rejected.cloud_pose_not_unit";
inline constexpr const char* odometry_nonfinite = "rejected.odometry_nonfinite";
inline constexpr const char* map_command = "rejected.map_command";
inline constexpr const char* all[] = {cloud_empty,  cloud_bigendian,      cloud_fields,        cloud_strides,
                                      cloud_size,   cloud_source,         cloud_pose_nonfinite, cloud_pose_not_unit,
                                      odometry_nonfinite, map_command};
}  // namespace rejected

// A PointCloud2's layout and bytes as the mapping library reads them (no copy of the data).
inline CloudView cloud_view(const sensor_msgs::msg::PointCloud2& c) {
  CloudView view;
  view.width = c.width();
  view.height = c.height();
  view.point_step = c.point_step();
  view.row_step = c.row_step();
  view.is_bigendian = c.is_bigendian();
  for (const auto& f : c.fields()) view.fields.push_back({f.name(), f.offset(), f.datatype(), f.count()});
  view.data = c.data().data();
  view.size = c.data().size();
  return view;
}

// robot/points or headset/points: the points in the sensor frame and the sensor's pose in W. The
// cloud's own source must be the topic's; non-finite points are dropped and counted.
struct CloudInput {
  SourceBit source = kRobot;
  Eigen::Isometry3d sensor_to_world = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3f> points;
  std::size_t nonfinite = 0;
  Nanoseconds stamp_ns = 0;
};
inline Decoded<CloudInput> cloud(const mri_msgs::msg::SensorCloud& m, SourceBit topic_source, double pose_tolerance) {
  if (m.source() != topic_source) return Decoded<CloudInput>::refuse(rejected::cloud_source);
  const auto& q = m.sensor_pose().orientation();
  const auto& t = m.sensor_pose().position();
  const double qn = std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w());
  if (!std::isfinite(t.x()) || !std::isfinite(t.y()) || !std::isfinite(t.z()) || !std::isfinite(qn))
    return Decoded<CloudInput>::refuse(rejected::cloud_pose_nonfinite);
  if (std::abs(qn - 1.0) > pose_tolerance) return Decoded<CloudInput>::refuse(rejected::cloud_pose_not_unit);
  DecodeResult decoded = decode_xyz(cloud_view(m.cloud()));
  if (!decoded.error.empty()) return Decoded<CloudInput>::refuse(decoded.counter, decoded.error);
  CloudInput out;
  out.source = topic_source;
  out.sensor_to_world = Eigen::Translation3d(t.x(), t.y(), t.z()) * Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized();
  out.points = std::move(decoded.points);
  out.nonfinite = decoded.nonfinite;
  out.stamp_ns = msg::to_ns(m.header().stamp());
  return Decoded<CloudInput>::ok(std::move(out));
}

inline Decoded<Eigen::Vector3d> odometry_position(const nav_msgs::msg::Odometry& m) {
  const auto& p = m.pose().pose().position();
  const Eigen::Vector3d v(p.x(), p.y(), p.z());
  if (!v.allFinite()) return Decoded<Eigen::Vector3d>::refuse(rejected::odometry_nonfinite);
  return Decoded<Eigen::Vector3d>::ok(v);
}

enum class Command { clear, save };
inline Decoded<Command> command(const mri_msgs::msg::MapCommand& m) {
  if (m.command() == command_k::COMMAND_CLEAR) return Decoded<Command>::ok(Command::clear);
  if (m.command() == command_k::COMMAND_SAVE) return Decoded<Command>::ok(Command::save);
  return Decoded<Command>::refuse(rejected::map_command);
}

// map/local: the occupied voxels near the drone with their sources, and the border of unobserved
// space around it (cells of unknown_cell_m; empty when nothing is unobserved), in W.
inline mri_msgs::msg::LocalMap local_map(VoxelList voxels, std::vector<float> unknown_xyz, double unknown_cell_m,
                                         const Eigen::Vector3d& center, double radius_m, double resolution_m,
                                         std::uint64_t revision, Nanoseconds stamp) {
  mri_msgs::msg::LocalMap m;
  m.header(msg::header(stamp, "world"));
  m.occupied_xyz(std::move(voxels.xyz));
  m.sources(std::move(voxels.sources));
  m.unknown_xyz(std::move(unknown_xyz));
  m.unknown_cell_m(unknown_cell_m);
  m.revision(revision);
  m.center().x(center.x());
  m.center().y(center.y());
  m.center().z(center.z());
  m.radius_m(radius_m);
  m.resolution_m(resolution_m);
  return m;
}

// map/voxels: x, y, z float32 and a uint32 source (bit 0 robot, bit 1 device) per voxel.
inline sensor_msgs::msg::PointCloud2 voxels(const VoxelList& v, Nanoseconds stamp) {
  sensor_msgs::msg::PointCloud2 pc;
  const std::uint32_t n = static_cast<std::uint32_t>(v.sources.size());
  pc.header(msg::header(stamp, "world"));
  msg::set_xyz_layout(pc, n, true);
  for (std::uint32_t i = 0; i < n; ++i) {
    std::memcpy(&pc.data()[16 * i], &v.xyz[3 * i], 12);
    const std::uint32_t s = v.sources[i];
    std::memcpy(&pc.data()[16 * i + 12], &s, 4);
  }
  return pc;
}

// map/octomap: OctoMap's binary stream of the tree (octomap_msgs' layout, id "OcTree").
inline octomap_msgs::msg::Octomap octomap(const std::string& binary_tree, double resolution_m, Nanoseconds stamp) {
  octomap_msgs::msg::Octomap m;
  m.header(msg::header(stamp, "world"));
  m.binary(true);
  m.id("OcTree");
  m.resolution(resolution_m);
  m.data().assign(binary_tree.begin(), binary_tree.end());
  return m;
}

inline mri_msgs::msg::Mesh mesh(MeshData md, std::uint64_t revision, Nanoseconds stamp) {
  mri_msgs::msg::Mesh m;
  m.header(msg::header(stamp, "world"));
  m.revision(revision);
  m.vertices(std::move(md.vertices));
  m.normals(std::move(md.normals));
  m.colors(std::move(md.colors));
  m.triangles(std::move(md.triangles));
  return m;
}

// The mesh as RViz2 and Foxglove draw it: one visualization_msgs/Marker TRIANGLE_LIST in W, three
// points per triangle, each with its vertex's colour (the provenance colour, opaque): the triangles
// whose first corner lies within radius_m of center, in the mesh's order, at most max_triangles.
// Triangles with an index past the vertices are left out.
inline visualization_msgs::msg::Marker mesh_marker(const MeshData& md, Nanoseconds stamp, const Eigen::Vector3d& center, double radius_m,
                                                   std::size_t max_triangles) {
  namespace K = visualization_msgs::msg::Marker_Constants;
  visualization_msgs::msg::Marker m;
  m.header(msg::header(stamp, "world"));
  m.ns("mri/mesh");
  m.id(0);
  m.type(K::TRIANGLE_LIST);
  m.action(K::ADD);
  m.pose().orientation().w(1);
  m.scale().x(1), m.scale().y(1), m.scale().z(1);
  m.color().r(1), m.color().g(1), m.color().b(1), m.color().a(1);
  const std::size_t n = md.vertices.size() / 3;
  const bool coloured = md.colors.size() == 3 * n;
  m.points().reserve(std::min(md.triangles.size(), 3 * max_triangles));
  if (coloured) m.colors().reserve(std::min(md.triangles.size(), 3 * max_triangles));
  std::size_t kept = 0;
  for (std::size_t t = 0; t + 2 < md.triangles.size() && kept < max_triangles; t += 3) {
    if (md.triangles[t] >= n || md.triangles[t + 1] >= n || md.triangles[t + 2] >= n) continue;
    const std::uint32_t first = md.triangles[t];
    const Eigen::Vector3d corner(md.vertices[3 * first], md.vertices[3 * first + 1], md.vertices[3 * first + 2]);
    if ((corner - center).norm() > radius_m) continue;
    ++kept;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = md.triangles[t + static_cast<std::size_t>(k)];
      geometry_msgs::msg::Point p;
      p.x(md.vertices[3 * v]), p.y(md.vertices[3 * v + 1]), p.z(md.vertices[3 * v + 2]);
      m.points().push_back(p);
      if (coloured) {
        std_msgs::msg::ColorRGBA c;
        c.r(md.colors[3 * v] / 255.0f), c.g(md.colors[3 * v + 1] / 255.0f), c.b(md.colors[3 * v + 2] / 255.0f), c.a(1.0f);
        m.colors().push_back(c);
      }
    }
  }
  return m;
}

}  // namespace mri::mapping::wire
