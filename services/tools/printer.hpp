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
#define MRI_FE_14(M, a, ...) M(a) MRI_FE_13(M, __VA_ARGS__)
#define MRI_FE_15(M, a, ...) M(a) MRI_FE_14(M, __VA_ARGS__)
#define MRI_FE_16(M, a, ...) M(a) MRI_FE_15(M, __VA_ARGS__)
#define MRI_FE_17(M, a, ...) M(a) MRI_FE_16(M, __VA_ARGS__)
#define MRI_FE_18(M, a, ...) M(a) MRI_FE_17(M, __VA_ARGS__)
#define MRI_FE_19(M, a, ...) M(a) MRI_FE_18(M, __VA_ARGS__)
#define MRI_FE_20(M, a, ...) M(a) MRI_FE_19(M, __VA_ARGS__)
#define MRI_FE_21(M, a, ...) M(a) MRI_FE_20(M, __VA_ARGS__)
#define MRI_FE_22(M, a, ...) M(a) MRI_FE_21(M, __VA_ARGS__)
#define MRI_FE_23(M, a, ...) M(a) MRI_FE_22(M, __VA_ARGS__)
#define MRI_FE_24(M, a, ...) M(a) MRI_FE_23(M, __VA_ARGS__)
#define MRI_FE_25(M, a, ...) M(a) MRI_FE_24(M, __VA_ARGS__)
#define MRI_FE_26(M, a, ...) M(a) MRI_FE_25(M, __VA_ARGS__)
#define MRI_FE_27(M, a, ...) M(a) MRI_FE_26(M, __VA_ARGS__)
#define MRI_FE_28(M, a, ...) M(a) MRI_FE_27(M, __VA_ARGS__)
#define MRI_FE_29(M, a, ...) M(a) MRI_FE_28(M, __VA_ARGS__)
#define MRI_FE_30(M, a, ...) M(a) MRI_FE_29(M, __VA_ARGS__)
#define MRI_FE_31(M, a, ...) M(a) MRI_FE_30(M, __VA_ARGS__)
#define MRI_FE_32(M, a, ...) M(a) MRI_FE_31(M, __VA_ARGS__)
#define MRI_FE_33(M, a, ...) M(a) MRI_FE_32(M, __VA_ARGS__)
#define MRI_FE_34(M, a, ...) M(a) MRI_FE_33(M, __VA_ARGS__)
#define MRI_FE_35(M, a, ...) M(a) MRI_FE_34(M, __VA_ARGS__)
#define MRI_FE_36(M, a, ...) M(a) MRI_FE_35(M, __VA_ARGS__)
#define MRI_FE_37(M, a, ...) M(a) MRI_FE_36(M, __VA_ARGS__)
#define MRI_FE_38(M, a, ...) M(a) MRI_FE_37(M, __VA_ARGS__)
#define MRI_FE_39(M, a, ...) M(a) MRI_FE_38(M, __VA_ARGS__)
#define MRI_FE_40(M, a, ...) M(a) MRI_FE_39(M, __VA_ARGS__)
#define MRI_FE_PICK(_1, _2, _3, _4, _5, _6, _7, _8, _9, _10, _11, _12, _13, _14, _15, _16, _17, _18, _19, _20, _21, _22, _23, _24, _25, _26, _27, _28, _29, _30, _31, _32, _33, _34, _35, _36, _37, _38, _39, _40, NAME, ...) NAME
#define MRI_FOR_EACH(M, ...)                                                                                   \
  MRI_FE_PICK(__VA_ARGS__, MRI_FE_40, MRI_FE_39, MRI_FE_38, MRI_FE_37, MRI_FE_36, MRI_FE_35, MRI_FE_34, MRI_FE_33, MRI_FE_32, MRI_FE_31, MRI_FE_30, MRI_FE_29, MRI_FE_28, MRI_FE_27, MRI_FE_26, MRI_FE_25, MRI_FE_24, MRI_FE_23, MRI_FE_22, MRI_FE_21, MRI_FE_20, MRI_FE_19, MRI_FE_18, MRI_FE_17, MRI_FE_16, MRI_FE_15, MRI_FE_14, MRI_FE_13, MRI_FE_12, MRI_FE_11, MRI_FE_10, MRI_FE_9, MRI_FE_8, MRI_FE_7, MRI_FE_6, MRI_FE_5, MRI_FE_4, MRI_FE_3, MRI_FE_2, MRI_FE_1)                                              \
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
MRI_PRINTER(builtin_interfaces::msg::Duration, sec, nanosec)
MRI_PRINTER(std_msgs::msg::ColorRGBA, r, g, b, a)
MRI_PRINTER(sensor_msgs::msg::CompressedImage, header, format, data)
MRI_PRINTER(visualization_msgs::msg::UVCoordinate, u, v)
MRI_PRINTER(visualization_msgs::msg::MeshFile, filename, data)
MRI_PRINTER(visualization_msgs::msg::Marker, header, ns, id, type, action, pose, scale, color, lifetime, frame_locked, points, colors,
            texture_resource, texture, uv_coordinates, text, mesh_resource, mesh_file, mesh_use_embedded_materials)
