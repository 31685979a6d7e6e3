// The message types the pipeline speaks, and the generated type support of each.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "builtin_interfaces/msg/TimePubSubTypes.h"
#include "dds/shared_bound.hpp"
#include "geometry_msgs/msg/PointPubSubTypes.h"
#include "geometry_msgs/msg/PosePubSubTypes.h"
#include "geometry_msgs/msg/PoseStampedPubSubTypes.h"
#include "geometry_msgs/msg/QuaternionPubSubTypes.h"
#include "geometry_msgs/msg/TwistPubSubTypes.h"
#include "geometry_msgs/msg/Vector3PubSubTypes.h"
#include "mri_msgs/msg/AdmittanceStatePubSubTypes.h"
#include "mri_msgs/msg/GoalPubSubTypes.h"
#include "mri_msgs/msg/InteractionModePubSubTypes.h"
#include "mri_msgs/msg/LocalMapPubSubTypes.h"
#include "mri_msgs/msg/MapCommandPubSubTypes.h"
#include "mri_msgs/msg/MeshPubSubTypes.h"
#include "mri_msgs/msg/PlannerStatusPubSubTypes.h"
#include "mri_msgs/msg/SensorCloudPubSubTypes.h"
#include "mri_msgs/msg/ServiceStatusPubSubTypes.h"
#include "mri_msgs/msg/SetpointPubSubTypes.h"
#include "mri_msgs/msg/SimEventPubSubTypes.h"
#include "mri_msgs/msg/VirtualForcePubSubTypes.h"
#include "nav_msgs/msg/OdometryPubSubTypes.h"
#include "nav_msgs/msg/PathPubSubTypes.h"
#include "octomap_msgs/msg/OctomapPubSubTypes.h"
#include "px4_msgs/msg/OffboardControlModePubSubTypes.h"
#include "px4_msgs/msg/TrajectorySetpointPubSubTypes.h"
#include "px4_msgs/msg/VehicleCommandPubSubTypes.h"
#include "px4_msgs/msg/VehicleOdometryPubSubTypes.h"
#include "px4_msgs/msg/VehicleStatusPubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"
#include "std_msgs/msg/HeaderPubSubTypes.h"
#include "visualization_msgs/msg/MarkerPubSubTypes.h"

namespace mri::dds {

// PubSubTypeOf<Msg>::type is fastddsgen's TopicDataType for Msg.
template <class Msg>
struct PubSubTypeOf;

#define MRI_DDS_TYPE(ns, Name)                        \
  template <>                                         \
  struct PubSubTypeOf<ns::msg::Name> {                \
    using type = ns::msg::Name##PubSubType;           \
  };

MRI_DDS_TYPE(builtin_interfaces, Time)
MRI_DDS_TYPE(std_msgs, Header)
MRI_DDS_TYPE(geometry_msgs, Point)
MRI_DDS_TYPE(geometry_msgs, Vector3)
MRI_DDS_TYPE(geometry_msgs, Quaternion)
MRI_DDS_TYPE(geometry_msgs, Pose)
MRI_DDS_TYPE(geometry_msgs, PoseStamped)
MRI_DDS_TYPE(geometry_msgs, Twist)
MRI_DDS_TYPE(sensor_msgs, PointCloud2)
MRI_DDS_TYPE(nav_msgs, Odometry)
MRI_DDS_TYPE(nav_msgs, Path)
MRI_DDS_TYPE(octomap_msgs, Octomap)
MRI_DDS_TYPE(mri_msgs, SensorCloud)
MRI_DDS_TYPE(mri_msgs, LocalMap)
MRI_DDS_TYPE(mri_msgs, Mesh)
MRI_DDS_TYPE(mri_msgs, VirtualForce)
MRI_DDS_TYPE(mri_msgs, Goal)
MRI_DDS_TYPE(mri_msgs, InteractionMode)
MRI_DDS_TYPE(mri_msgs, PlannerStatus)
MRI_DDS_TYPE(mri_msgs, Setpoint)
MRI_DDS_TYPE(mri_msgs, AdmittanceState)
MRI_DDS_TYPE(mri_msgs, ServiceStatus)
MRI_DDS_TYPE(mri_msgs, MapCommand)
MRI_DDS_TYPE(mri_msgs, SimEvent)
MRI_DDS_TYPE(visualization_msgs, Marker)
MRI_DDS_TYPE(px4_msgs, TrajectorySetpoint)
MRI_DDS_TYPE(px4_msgs, OffboardControlMode)
MRI_DDS_TYPE(px4_msgs, VehicleOdometry)
MRI_DDS_TYPE(px4_msgs, VehicleCommand)
MRI_DDS_TYPE(px4_msgs, VehicleStatus)

#undef MRI_DDS_TYPE

// fastddsgen's type support for Msg, declared bounded at shared_bound_bytes() when its type has one.
template <class Base>
class SizedType final : public Base {
 public:
  SizedType() : bound_(shared_bound_bytes(this->getName())) {
    if (bound_ > 0) this->m_typeSize = bound_;
  }
  bool is_bounded() const override { return bound_ > 0 || Base::is_bounded(); }

 private:
  std::uint32_t bound_;
};

template <class Msg>
eprosima::fastdds::dds::TopicDataType* make_topic_type() {
  return new SizedType<typename PubSubTypeOf<Msg>::type>();
}

// A sample's CDR bytes as they go on the wire (with the 4-byte encapsulation header), as a ROS 2
// serialized message holds them; empty when the type cannot serialise it.
template <class Msg>
std::vector<std::uint8_t> to_cdr(const Msg& m) {
  typename PubSubTypeOf<Msg>::type type;
  void* data = const_cast<Msg*>(&m);  // serialize() takes a void* and only reads it
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(data)());
  if (!type.serialize(data, &payload)) return {};
  return std::vector<std::uint8_t>(payload.data, payload.data + payload.length);
}

// A sample from its CDR bytes (with the encapsulation header); false when they are not one.
template <class Msg>
bool from_cdr(const std::vector<std::uint8_t>& bytes, Msg& out) {
  typename PubSubTypeOf<Msg>::type type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::copy(bytes.begin(), bytes.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(bytes.size());
  try {
    return type.deserialize(&payload, &out);
  } catch (...) {
    return false;  // Fast CDR throws on bytes that end too soon
  }
}

}  // namespace mri::dds
