#include "map_store.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

namespace mri::mapping {

namespace {
constexpr char kFileMagic[8] = {'M', 'R', 'I', '-', 'M', 'A', 'P', '\n'};
constexpr std::size_t kHeaderBytes = 8 + 4 + 8 + 8 + 4;

const std::array<std::uint32_t, 256> kCrcTable = [] {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}();

template <class T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}
template <class T>
T get(const std::string& in, std::size_t at) {
  T v;
  std::memcpy(&v, in.data() + at, sizeof v);
  return v;
}
}  // namespace

std::uint32_t crc32(const void* data, std::size_t n, std::uint32_t crc) {
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) crc = kCrcTable[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

InsertStats MapStore::insert(const Prepared& cloud, const Eigen::Vector3d& origin, SourceBit source) {
  InsertStats st = map.insert(cloud.hits_w, cloud.max_range_w, origin, source, cloud.clear_w);
  if (mesh_enabled) tsdf.integrate(cloud.hits_w, origin, source);
  return st;
}

void MapStore::clear() {
  map.clear();
  tsdf.clear();
}

std::string map_file(const std::string& payload, double resolution_m) {
  std::string fields;  // what the checksum covers ahead of the payload
  put(fields, kMapFileVersion);
  put(fields, resolution_m);
  put(fields, static_cast<std::uint64_t>(payload.size()));
  const std::uint32_t crc = crc32(payload.data(), payload.size(), crc32(fields.data(), fields.size()));
  std::string out(kFileMagic, sizeof kFileMagic);
  out += fields;
  put(out, crc);
  out += payload;
  return out;
}

std::string MapStore::serialize() const {
  std::ostringstream body;
  if (!map.save(body) || !tsdf.save(body)) return {};
  return map_file(body.str(), map.params().resolution_m);
}

bool MapStore::save(const std::string& path) const {
  const std::string bytes = serialize();
  if (bytes.empty()) return false;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return false;
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) return false;
  }
  return std::rename(tmp.c_str(), path.c_str()) == 0;
}

std::string MapStore::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "no such file";
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return "cannot read it";
  return load_bytes(bytes);
}

std::string read_map_header(const std::string& bytes, MapFileHeader& h) {
  if (bytes.size() < sizeof kFileMagic || std::memcmp(bytes.data(), kFileMagic, sizeof kFileMagic) != 0)
    return "not an MRI map file (no MRI-MAP header)";
  if (bytes.size() < kHeaderBytes) return "truncated: " + std::to_string(bytes.size()) + " bytes, shorter than the header";
  h.version = get<std::uint32_t>(bytes, 8);
  h.resolution_m = get<double>(bytes, 12);
  h.payload_bytes = get<std::uint64_t>(bytes, 20);
  h.crc = get<std::uint32_t>(bytes, 28);
  return {};
}

std::string MapStore::load_bytes(const std::string& bytes) {
  MapFileHeader h;
  if (std::string why = read_map_header(bytes, h); !why.empty()) return why;
  if (h.version != kMapFileVersion)
    return "format version " + std::to_string(h.version) + "; this build reads version " + std::to_string(kMapFileVersion);
  const double res = h.resolution_m;
  const std::uint64_t length = h.payload_bytes;
  const std::uint32_t crc = h.crc;
  if (length != bytes.size() - kHeaderBytes)
    return "truncated or padded: the header announces " + std::to_string(length) + " bytes of map, the file holds " +
           std::to_string(bytes.size() - kHeaderBytes);
  if (crc32(bytes.data() + kHeaderBytes, static_cast<std::size_t>(length), crc32(bytes.data() + 8, 20)) != crc)
    return "damaged: its checksum does not match";
  if (!(std::abs(res - map.params().resolution_m) <= 1e-9)) {
    std::ostringstream why;
    why << "made at a resolution of " << res << " m; this map is at " << map.params().resolution_m << " m";
    return why.str();
  }
  std::istringstream in(bytes.substr(kHeaderBytes));
  FusedMap m(map.params());
  Tsdf t(tsdf.params());
  if (!m.load(in)) return "damaged: the octree does not parse";
  if (!t.load(in)) return "damaged: the mesh's TSDF does not parse";
  map = std::move(m);
  tsdf = std::move(t);
  tsdf.update_mesh();
  return {};
}

}  // namespace mri::mapping
