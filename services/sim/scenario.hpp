// The world of a scenario file: boxes, walls with doors, cylinders, and where the drone starts.
//
//   world:
//     boxes:     [{center_m: [x, y, z], size_m: [sx, sy, sz], yaw_rad: 0, name: crate}]
//     walls:     [{from_m: [x, y], to_m: [x, y], thickness_m: 0.1, height_m: 2.5, doors: [[centre_m, width_m]]}]
//     cylinders: [{center_m: [x, y], radius_m: 0.2, height_m: 2.5}]
//   drone:
//     start_m: [x, y, z]
//     yaw_rad: 0
#pragma once

#include "config/config.hpp"
#include "world.hpp"

namespace mri::sim {

struct DroneStart {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0;
};

// Reads the `world` and `drone` sections; throws config::Error naming the bad key.
void load_world(config::Node world_node, World& world);
void load_drone(config::Node drone_node, DroneStart& start);

}  // namespace mri::sim
