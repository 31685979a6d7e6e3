#include "map_store.hpp"

#include <cstdio>
#include <fstream>

namespace mri::mapping {

InsertStats MapStore::insert(const Prepared& cloud, const Eigen::Vector3d& origin, SourceBit source) {
  InsertStats st = map.insert(cloud.hits_w, cloud.max_range_w, origin, source, cloud.clear_w);
  if (mesh_enabled) tsdf.integrate(cloud.hits_w, origin, source);
  return st;
}

void MapStore::clear() {
  map.clear();
  tsdf.clear();
}

bool MapStore::save(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out || !map.save(out) || !tsdf.save(out)) return false;
    out.flush();
    if (!out) return false;
  }
  return std::rename(tmp.c_str(), path.c_str()) == 0;
}

bool MapStore::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  FusedMap m(map.params());
  Tsdf t(tsdf.params());
  if (!m.load(in)) return false;
  if (!t.load(in)) return false;
  map = std::move(m);
  tsdf = std::move(t);
  tsdf.update_mesh();
  return true;
}

}  // namespace mri::mapping
