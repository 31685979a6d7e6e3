#include "cloud.hpp"

#include <cmath>
#include <cstring>

namespace mri::mapping {

namespace {
DecodeResult fail(const char* counter, std::string message) {
  DecodeResult r;
  r.counter = counter;
  r.error = std::move(message);
  return r;
}

std::size_t type_size(std::uint8_t datatype) {
  switch (static_cast<FieldType>(datatype)) {
    case FieldType::int8: case FieldType::uint8: return 1;
    case FieldType::int16: case FieldType::uint16: return 2;
    case FieldType::int32: case FieldType::uint32: case FieldType::float32: return 4;
    case FieldType::float64: return 8;
  }
  return 0;
}
}  // namespace

DecodeResult decode_xyz(const CloudView& c) {
  const std::uint64_t n = static_cast<std::uint64_t>(c.width) * c.height;
  if (n == 0) return fail(rejected::cloud_empty, "cloud has no points");
  if (c.is_bigendian) return fail(rejected::cloud_bigendian, "big-endian clouds are not supported");
  const FieldDesc* xyz[3] = {nullptr, nullptr, nullptr};
  const char* names[3] = {"x", "y", "z"};
  for (const auto& f : c.fields) {
    const std::size_t sz = type_size(f.datatype);
    if (sz == 0) return fail(rejected::cloud_fields, "field '" + f.name + "' has unknown datatype " + std::to_string(f.datatype));
    if (static_cast<std::uint64_t>(f.offset) + sz * std::max<std::uint32_t>(f.count, 1) > c.point_step)
      return fail(rejected::cloud_fields, "field '" + f.name + "' lies outside point_step " + std::to_string(c.point_step));
    for (int i = 0; i < 3; ++i)
      if (f.name == names[i]) xyz[i] = &f;
  }
  for (int i = 0; i < 3; ++i) {
    if (!xyz[i]) return fail(rejected::cloud_fields, std::string("cloud has no '") + names[i] + "' field");
    if (xyz[i]->datatype != static_cast<std::uint8_t>(FieldType::float32) && xyz[i]->datatype != static_cast<std::uint8_t>(FieldType::float64))
      return fail(rejected::cloud_fields, std::string("field '") + names[i] + "' is not FLOAT32 or FLOAT64");
    if (xyz[i]->count != 1) return fail(rejected::cloud_fields, std::string("field '") + names[i] + "' has count != 1");
  }
  if (static_cast<std::uint64_t>(c.row_step) < static_cast<std::uint64_t>(c.width) * c.point_step)
    return fail(rejected::cloud_strides, "row_step " + std::to_string(c.row_step) + " < width * point_step");
  if (static_cast<std::uint64_t>(c.row_step) * c.height != c.size)
    return fail(rejected::cloud_size, "data has " + std::to_string(c.size) + " bytes, row_step * height is " +
                                           std::to_string(static_cast<std::uint64_t>(c.row_step) * c.height));
  DecodeResult r;
  r.points.reserve(static_cast<std::size_t>(n));
  for (std::uint32_t row = 0; row < c.height; ++row) {
    const std::uint8_t* base = c.data + static_cast<std::size_t>(row) * c.row_step;
    for (std::uint32_t col = 0; col < c.width; ++col) {
      const std::uint8_t* p = base + static_cast<std::size_t>(col) * c.point_step;
      float v[3];
      for (int i = 0; i < 3; ++i) {
        if (xyz[i]->datatype == static_cast<std::uint8_t>(FieldType::float32)) {
          std::memcpy(&v[i], p + xyz[i]->offset, 4);
        } else {
          double d;
          std::memcpy(&d, p + xyz[i]->offset, 8);
          v[i] = static_cast<float>(d);
        }
      }
      if (std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2])) r.points.emplace_back(v[0], v[1], v[2]);
      else ++r.nonfinite;
    }
  }
  return r;
}

}  // namespace mri::mapping
