#include "msgs_cmd.hpp"

#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "ros_types.hpp"

namespace mri::tools {

namespace {
void usage() {
  std::cerr << "usage: mri msgs list            every type: ROS name, DDS name, REP-2011 type hash\n"
               "       mri msgs show <type>     its ros2msg schema (pkg/msg/Type or the DDS name)\n"
               "       mri msgs json            all of it as JSON\n"
               "       mri msgs export <dir>    mri_msgs as a ROS 2 package in <dir>/mri_msgs (colcon build it)\n";
}
}  // namespace

int msgs_command(int argc, char** argv) {
  const std::string sub = argc >= 1 ? argv[0] : "";
  if (sub == "list" && argc == 1) {
    for (const dds::RosType& t : dds::ros_types()) std::cout << t.ros_name << "  " << t.dds_name << "  " << t.type_hash << "\n";
    return 0;
  }
  if (sub == "show" && argc == 2) {
    const dds::RosType* t = dds::ros_type(argv[1]);
    if (!t) {
      std::cerr << "mri msgs: no type '" << argv[1] << "' (mri msgs list names them)\n";
      return 1;
    }
    std::cout << t->schema;
    return 0;
  }
  if (sub == "json" && argc == 1) {
    nlohmann::json types = nlohmann::json::array();
    for (const dds::RosType& t : dds::ros_types())
      types.push_back({{"ros_name", t.ros_name}, {"dds_name", t.dds_name}, {"type_hash", t.type_hash}, {"schema", t.schema}});
    std::cout << nlohmann::json{{"types", types}}.dump(1) << "\n";
    return 0;
  }
  if (sub == "export" && argc == 2) {
    namespace fs = std::filesystem;
    std::size_t n = 0;
    for (const auto& [path, text] : dds::ros_package_files()) {
      const fs::path p = fs::path(argv[1]) / path;
      std::error_code ec;
      fs::create_directories(p.parent_path(), ec);
      std::ofstream out(p);
      out << text;
      if (!out) {
        std::cerr << "mri msgs: cannot write " << p << "\n";
        return 1;
      }
      ++n;
    }
    std::cout << "mri msgs: wrote " << n << " files to " << (fs::path(argv[1]) / "mri_msgs") << "\n";
    return 0;
  }
  usage();
  return 64;
}

}  // namespace mri::tools
