#include "headset_messages.hpp"

#include <cmath>
#include <cstring>

namespace mri::gateway {

namespace {
bool xyz(const Json& j, Eigen::Vector3d& out, std::string& error) {
  double x, y, z;
  if (!get_number(j, "x", x, error) || !get_number(j, "y", y, error) || !get_number(j, "z", z, error)) return false;
  out = Eigen::Vector3d(x, y, z);
  return true;
}
// A whole number in [lo, hi]: JSON integers, or floats that are whole.
bool whole(const Json& msg, const char* key, double lo, double hi, std::uint64_t& out, std::string& error) {
  double v;
  if (!get_number(msg, key, v, error)) return false;
  if (v != std::floor(v) || v < lo || v > hi) {
    error = std::string("'") + key + "' must be a whole number in [" + std::to_string(static_cast<long long>(lo)) + ", " +
            std::to_string(static_cast<long long>(hi)) + "]";
    return false;
  }
  out = static_cast<std::uint64_t>(v);
  return true;
}
}  // namespace

namespace {
void complete(Json& msg, const Json& defaults, const std::string& prefix, bool report, std::vector<std::string>& filled) {
  for (auto it = defaults.begin(); it != defaults.end(); ++it) {
    const std::string path = prefix.empty() ? it.key() : prefix + "." + it.key();
    const bool in_header = report && prefix.empty() && it.key() == "header";
    auto have = msg.find(it.key());
    if (have == msg.end()) {
      msg[it.key()] = it.value();
      if (report && !in_header) filled.push_back(path);
    } else if (it.value().is_object() && have->is_object()) {
      complete(*have, it.value(), path, report && !in_header, filled);
    }
  }
}
}  // namespace

void complete_message(Json& msg, const Json& defaults, std::vector<std::string>& filled) {
  if (!msg.is_object() || !defaults.is_object()) return;
  complete(msg, defaults, "", true, filled);
}

Json default_message(const std::string& type) {
  // No stamp: an absent one means unstamped, and a ROS 1 {secs, nsecs} must not gain ROS 2 keys.
  const Json header{{"frame_id", ""}};
  if (type == "geometry_msgs/msg/PoseStamped")
    return {{"header", header},
            {"pose", {{"position", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}}}, {"orientation", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 1.0}}}}}};
  if (type == "std_msgs/msg/Bool") return {{"data", false}};
  if (type == "mri_msgs/msg/InteractionMode") return {{"header", header}, {"mode", 0}};  // no damping_function: as configured
  if (type == "sensor_msgs/msg/PointCloud2")
    return {{"header", header}, {"height", 0}, {"width", 0}, {"fields", Json::array()}, {"is_bigendian", false},
            {"point_step", 0}, {"row_step", 0}, {"data", ""}, {"is_dense", false}};
  return Json::object();  // std_msgs/msg/Empty and anything without fields
}

std::string frame_id(const Json& m) {
  if (!m.is_object() || !m.contains("header") || !m["header"].is_object()) return "";
  const Json& h = m["header"];
  return h.contains("frame_id") && h["frame_id"].is_string() ? h["frame_id"].get<std::string>() : "";
}

bool decode_stamp(const Json& m, std::int64_t& stamp_ns, std::string& error) {
  stamp_ns = 0;
  if (!m.is_object() || !m.contains("header") || !m["header"].is_object() || !m["header"].contains("stamp")) return true;
  const Json& st = m["header"]["stamp"];
  if (!st.is_object()) {
    error = "'header.stamp' must be an object {sec, nanosec}";
    return false;
  }
  const bool ros2 = st.contains("sec") || st.contains("nanosec");
  const char* sec_key = ros2 ? "sec" : "secs";
  const char* nsec_key = ros2 ? "nanosec" : "nsecs";
  auto integer = [&](const char* key, std::int64_t limit, std::int64_t& out) {
    if (!st.contains(key)) {
      out = 0;
      return true;
    }
    const Json& v = st[key];
    if (!v.is_number_integer() || v.get<std::int64_t>() < 0 || v.get<std::int64_t>() >= limit) {
      error = std::string("'header.stamp.") + key + "' must be an integer in [0, " + std::to_string(limit) + ")";
      return false;
    }
    out = v.get<std::int64_t>();
    return true;
  };
  std::int64_t sec = 0, nsec = 0;
  if (!integer(sec_key, std::int64_t{1} << 33, sec) || !integer(nsec_key, 1000000000, nsec)) return false;
  stamp_ns = sec * 1000000000 + nsec;
  return true;
}

