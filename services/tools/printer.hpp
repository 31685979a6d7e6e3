// Readable (YAML, as `ros2 topic echo` prints) output for every message type of the pipeline.
#pragma once

#include <array>
#include <cstdint>
#include <iomanip>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "dds/types.hpp"

namespace mri::tools {

class YamlOut {
 public:
  // Sequences longer than this print their first elements and their length.
  explicit YamlOut(std::size_t max_elements = 16) : max_elements_(max_elements) {}
  std::string str() const { return out_.str(); }

  template <class T>
  void field(const char* name, const T& value);

  void indent() { out_ << std::string(depth_ * 2, ' '); }
  std::ostringstream& stream() { return out_; }
  void push() { ++depth_; }
  void pop() { --depth_; }

 private:
  template <class T>
  void scalar(const T& value) {
    if constexpr (std::is_same_v<T, bool>) out_ << (value ? "true" : "false");
    else if constexpr (std::is_same_v<T, std::string>) out_ << "'" << value << "'";
    else if constexpr (std::is_same_v<T, char> || std::is_same_v<T, signed char> || std::is_same_v<T, unsigned char> ||
                       std::is_same_v<T, std::int8_t> || std::is_same_v<T, std::uint8_t>)
      out_ << static_cast<int>(value);
    else if constexpr (std::is_floating_point_v<T>) out_ << std::setprecision(9) << value;
    else out_ << value;
  }
  template <class Seq>
  void sequence(const char* name, const Seq& seq);

