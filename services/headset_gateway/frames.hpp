// Headset frames into the pipeline's: Unity's left-handed, y-up axes into right-handed, z-up SR, and
// SR into W with the calibration T_SR^W. Nothing past the gateway sees Unity axes.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace mri::gateway {

// Unity (x right, y up, z forward) to SR (x forward, y left, z up).
inline Eigen::Vector3d unity_to_sr(const Eigen::Vector3d& u) { return {u.z(), -u.x(), u.y()}; }
inline Eigen::Vector3d sr_to_unity(const Eigen::Vector3d& s) { return {-s.y(), s.z(), s.x()}; }

// A Unity rotation (left-handed quaternion x, y, z, w) as a right-handed SR rotation. Changing the
// handedness mirrors the rotation: the vector part maps like a position and flips sign.
inline Eigen::Quaterniond unity_to_sr(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d v = unity_to_sr(Eigen::Vector3d(q.x(), q.y(), q.z()));
  return Eigen::Quaterniond(q.w(), -v.x(), -v.y(), -v.z()).normalized();
}

// A headset position in its frame (header.frame_id: "unity" = Unity axes in SR, "sr" or "" = SR,
// "world" = W), placed in W.
struct Frames {
  Eigen::Isometry3d sr_to_world = Eigen::Isometry3d::Identity();
  bool to_world(const std::string& frame, const Eigen::Vector3d& p, Eigen::Vector3d& out) const {
    if (frame == "world") out = p;
    else if (frame == "unity") out = sr_to_world * unity_to_sr(p);
    else if (frame == "sr" || frame.empty()) out = sr_to_world * p;
    else return false;
    return true;
  }
};

// Spatial-mapping points given in SR (or in Unity axes of SR) as x0, y0, z0, ... in the frame of the
// sensor that saw them, sr_to_sensor = (T_sensor^W)^-1 T_SR^W.
inline std::vector<float> points_in_sensor(const std::vector<Eigen::Vector3f>& points, bool unity_axes, const Eigen::Isometry3d& sr_to_sensor) {
  std::vector<float> xyz;
  xyz.reserve(points.size() * 3);
  for (const Eigen::Vector3f& p : points) {
    Eigen::Vector3d v = p.cast<double>();
    if (unity_axes) v = unity_to_sr(v);
    v = sr_to_sensor * v;
    xyz.insert(xyz.end(), {float(v.x()), float(v.y()), float(v.z())});
  }
  return xyz;
}

}  // namespace mri::gateway
