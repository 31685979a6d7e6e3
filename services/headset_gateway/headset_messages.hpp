// What the headset publishes (rosbridge JSON `msg` objects), decoded into numbers with every field
// checked. No sockets and no DDS; the gateway node places the results in W and publishes them.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "rosbridge.hpp"

namespace mri::gateway {

// Completes a partial message as rosbridge does: every field of `defaults` (the type's default
// message) that msg lacks is added with its default value; nested objects are completed field by
// field. The paths of the fields added outside `header` go to filled ("pose.orientation.w"). Fields
// msg has are left as they are, right or wrong: decoding judges them.
void complete_message(Json& msg, const Json& defaults, std::vector<std::string>& filled);
// The default messages of the types the headset publishes (ROS 2's defaults: a quaternion's w is 1).
Json default_message(const std::string& ros2_type);

// header.frame_id, or "" when absent or not a string.
std::string frame_id(const Json& msg);
// header.stamp in nanoseconds: {sec, nanosec} as ROS 2 has it, or {secs, nsecs} as ROS 1 clients
// (roslib) send it; non-negative integers, nanoseconds below 1e9. 0 when absent or zero.
bool decode_stamp(const Json& msg, std::int64_t& stamp_ns, std::string& error);
// pose.position: three finite numbers.
bool decode_position(const Json& msg, Eigen::Vector3d& out, std::string& error);
// pose.orientation when present: a unit quaternion (norm within 1e-2), returned normalised;
// identity and present = false when absent.
bool decode_orientation(const Json& msg, Eigen::Quaterniond& out, bool& present, std::string& error);
// The damping function number that keeps the admittance's configured one (InteractionMode
// DAMPING_CONFIGURED; the gateway node checks it against the IDL).
constexpr std::uint8_t kDampingAsConfigured = 255;
// mode 0 or 1; damping_function 0-2, 255, or absent (255: the configured function).
bool decode_mode(const Json& msg, std::uint8_t& mode, std::uint8_t& damping_function, std::string& error);
// Spatial-mapping points: a PointCloud2-like object with integer width, height and point_step
// (x, y, z float32 first in each point) and base64 `data` of exactly width * height * point_step
// bytes. At most max_points points. Non-finite points are kept (the map counts and drops them).
bool decode_points(const Json& msg, std::size_t max_points, std::vector<Eigen::Vector3f>& out, std::string& error);

}  // namespace mri::gateway
