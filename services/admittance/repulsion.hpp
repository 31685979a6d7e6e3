// The obstacle force field: each occupied voxel within the horizon h pushes the drone away.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace mri::admittance {

struct RepulsionParams {
  double surface_force_n = 8.0;  // F_s: magnitude at contact (d = 0)
  double decay_per_m = 1.0;      // lambda
  double horizon_m = 1.5;        // h: no force at or beyond
};

// |F_ri| = (F_s / k) e^(-lambda d) (1 - e^(h - d)), k = 1 - e^h; 0 for d >= h, F_s at d = 0.
double voxel_force_magnitude(double distance_m, const RepulsionParams& p);

struct RepulsionResult {
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();  // in W
  double nearest_m = -1;                               // distance to the nearest voxel in the horizon, -1 if none
  int voxels_in_horizon = 0;
};

// The field for one set of parameters. Per-voxel magnitudes for the direction come from a table
// sampled every horizon/4096 (linear interpolation, relative error below 1e-6); the returned magnitude
// is the exact law at the nearest voxel's distance.
class RepulsionField {
 public:
  explicit RepulsionField(const RepulsionParams& params);
  // Direction: unit(sum of per-voxel forces, each pointing from the voxel to the drone); magnitude: the
  // single-voxel law at the nearest voxel's distance. A sum that cancels gives zero, never NaN.
  // voxels: x0, y0, z0, x1, ... in W.
  RepulsionResult compute(const Eigen::Vector3d& drone, const std::vector<float>& voxels_xyz) const;
  const RepulsionParams& params() const { return params_; }

 private:
  RepulsionParams params_;
  std::vector<double> table_;  // magnitude at i * step
  double step_;
};

// RepulsionField(p).compute(drone, voxels).
RepulsionResult repulsive_force(const Eigen::Vector3d& drone, const std::vector<float>& voxels_xyz,
                                const RepulsionParams& p);

}  // namespace mri::admittance