MRI_PRINTER(mri_msgs::msg::Counter, name, value)
MRI_PRINTER(mri_msgs::msg::ServiceStatus, service, header, state, message, pid, uptime_s, counters)
MRI_PRINTER(mri_msgs::msg::SensorCloud, header, source, sensor_pose, cloud)
MRI_PRINTER(mri_msgs::msg::LocalMap, header, center, radius_m, resolution_m, revision, occupied_xyz, sources, unknown_cell_m, unknown_xyz)
MRI_PRINTER(mri_msgs::msg::Mesh, header, revision, vertices, normals, colors, triangles)
MRI_PRINTER(mri_msgs::msg::VirtualForce, header, force, marker_position, marker_velocity, active, user_id, input_stamp)
MRI_PRINTER(mri_msgs::msg::Goal, header, goal_id, action, position)
MRI_PRINTER(mri_msgs::msg::MapCommand, header, command, command_id)
MRI_PRINTER(mri_msgs::msg::SimEvent, header, kind, text)
MRI_PRINTER(mri_msgs::msg::InteractionMode, header, mode, damping_function)
MRI_PRINTER(mri_msgs::msg::PlannerStatus, header, goal_id, state, reason, detail, goal, planning_time_s)
MRI_PRINTER(mri_msgs::msg::Setpoint, header, position, velocity, acceleration, yaw_rad, yaw_rate_rad_s)
MRI_PRINTER(px4_msgs::msg::TrajectorySetpoint, timestamp, position, velocity, acceleration, jerk, yaw, yawspeed)
MRI_PRINTER(px4_msgs::msg::OffboardControlMode, timestamp, position, velocity, acceleration, attitude, body_rate,
            thrust_and_torque, direct_actuator)
MRI_PRINTER(px4_msgs::msg::VehicleOdometry, timestamp, timestamp_sample, pose_frame, position, q, velocity_frame, velocity,
            angular_velocity, position_variance, orientation_variance, velocity_variance, reset_counter, quality)
MRI_PRINTER(px4_msgs::msg::VehicleCommand, timestamp, param1, param2, param3, param4, param5, param6, param7, command,
            target_system, target_component, source_system, source_component, confirmation, from_external)
MRI_PRINTER(px4_msgs::msg::VehicleStatus, timestamp, armed_time, takeoff_time, arming_state, latest_arming_reason,
            latest_disarming_reason, nav_state_timestamp, nav_state_user_intention, nav_state, executor_in_charge,
            valid_nav_states_mask, can_set_nav_states_mask, failure_detector_status, hil_state, vehicle_type, failsafe,
            failsafe_and_user_took_over, failsafe_defer_state, gcs_connection_lost, gcs_connection_lost_counter,
            high_latency_data_link_lost, is_vtol, is_vtol_tailsitter, in_transition_mode, in_transition_to_fw,
            system_type, system_id, component_id, safety_button_available, safety_off, power_input_valid, usb_connected,
            open_drone_id_system_present, open_drone_id_system_healthy, parachute_system_present,
            parachute_system_healthy, rc_calibration_in_progress, calibration_enabled, pre_flight_checks_pass)
MRI_PRINTER(mri_msgs::msg::AdmittanceState, header, reference_position, commanded_position, commanded_velocity,
            user_force, repulsive_force, virtual_force, damping, theta_rad, mode, segment_index, hold_reason,
            safety, vehicle_clearance_m, force_stamp)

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
