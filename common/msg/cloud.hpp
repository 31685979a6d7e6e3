// Building sensor_msgs/PointCloud2 of float32 x, y, z (and optionally a uint32 source) points.
#pragma once

#include <cstring>

#include "sensor_msgs/msg/PointCloud2.h"

namespace mri::msg {

// Sets an unordered layout of n points: x, y, z float32 (point_step 12), or with a uint32 `source`
// after them (point_step 16). Resizes data to fit.
inline void set_xyz_layout(sensor_msgs::msg::PointCloud2& pc, std::uint32_t n, bool with_source = false) {
  const std::uint32_t step = with_source ? 16 : 12;
  pc.height(1);
  pc.width(n);
  pc.is_bigendian(false);
  pc.is_dense(true);
  pc.point_step(step);
  pc.row_step(step * n);
  pc.fields().clear();
  const char* names[4] = {"x", "y", "z", "source"};
  for (std::uint32_t i = 0; i < (with_source ? 4u : 3u); ++i) {
    sensor_msgs::msg::PointField f;
    f.name(names[i]);
    f.offset(4 * i);
    namespace k = sensor_msgs::msg::PointField_Constants;
    f.datatype(i < 3 ? k::FLOAT32 : k::UINT32);  // the source is a bit mask
    f.count(1);
    pc.fields().push_back(f);
  }
  pc.data().resize(static_cast<std::size_t>(step) * n);
}

// An x, y, z float32 cloud from packed coordinates (x0, y0, z0, x1, ...).
inline void fill_xyz(sensor_msgs::msg::PointCloud2& pc, const float* xyz, std::uint32_t n) {
  set_xyz_layout(pc, n, false);
  if (n) std::memcpy(pc.data().data(), xyz, static_cast<std::size_t>(n) * 12);
}

}  // namespace mri::msg
