// Config of the mapping service.
#pragma once

#include <string>

#include "config/config.hpp"
#include "fused_map.hpp"
#include "preprocess.hpp"
#include "tsdf.hpp"

namespace mri::mapping {

struct MappingConfig {
  MapParams map;
  PreprocessParams robot_cloud;   // per source: ranges, downsampling, outliers
  PreprocessParams device_cloud = [] {
    PreprocessParams p;  // a headset maps its surroundings from close up and a little further out
    p.min_range_m = 0.1;
    p.max_range_m = 5.0;
    return p;
  }();
  TsdfParams mesh;
  bool mesh_enabled = true;
  // map/mesh_marker, the mesh as a visualization_msgs/Marker for RViz2 and Foxglove: the triangles
  // within local_radius_m of the drone, at most this many (40 bytes a corner: 50 000 are 6 MB).
  std::size_t mesh_marker_max_triangles = 50000;
  double local_radius_m = 3.5;     // map/local around the drone (>= planning horizon 3 + clearance 0.25 + 1.5 m/s / 10 Hz)
  double local_rate_hz = 10.0;     // map/local at most this often: when a cloud went in or the drone moved local_move_m
  double local_move_m = 0.1;
  double local_keepalive_s = 1.0;  // and at least this often
  unsigned max_unknown_cells = 30000;    // map/local: at most this many border cells (map.unknown_cell_m), the nearest
  double takeoff_clear_radius_m = 1.0;   // the take-off volume, taken as observed free (0: none)
  double takeoff_ground_z_m = 0.0;       // the ground under it (W's origin is at take-off): never assumed free
  double voxels_rate_hz = 1.0;     // map/voxels, map/octomap, map/mesh when changed
  std::string map_path;            // empty: no persistence
  double save_period_s = 10.0;
  bool load_on_start = true;
  double pose_tolerance = 1e-2;    // | |q| - 1 | above this rejects a cloud

  void load(config::Node node);
};

}  // namespace mri::mapping
