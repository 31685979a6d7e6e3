#include "mapping_config.hpp"

#include <cmath>

namespace mri::mapping {

namespace {
void load_source(config::Node n, SourceParams& s, PreprocessParams& p, double resolution) {
  n.read("prob_hit", s.prob_hit, 0.5001, 0.9999);
  n.read("prob_miss", s.prob_miss, 0.0001, 0.4999);
  n.read("clear_free_space", s.clear_free_space);
  n.read("clear_core_m", s.clear_core_m, 0.001, 1.0);
  n.read("min_range_m", p.min_range_m, 0.0, 100.0);
  n.read("max_range_m", p.max_range_m, 0.01, 1000.0);
  config::require(p.max_range_m > p.min_range_m, n, "max_range_m", "must be above min_range_m");
  p.voxel_m = resolution;
  n.read("downsample_m", p.voxel_m, 0.0, 10.0);
  p.clear_voxel_m = resolution;  // a ray to every endpoint leaf: free space cleared as insertPointCloud clears it
  n.read("clear_downsample_m", p.clear_voxel_m, 0.0, 10.0);
  p.far_voxel_m = 2 * resolution;
  n.read("far_downsample_m", p.far_voxel_m, 0.0, 10.0);
  n.read("remove_outliers", p.remove_outliers);
  n.read("outlier_neighbours", p.outlier_neighbours, 1, 1000);
  n.read("outlier_stddev", p.outlier_stddev, 0.01, 100.0);
}
}  // namespace

void MappingConfig::load(config::Node n) {
  n.read("resolution_m", map.resolution_m, 0.005, 2.0);
  n.read("clamp_min", map.clamp_min, 0.001, 0.5);
  n.read("clamp_max", map.clamp_max, 0.5, 0.999);
  n.read("occupancy_threshold", map.occupancy_threshold, 0.01, 0.99);
  load_source(n.child("robot"), map.robot, robot_cloud, map.resolution_m);
  load_source(n.child("device"), map.device, device_cloud, map.resolution_m);
  n.read("local_radius_m", local_radius_m, 0.1, 100.0);
  n.read("local_rate_hz", local_rate_hz, 0.1, 100.0);
  n.read("local_move_m", local_move_m, 0.0, 10.0);
  n.read("local_keepalive_s", local_keepalive_s, 0.01, 60.0);
  n.read("unknown_cell_m", map.unknown_cell_m, 0.01, 2.0);
  {
    const double voxels = map.unknown_cell_m / map.resolution_m;
    config::require(voxels >= 1 - 1e-9 && std::abs(voxels - std::round(voxels)) < 1e-6, n, "unknown_cell_m",
                    "must be a whole number of resolution_m voxels");
  }
  n.read("max_unknown_cells", max_unknown_cells, 0u, 10000000u);
  n.read("takeoff_clear_radius_m", takeoff_clear_radius_m, 0.0, 20.0);
  n.read("takeoff_ground_z_m", takeoff_ground_z_m, -1e4, 1e4);
  n.read("voxels_rate_hz", voxels_rate_hz, 0.01, 10.0);
  n.read("map_path", map_path);
  n.read("save_period_s", save_period_s, 0.5, 86400.0);
  n.read("load_on_start", load_on_start);
  n.read("pose_tolerance", pose_tolerance, 1e-6, 0.5);
  config::Node m = n.child("mesh");
  m.read("enabled", mesh_enabled);
  unsigned max_triangles = static_cast<unsigned>(mesh_marker_max_triangles);
  m.read("marker_max_triangles", max_triangles, 0u, 10000000u);
  mesh_marker_max_triangles = max_triangles;
  mesh.voxel_m = map.resolution_m;
  m.read("voxel_m", mesh.voxel_m, 0.005, 1.0);
  m.read("truncation_m", mesh.truncation_m, 0.01, 5.0);
  config::require(mesh.truncation_m >= 2 * mesh.voxel_m, m, "truncation_m", "must be at least twice mesh.voxel_m");
}

}  // namespace mri::mapping
