// A SensorCloud from points in the sensor frame: a PointCloud2 of float32 x, y, z and the sensor's
// pose in W (position, yaw quaternion parts z and w).
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

#include "dds/types.hpp"

namespace mri::test {

inline mri_msgs::msg::SensorCloud sensor_cloud(const std::vector<float>& xyz, std::uint8_t source, double x, double y,
                                               double z, double qz = 0, double qw = 1) {
  mri_msgs::msg::SensorCloud m;
  m.header().frame_id("sensor");
  m.source(source);
  m.sensor_pose().position().x(x);
  m.sensor_pose().position().y(y);
  m.sensor_pose().position().z(z);
  m.sensor_pose().orientation().z(qz);
  m.sensor_pose().orientation().w(qw);
  auto& c = m.cloud();
  c.height(1);
  c.width(static_cast<uint32_t>(xyz.size() / 3));
  c.point_step(12);
  c.row_step(12 * c.width());
  const char* names[3] = {"x", "y", "z"};
  for (uint32_t i = 0; i < 3; ++i) {
    sensor_msgs::msg::PointField f;
    f.name(names[i]);
    f.offset(4 * i);
    f.datatype(7);  // FLOAT32
    f.count(1);
    c.fields().push_back(f);
  }
  c.data().resize(xyz.size() * 4);
  std::memcpy(c.data().data(), xyz.data(), c.data().size());
  return m;
}

}  // namespace mri::test
