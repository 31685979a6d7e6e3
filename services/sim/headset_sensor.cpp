#include "headset_sensor.hpp"

#include <cmath>
#include <cstring>

#include "config/vector3.hpp"

namespace mri::sim {

void load_headset(config::Node p, HeadsetParams& headset) {
  config::Node h = p.child("headset");
  config::read_vector(h, "position_m", headset.position_m);
  h.read("yaw_rad", headset.yaw_rad, -7.0, 7.0);
  h.read("pitch_rad", headset.pitch_rad, -1.5, 1.5);
  h.read("look_around_rad", headset.look_around_rad, 0.0, 3.2);
  h.read("sweep_period_s", headset.sweep_period_s, 0.5, 600.0);
  config::Node sr = p.child("sr_to_world");
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double yaw = 0;
  config::read_vector(sr, "translation_m", t);
  sr.read("yaw_rad", yaw, -7.0, 7.0);
  headset.sr_to_world = Eigen::Translation3d(t) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  config::Node sm = p.child("spatial_mapping");
  sm.read("rate_hz", headset.spatial_rate_hz, 0.0, 30.0);
  sm.read("width", headset.spatial.width, 1, 1024);
  sm.read("height", headset.spatial.height, 1, 1024);
  sm.read("horizontal_fov_rad", headset.spatial.horizontal_fov_rad, 0.1, 3.1);
  sm.read("min_range_m", headset.spatial.min_range_m, 0.0, 10.0);
  sm.read("max_range_m", headset.spatial.max_range_m, 0.1, 20.0);
  sm.read("noise_at_1m_m", headset.spatial.noise_at_1m_m, 0.0, 0.5);
  sm.read("dropout", headset.spatial.dropout, 0.0, 1.0);
}

Eigen::Isometry3d HeadsetSensor::head_pose(double t) const {
  const HeadsetParams& h = params_;
  const double yaw = h.yaw_rad + h.look_around_rad * std::sin(2 * M_PI * t / h.sweep_period_s);
  return Eigen::Translation3d(h.position_m) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(h.pitch_rad, Eigen::Vector3d::UnitY());
}

std::vector<std::uint8_t> HeadsetSensor::spatial_points_sr(const World& world, double t, unsigned frame) const {
  const Eigen::Isometry3d head = head_pose(t);
  const auto pts = render_depth(world, head, params_.spatial, frame);
  std::vector<std::uint8_t> bytes(pts.size() * 12);
  const Eigen::Isometry3d head_to_sr = to_sr(head);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3f p = (head_to_sr * pts[i].cast<double>()).cast<float>();
    std::memcpy(&bytes[i * 12], p.data(), 12);
  }
  return bytes;
}

}  // namespace mri::sim
