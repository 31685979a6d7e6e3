// The message types as ROS 2 knows them, generated from the IDL at build time
// (idl/ros_interfaces.py): for each type its DDS name, its ROS name, its REP-2011 type hash and its
// ros2msg schema with every dependency (what MCAP files and Foxglove carry). No DDS.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace mri::dds {

struct RosType {
  const char* dds_name;   // pkg::msg::dds_::Type_
  const char* ros_name;   // pkg/msg/Type
  const char* type_hash;  // RIHS01_<64 hex>
  const char* schema;     // ros2msg: the definition, then each dependency after 80 '=' and "MSG: pkg/msg/Type"
};

// Every type of the project's IDL, sorted by ROS name.
const std::vector<RosType>& ros_types();

// mri_msgs as a ROS 2 package: (path, text) of its package.xml, CMakeLists.txt and msg/*.msg.
const std::vector<std::pair<const char*, const char*>>& ros_package_files();

// The row of a DDS or ROS type name; nullptr when the IDL has no such type.
inline const RosType* ros_type(const std::string& name) {
  for (const RosType& t : ros_types())
    if (name == t.dds_name || name == t.ros_name) return &t;
  return nullptr;
}

}  // namespace mri::dds
