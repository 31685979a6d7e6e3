// The simulated headset as a sensor: where the person's head is at a time (it turns slowly left and
// right, looking down a little), and what its spatial mapping reports, surface points of the world
// ray-cast from the head and given in SR, the headset's own frame. No sockets and no DDS: the
// scripted person sends what this returns.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "config/config.hpp"
#include "world.hpp"

namespace mri::sim {

// The scenario's `person` section on the headset: the head, SR in W, the spatial mapping.
struct HeadsetParams {
  Eigen::Vector3d position_m{0, 0, 1.6};  // head, W
  double yaw_rad = 0;                     // facing
  double pitch_rad = 0.35;                // looking down
  double look_around_rad = 0.8;           // the head turns +- this
  double sweep_period_s = 8;
  Eigen::Isometry3d sr_to_world = Eigen::Isometry3d::Identity();
  double spatial_rate_hz = 2;
  DepthCameraParams spatial{128, 72, 1.6, 0.1, 5.0, 0.002, 0.0};
};

// Reads person.headset, person.sr_to_world and person.spatial_mapping; every value range-checked.
void load_headset(config::Node person, HeadsetParams& out);

class HeadsetSensor {
 public:
  explicit HeadsetSensor(HeadsetParams params) : params_(std::move(params)), world_to_sr_(params_.sr_to_world.inverse()) {}
  // A pose in W as the headset gives it: in SR.
  Eigen::Isometry3d to_sr(const Eigen::Isometry3d& pose_w) const { return world_to_sr_ * pose_w; }
  // The head in W at t_s: yaw(t) = yaw + look_around sin(2 pi t / sweep_period), then pitched down.
  Eigen::Isometry3d head_pose(double t_s) const;
  // One spatial-mapping frame at t_s: the surface points the head sees, in SR, as x, y, z float32
  // (12 bytes a point, little-endian, as the gateway's headset/spatial_points takes them). frame
  // seeds the noise and dropouts, so a frame is repeatable.
  std::vector<std::uint8_t> spatial_points_sr(const World& world, double t_s, unsigned frame) const;
  const HeadsetParams& params() const { return params_; }

 private:
  HeadsetParams params_;
  Eigen::Isometry3d world_to_sr_;
};

}  // namespace mri::sim
