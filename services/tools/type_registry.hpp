// The message types the `mri` tool can read by their DDS type name.
#pragma once

#include <fastdds/dds/topic/TypeSupport.hpp>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace mri::tools {

struct TypeEntry {
  std::string dds_name;  // "nav_msgs::msg::dds_::Odometry_"
  std::string ros_name;  // "nav_msgs/msg/Odometry"
  std::function<eprosima::fastdds::dds::TypeSupport()> type_support;
  std::function<std::shared_ptr<void>()> make_sample;
  std::function<std::string(const void* sample, std::size_t max_elements)> to_yaml;
};

// nullptr when the type is not one of the pipeline's.
const TypeEntry* find_type(const std::string& dds_name);
const std::vector<TypeEntry>& all_types();
// "nav_msgs::msg::dds_::Odometry_" -> "nav_msgs/msg/Odometry"; other names are returned unchanged.
std::string ros_type_name(const std::string& dds_name);

}  // namespace mri::tools
