#include "map_cmd.hpp"

#include <sys/stat.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <iterator>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>

#include <octomap/OcTree.h>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "map_store.hpp"
#include "ply.hpp"

namespace mri::tools {

namespace {
void usage() {
  std::cerr << "usage: mri map save <out_dir> [--wait S]     ask the mapping service to save, and write the live\n"
               "                                            map/octomap as map.bt and map/mesh as mesh.ply\n"
               "       mri map export <file.mrimap> <out_dir>  write map.bt, map.ot (octovis) and mesh.ply\n"
               "       mri map clear                          ask the mapping service to forget the map\n"
               "common: [--domain ID] [--namespace NS]\n";
}

bool make_dir(const std::string& dir) { return ::mkdir(dir.c_str(), 0755) == 0 || errno == EEXIST; }

mapping::MeshData to_mesh(const mri_msgs::msg::Mesh& m) {
  mapping::MeshData d;
  d.vertices = m.vertices();
  d.normals = m.normals();
  d.colors = m.colors();
  d.triangles = m.triangles();
  return d;
}

int export_file(const std::string& file, const std::string& dir) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    std::cerr << "mri map export: cannot open " << file << "\n";
    return 1;
  }
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  mapping::MapFileHeader header;
  if (std::string why = mapping::read_map_header(bytes, header); !why.empty() || !(header.resolution_m > 0)) {
    std::cerr << "mri map export: " << file << ": " << (why.empty() ? "a resolution that is not positive" : why) << "\n";
    return 1;
  }
  mapping::MapParams mp;
  mp.resolution_m = header.resolution_m;
  mapping::TsdfParams tp;
  tp.voxel_m = header.resolution_m;
  mapping::MapStore store(mp, tp, true);
  if (std::string why = store.load_bytes(bytes); !why.empty()) {
    std::cerr << "mri map export: " << file << " refused: " << why << "\n";
    return 1;
  }
  if (!make_dir(dir)) {
    std::cerr << "mri map export: cannot create " << dir << "\n";
    return 1;
  }
  const bool ok = store.map.write_bt(dir + "/map.bt") && store.map.write_ot(dir + "/map.ot") &&
                  mapping::write_ply(dir + "/mesh.ply", store.tsdf.mesh());
  std::printf("%s: %zu occupied voxels (robot %zu, device %zu), %zu mesh triangles -> %s/{map.bt,map.ot,mesh.ply}\n",
              file.c_str(), store.map.occupied_count(), store.map.occupied_count(mapping::kRobot),
              store.map.occupied_count(mapping::kDevice), store.tsdf.triangle_count(), dir.c_str());
  return ok ? 0 : 1;
}

int live(const std::string& verb, const std::string& dir, dds::DdsConfig cfg, double wait_s) {
  dds::Participant p(cfg, "mri_map");
  dds::Writer<mri_msgs::msg::MapCommand> commands(p, dds::topics::map_command);
  mri_msgs::msg::MapCommand c;
  c.command(verb == "clear" ? 1 : 2);
  c.command_id(static_cast<uint32_t>(std::chrono::system_clock::now().time_since_epoch().count() & 0x7fffffff));
  const auto wait = std::chrono::milliseconds(static_cast<long>(wait_s * 1000));
  if (!commands.wait_for_matched(1, wait)) {
    std::cerr << "mri map " << verb << ": no mapping service on domain " << cfg.domain_id << " (" << cfg.ns << ")\n";
    return 2;
  }
  commands.write(c);
  commands.wait_for_acknowledgments(wait);
  if (verb == "clear") {
    std::printf("map cleared\n");
    return 0;
  }
  dds::Reader<octomap_msgs::msg::Octomap> octo(p, dds::topics::map_octomap);
  dds::Reader<mri_msgs::msg::Mesh> mesh(p, dds::topics::map_mesh);
  std::optional<octomap_msgs::msg::Octomap> om;
  std::optional<mri_msgs::msg::Mesh> ms;
  const auto deadline = std::chrono::steady_clock::now() + wait;
  while (std::chrono::steady_clock::now() < deadline && !(om && ms)) {
    if (!om) om = octo.take();
    if (!ms) ms = mesh.take();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!make_dir(dir)) {
    std::cerr << "mri map save: cannot create " << dir << "\n";
    return 1;
  }
  int rc = 0;
  if (om) {
    // The message carries the node data alone; a .bt file has octomap's header in front.
    octomap::OcTree tree(om->resolution());
    std::istringstream data(std::string(om->data().begin(), om->data().end()));
    tree.readBinaryData(data);
    if (!data || !tree.writeBinary(dir + "/map.bt")) {
      std::cerr << "mri map save: the map/octomap data did not decode\n";
      rc = 1;
    } else {
      std::printf("map.bt: %zu nodes\n", tree.size());
    }
  } else {
    std::cerr << "no map/octomap received\n";
    rc = 1;
  }
  if (ms) {
    mapping::write_ply(dir + "/mesh.ply", to_mesh(*ms));
    std::printf("mesh.ply: %zu triangles\n", ms->triangles().size() / 3);
  } else {
    std::cerr << "no map/mesh received\n";
    rc = 1;
  }
  std::printf("the mapping service saved its map to its configured map_path\n");
  return rc;
}
}  // namespace

int map_command(int argc, char** argv) {
  if (argc < 1) {
    usage();
    return 64;
  }
  const std::string verb = argv[0];
  std::vector<std::string> positional;
  dds::DdsConfig cfg;
  double wait_s = 10;
  try {
    cfg.apply_environment();
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if ((a == "--domain" || a == "--namespace" || a == "--wait") && i + 1 < argc) {
        const std::string v = argv[++i];
        if (a == "--domain") cfg.domain_id = std::stoi(v);
        else if (a == "--namespace") cfg.ns = v;
        else wait_s = std::stod(v);
      } else {
        positional.push_back(a);
      }
    }
    if (verb == "export" && positional.size() == 2) return export_file(positional[0], positional[1]);
    if (verb == "save" && positional.size() == 1) return live(verb, positional[0], cfg, wait_s);
    if (verb == "clear" && positional.empty()) return live(verb, "", cfg, wait_s);
  } catch (const std::exception& e) {
    std::cerr << "mri map " << verb << ": " << e.what() << "\n";
    return 1;
  }
  usage();
  return 64;
}

}  // namespace mri::tools
