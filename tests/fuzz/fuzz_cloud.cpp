// A PointCloud2 from the wire: its layout (sizes, steps, fields) and its bytes, as a DDS sample
// delivers them, decoded by the mapping service.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "cloud.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Layout: width, height, point_step, row_step (u32 each), big-endian flag, field count (u8), then
  // per field: a name selector (u8: x, y, z, other), offset (u32), datatype (u8), count (u32); the
  // rest is the point data.
  std::size_t at = 0;
  auto u32 = [&](std::uint32_t& v) {
    if (at + 4 > size) return false;
    std::memcpy(&v, data + at, 4);
    at += 4;
    return true;
  };
  auto u8 = [&](std::uint8_t& v) {
    if (at + 1 > size) return false;
    v = data[at++];
    return true;
  };
  mri::mapping::CloudView view;
  std::uint8_t big = 0, nfields = 0;
  if (!u32(view.width) || !u32(view.height) || !u32(view.point_step) || !u32(view.row_step) || !u8(big) || !u8(nfields)) return 0;
  view.is_bigendian = big & 1;
  static const char* names[] = {"x", "y", "z", "intensity"};
  for (int i = 0; i < nfields % 8; ++i) {
    mri::mapping::FieldDesc f;
    std::uint8_t name = 0;
    if (!u8(name) || !u32(f.offset) || !u8(f.datatype) || !u32(f.count)) return 0;
    f.name = names[name % 4];
    view.fields.push_back(f);
  }
  view.data = data + at;
  view.size = size - at;
  const auto result = mri::mapping::decode_xyz(view);
  // Never more points than the layout has, and none on a rejection.
  if (result.points.size() > static_cast<std::uint64_t>(view.width) * view.height) __builtin_trap();
  if (!result.error.empty() && !result.points.empty()) __builtin_trap();
  return 0;
}
