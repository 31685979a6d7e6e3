// Headset frames into the pipeline's: Unity's left-handed, y-up axes into right-handed, z-up SR, and
// SR into W with the calibration T_SR^W. Nothing past the gateway sees Unity axes.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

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

}  // namespace mri::gateway
