// Decoding the x, y, z channels of a PointCloud2 layout, with every size checked.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace mri::mapping {

// sensor_msgs/PointField's datatypes (bound to the IDL's constants in mapping_wire.hpp).
enum class FieldType : std::uint8_t { int8 = 1, uint8 = 2, int16 = 3, uint16 = 4, int32 = 5, uint32 = 6, float32 = 7, float64 = 8 };

struct FieldDesc {
  std::string name;
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;  // a FieldType
  std::uint32_t count = 1;
};

// The counters that refuse a cloud's layout, as they appear on `diagnostics`.
namespace rejected {
inline constexpr const char* cloud_empty = "rejected.cloud_empty";
inline constexpr const char* cloud_bigendian = "rejected.cloud_bigendian";
inline constexpr const char* cloud_fields = "rejected.cloud_fields";
inline constexpr const char* cloud_strides = "rejected.cloud_strides";
inline constexpr const char* cloud_size = "rejected.cloud_size";
}  // namespace rejected

// A view of a PointCloud2's layout and bytes (no copy).
struct CloudView {
  std::uint32_t width = 0, height = 0, point_step = 0, row_step = 0;
  bool is_bigendian = false;
  std::vector<FieldDesc> fields;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

struct DecodeResult {
  std::vector<Eigen::Vector3f> points;  // finite points, in the cloud's frame
  std::size_t nonfinite = 0;            // points dropped for NaN or Inf
  std::string error;                    // non-empty: the cloud was rejected, points is empty
  const char* counter = nullptr;        // the rejection's counter (rejected::cloud_empty, ...)
};

// Rejects: no points, missing or non-float x/y/z, a field outside the point, point_step or row_step
// that do not fit, data whose size is not row_step * height, big-endian data.
DecodeResult decode_xyz(const CloudView& cloud);

}  // namespace mri::mapping