bool decode_position(const Json& m, Eigen::Vector3d& out, std::string& error) {
  if (!m.is_object() || !m.contains("pose") || !m["pose"].is_object() || !m["pose"].contains("position")) {
    error = "'pose.position' is required";
    return false;
  }
  return xyz(m["pose"]["position"], out, error);
}

bool decode_orientation(const Json& m, Eigen::Quaterniond& out, bool& present, std::string& error) {
  out = Eigen::Quaterniond::Identity();
  present = m.is_object() && m.contains("pose") && m["pose"].is_object() && m["pose"].contains("orientation");
  if (!present) return true;
  const Json& o = m["pose"]["orientation"];
  double x, y, z, w;
  if (!get_number(o, "x", x, error) || !get_number(o, "y", y, error) || !get_number(o, "z", z, error) || !get_number(o, "w", w, error))
    return false;
  Eigen::Quaterniond q(w, x, y, z);
  if (!(std::abs(q.norm() - 1.0) <= 1e-2)) {
    error = "the orientation is not a unit quaternion";
    return false;
  }
  out = q.normalized();
  return true;
}

bool decode_mode(const Json& m, std::uint8_t& mode, std::uint8_t& damping_function, std::string& error) {
  double md, fn = kDampingAsConfigured;  // no damping_function: the admittance keeps its configured one
  if (!get_number(m, "mode", md, error) || (m.contains("damping_function") && !get_number(m, "damping_function", fn, error)))
    return false;
  if ((md != 0 && md != 1) || (fn != 0 && fn != 1 && fn != 2 && fn != kDampingAsConfigured)) {
    error = "mode must be 0 (FPVI) or 1 (APVI), damping_function 0, 1, 2 or 255 (as configured), or left out";
    return false;
  }
  mode = static_cast<std::uint8_t>(md);
  damping_function = static_cast<std::uint8_t>(fn);
  return true;
}

bool decode_points(const Json& m, std::size_t max_points, std::vector<Eigen::Vector3f>& out, std::string& error) {
  out.clear();
  if (!m.is_object()) {
    error = "the message must be an object";
    return false;
  }
  std::uint64_t width, height, step;
  if (!whole(m, "width", 0, 1e9, width, error) || !whole(m, "height", 0, 1e9, height, error) ||
      !whole(m, "point_step", 12, 4096, step, error))
    return false;
  if (height != 0 && width > max_points / height) {
    error = "more than " + std::to_string(max_points) + " points";
    return false;
  }
  const std::size_t n = static_cast<std::size_t>(width * height);
  if (!m.contains("data") || !m["data"].is_string()) {
    error = "'data' must be a base64 string";
    return false;
  }
  std::vector<std::uint8_t> bytes;
  if (!base64_decode(m["data"].get<std::string>(), bytes)) {
    error = "'data' is not valid base64";
    return false;
  }
  if (bytes.size() != n * step) {
    error = "data size " + std::to_string(bytes.size()) + " does not match width * height * point_step = " + std::to_string(n * step) +
            " (x, y, z float32 first)";
    return false;
  }
  out.resize(n);
  for (std::size_t i = 0; i < n; ++i) std::memcpy(out[i].data(), &bytes[i * step], 12);
  return true;
}

}  // namespace mri::gateway
