// A cloud in its sensor frame becomes clean points in W: range limits, downsampling, outliers.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace mri::mapping {

struct PreprocessParams {
  double min_range_m = 0.3;
  double max_range_m = 4.0;
  double voxel_m = 0.05;          // PCL voxel-grid leaf; 0 disables downsampling
  double clear_voxel_m = 0.05;    // > voxel_m: free-space rays go to one endpoint per leaf of this size
  double far_voxel_m = 0.1;       // rays beyond max range (free space only) go to one end per leaf of this size
  bool remove_outliers = false;   // PCL statistical outlier removal
  int outlier_neighbours = 8;
  double outlier_stddev = 2.0;
};

struct Prepared {
  std::vector<Eigen::Vector3f> hits_w;       // endpoints within range, downsampled, in W
  std::vector<Eigen::Vector3f> clear_w;      // where free-space rays end; empty: at every hit
  std::vector<Eigen::Vector3f> max_range_w;  // points beyond max range, cut at max range: free space only
  std::size_t too_close = 0;
  std::size_t removed_outliers = 0;
};

// points: in the sensor frame. sensor_to_world: T_sensor^W at capture.
Prepared preprocess(const std::vector<Eigen::Vector3f>& points, const Eigen::Isometry3d& sensor_to_world,
                    const PreprocessParams& params);

}  // namespace mri::mapping
