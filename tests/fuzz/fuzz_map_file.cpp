// A saved map file, as the mapping service reads it at start: the container (magic, version,
// resolution, length, CRC-32) and, behind it, the octree with provenance and the TSDF. Odd first
// byte: the input is the file as it is (the container's checks are what stand). Even: the input's
// rest is the payload, wrapped in a correct header and checksum, so that the octree and TSDF parsers
// see what a file that passes the checksum may hold.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "map_store.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  using namespace mri::mapping;
  static MapStore store(MapParams{}, TsdfParams{}, true);
  const std::string rest(reinterpret_cast<const char*>(data + 1), size - 1);
  if (data[0] & 1) {
    store.load_bytes(rest);
    return 0;
  }
  const std::string file = map_file(rest, store.map.params().resolution_m);
  store.load_bytes(file);
  return 0;
}
