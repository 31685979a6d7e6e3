# The mapping service (services/mapping). Every key is optional; shown are the defaults.
dds:
  domain_id: 0
  namespace: /mri
log:
  level: info
mapping:
  resolution_m: 0.05              # octree leaf
  clamp_min: 0.12                 # occupancy clamping (probabilities)
  clamp_max: 0.97
  occupancy_threshold: 0.5
  robot:                          # robot/points: the drone's stereo camera
    prob_hit: 0.7
    prob_miss: 0.4
    clear_free_space: true        # ray-cast from the sensor origin
    clear_core_m: 0.02            # a ray clears a voxel no sensor has hit only when it passes this near its centre (>= half the voxel diagonal: every voxel it crosses)
    min_range_m: 0.3
    max_range_m: 4.0              # beyond: free space up to here, no endpoint
    downsample_m: 0.05            # PCL voxel grid leaf (0: off); defaults to resolution_m
    clear_downsample_m: 0.05      # free-space rays end at one endpoint per leaf of this size; defaults to resolution_m (a ray per endpoint)
    far_downsample_m: 0.1         # rays past max_range_m (free space only): one per leaf of this size; defaults to 2 x resolution_m
    remove_outliers: false        # PCL statistical outlier removal
    outlier_neighbours: 8
    outlier_stddev: 2.0
  device:                         # headset/points: the headset's spatial mapping
    prob_hit: 0.7
    prob_miss: 0.4
    clear_free_space: true
    clear_core_m: 0.02
    min_range_m: 0.1
    max_range_m: 5.0
    downsample_m: 0.05
    clear_downsample_m: 0.05
    far_downsample_m: 0.1
    remove_outliers: false
  local_radius_m: 3.5             # map/local around the drone: at least planning.horizon_m + clearance + motion (mri config check)
  local_rate_hz: 10.0             # map/local at most this often, as soon as a cloud went in or the drone moved local_move_m
  local_move_m: 0.1
  local_keepalive_s: 1.0          # and at least this often
  unknown_cell_m: 0.1             # map/local also carries the border of unobserved space, in cells of this edge
  max_unknown_cells: 30000        # at most this many border cells, the nearest to the drone
  takeoff_clear_radius_m: 1.0     # the sphere around the first odometry pose (and the pose at a clear): taken as observed free
  takeoff_ground_z_m: 0.0         # except the ground's voxel layer and below (W's origin is at take-off)
  voxels_rate_hz: 1.0             # map/voxels, map/octomap, map/mesh (only when changed)
  map_path: ""                    # where the map is saved and reloaded; empty: no persistence
  save_period_s: 10.0
  load_on_start: true
  pose_tolerance: 0.01            # | |q| - 1 | above this rejects a cloud
  mesh:
    enabled: true
    marker_max_triangles: 50000   # map/mesh_marker (RViz2, Foxglove): the triangles within local_radius_m of the drone, at most this many
    voxel_m: 0.05                 # TSDF voxel; defaults to resolution_m
    truncation_m: 0.15