  std::ostringstream out_;
  int depth_ = 0;
  std::size_t max_elements_;
};

template <class T>
struct is_sequence : std::false_type {};
template <class E, class A>
struct is_sequence<std::vector<E, A>> : std::true_type {};
template <class E, std::size_t N>
struct is_sequence<std::array<E, N>> : std::true_type {};

template <class T>
struct is_scalar_field
    : std::integral_constant<bool, std::is_arithmetic_v<T> || std::is_same_v<T, std::string>> {};

// print(YamlOut&, const Msg&) for every message; defined below.
#define MRI_FE_1(M, a) M(a)
#define MRI_FE_2(M, a, ...) M(a) MRI_FE_1(M, __VA_ARGS__)
#define MRI_FE_3(M, a, ...) M(a) MRI_FE_2(M, __VA_ARGS__)
#define MRI_FE_4(M, a, ...) M(a) MRI_FE_3(M, __VA_ARGS__)
#define MRI_FE_5(M, a, ...) M(a) MRI_FE_4(M, __VA_ARGS__)
#define MRI_FE_6(M, a, ...) M(a) MRI_FE_5(M, __VA_ARGS__)
#define MRI_FE_7(M, a, ...) M(a) MRI_FE_6(M, __VA_ARGS__)
#define MRI_FE_8(M, a, ...) M(a) MRI_FE_7(M, __VA_ARGS__)
#define MRI_FE_9(M, a, ...) M(a) MRI_FE_8(M, __VA_ARGS__)
#define MRI_FE_10(M, a, ...) M(a) MRI_FE_9(M, __VA_ARGS__)
#define MRI_FE_11(M, a, ...) M(a) MRI_FE_10(M, __VA_ARGS__)
#define MRI_FE_12(M, a, ...) M(a) MRI_FE_11(M, __VA_ARGS__)
#define MRI_FE_13(M, a, ...) M(a) MRI_FE_12(M, __VA_ARGS__)
#define MRI_FE_PICK(_1, _2, _3, _4, _5, _6, _7, _8, _9, _10, _11, _12, _13, NAME, ...) NAME
#define MRI_FOR_EACH(M, ...)                                                                                   \
  MRI_FE_PICK(__VA_ARGS__, MRI_FE_13, MRI_FE_12, MRI_FE_11, MRI_FE_10, MRI_FE_9, MRI_FE_8, MRI_FE_7, MRI_FE_6, \
              MRI_FE_5, MRI_FE_4, MRI_FE_3, MRI_FE_2, MRI_FE_1)                                              \
  (M, __VA_ARGS__)
#define MRI_PRINT_FIELD(f) o.field(#f, m.f());
#define MRI_PRINTER(Type, ...) \
  inline void print(YamlOut& o, const Type& m) { MRI_FOR_EACH(MRI_PRINT_FIELD, __VA_ARGS__) }

MRI_PRINTER(builtin_interfaces::msg::Time, sec, nanosec)
MRI_PRINTER(std_msgs::msg::Header, stamp, frame_id)
MRI_PRINTER(geometry_msgs::msg::Point, x, y, z)
MRI_PRINTER(geometry_msgs::msg::Vector3, x, y, z)
MRI_PRINTER(geometry_msgs::msg::Quaternion, x, y, z, w)
MRI_PRINTER(geometry_msgs::msg::Pose, position, orientation)
MRI_PRINTER(geometry_msgs::msg::PoseStamped, header, pose)
MRI_PRINTER(geometry_msgs::msg::PoseWithCovariance, pose, covariance)
MRI_PRINTER(geometry_msgs::msg::Twist, linear, angular)
MRI_PRINTER(geometry_msgs::msg::TwistWithCovariance, twist, covariance)
MRI_PRINTER(sensor_msgs::msg::PointField, name, offset, datatype, count)
MRI_PRINTER(sensor_msgs::msg::PointCloud2, header, height, width, fields, is_bigendian, point_step, row_step, data,
            is_dense)
MRI_PRINTER(nav_msgs::msg::Odometry, header, child_frame_id, pose, twist)
MRI_PRINTER(nav_msgs::msg::Path, header, poses)
MRI_PRINTER(octomap_msgs::msg::Octomap, header, binary, id, resolution, data)
MRI_PRINTER(mri_msgs::msg::Counter, name, value)
MRI_PRINTER(mri_msgs::msg::ServiceStatus, service, header, state, message, pid, uptime_s, counters)
MRI_PRINTER(mri_msgs::msg::SensorCloud, header, source, sensor_pose, cloud)
MRI_PRINTER(mri_msgs::msg::LocalMap, header, center, radius_m, resolution_m, revision, occupied_xyz, sources)
MRI_PRINTER(mri_msgs::msg::Mesh, header, revision, vertices, normals, colors, triangles)
MRI_PRINTER(mri_msgs::msg::VirtualForce, header, force, marker_position, marker_velocity, active, user_id)
MRI_PRINTER(mri_msgs::msg::Goal, header, goal_id, action, position)
MRI_PRINTER(mri_msgs::msg::MapCommand, header, command, command_id)
MRI_PRINTER(mri_msgs::msg::InteractionMode, header, mode, damping_function)
MRI_PRINTER(mri_msgs::msg::PlannerStatus, header, goal_id, state, reason, detail, goal, planning_time_s)
MRI_PRINTER(mri_msgs::msg::Setpoint, header, position, velocity, acceleration, yaw_rad, yaw_rate_rad_s)
MRI_PRINTER(mri_msgs::msg::AdmittanceState, header, reference_position, commanded_position, commanded_velocity,
            user_force, repulsive_force, virtual_force, damping, theta_rad, mode, segment_index, hold_reason)

template <class T>
void YamlOut::field(const char* name, const T& value) {
  if constexpr (is_scalar_field<T>::value) {
    indent();
    out_ << name << ": ";
    scalar(value);
    out_ << "\n";
  } else if constexpr (is_sequence<T>::value) {
    sequence(name, value);
  } else {
    indent();
    out_ << name << ":\n";
    push();
    print(*this, value);
    pop();
  }
}

template <class Seq>
void YamlOut::sequence(const char* name, const Seq& seq) {
  using E = typename Seq::value_type;
  indent();
  out_ << name << ":";
  if (seq.empty()) {
    out_ << " []\n";
    return;
  }
  if constexpr (is_scalar_field<E>::value) {
    out_ << " [";
    const std::size_t n = std::min(seq.size(), max_elements_);
    for (std::size_t i = 0; i < n; ++i) {
      if (i) out_ << ", ";
      scalar(seq[i]);
    }
    if (seq.size() > n) out_ << ", ...";
    out_ << "]";
    if (seq.size() > n) out_ << "  # " << seq.size() << " elements";
    out_ << "\n";
  } else {
    out_ << "\n";
    const std::size_t n = std::min(seq.size(), max_elements_);
    for (std::size_t i = 0; i < n; ++i) {
      indent();
      out_ << "-\n";
      push();
      print(*this, seq[i]);
      pop();
    }
    if (seq.size() > n) {
      indent();
      out_ << "# ... " << seq.size() << " elements\n";
    }
  }
}

template <class Msg>
std::string to_yaml(const Msg& msg, std::size_t max_elements = 16) {
  YamlOut out(max_elements);
  print(out, msg);
  return out.str();
}

}  // namespace mri::tools
