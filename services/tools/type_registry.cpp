#include "type_registry.hpp"

#include "printer.hpp"

namespace mri::tools {

std::string ros_type_name(const std::string& dds_name) {
  const std::string marker = "::msg::dds_::";
  const auto pos = dds_name.find(marker);
  if (pos == std::string::npos || dds_name.empty() || dds_name.back() != '_') return dds_name;
  return dds_name.substr(0, pos) + "/msg/" + dds_name.substr(pos + marker.size(), dds_name.size() - pos - marker.size() - 1);
}

namespace {
template <class Msg>
TypeEntry entry() {
  using PubSub = typename dds::PubSubTypeOf<Msg>::type;
  TypeEntry e;
  e.dds_name = PubSub().getName();
  e.ros_name = ros_type_name(e.dds_name);
  e.type_support = [] { return eprosima::fastdds::dds::TypeSupport(new PubSub()); };
  e.make_sample = [] { return std::shared_ptr<void>(new Msg(), [](void* p) { delete static_cast<Msg*>(p); }); };
  e.to_yaml = [](const void* sample, std::size_t max_elements) {
    return to_yaml(*static_cast<const Msg*>(sample), max_elements);
  };
  return e;
}
}  // namespace

const std::vector<TypeEntry>& all_types() {
  static const std::vector<TypeEntry> types = {
      entry<builtin_interfaces::msg::Time>(),   entry<std_msgs::msg::Header>(),
      entry<geometry_msgs::msg::Point>(),       entry<geometry_msgs::msg::Vector3>(),
      entry<geometry_msgs::msg::Quaternion>(),  entry<geometry_msgs::msg::Pose>(),
      entry<geometry_msgs::msg::PoseStamped>(), entry<geometry_msgs::msg::Twist>(),
      entry<sensor_msgs::msg::PointCloud2>(),   entry<nav_msgs::msg::Odometry>(),
      entry<nav_msgs::msg::Path>(),             entry<octomap_msgs::msg::Octomap>(),
      entry<mri_msgs::msg::SensorCloud>(),      entry<mri_msgs::msg::LocalMap>(),
      entry<mri_msgs::msg::Mesh>(),             entry<mri_msgs::msg::VirtualForce>(),
      entry<mri_msgs::msg::Goal>(),             entry<mri_msgs::msg::InteractionMode>(),
      entry<mri_msgs::msg::PlannerStatus>(),    entry<mri_msgs::msg::Setpoint>(),
      entry<mri_msgs::msg::AdmittanceState>(),  entry<mri_msgs::msg::ServiceStatus>(),
      entry<mri_msgs::msg::MapCommand>(),       entry<mri_msgs::msg::SimEvent>(),
      entry<visualization_msgs::msg::Marker>(),
      entry<px4_msgs::msg::TrajectorySetpoint>(),
      entry<px4_msgs::msg::OffboardControlMode>(), entry<px4_msgs::msg::VehicleOdometry>(),
      entry<px4_msgs::msg::VehicleCommand>(),   entry<px4_msgs::msg::VehicleStatus>(),
  };
  return types;
}

const TypeEntry* find_type(const std::string& dds_name) {
  for (const auto& t : all_types())
    if (t.dds_name == dds_name) return &t;
  return nullptr;
}

}  // namespace mri::tools
