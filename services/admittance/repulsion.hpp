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

// The field for one set of parameters. Per-voxel magnitudes come from a table sampled every
// horizon/4096 (linear interpolation, relative error below 1e-6); f(d_min) is the exact law.
//
// The rule: with S = sum_i F_ri (each pointing from voxel i to the drone) and f = f(d_min), the law at
// the nearest voxel,
//     F_rep = f * S / max(|S|, f).
// - one voxel: S = f along its direction, so F_rep is the paper's law;
// - a flat wall: |S| >= f (the nearest voxel alone gives f, the others add along the normal), so
//   F_rep = f along the normal;
// - symmetric voxels: S = 0, so F_rep = 0; a sum that nearly cancels gives a force as small as S;
// - |F_rep| <= f <= F_s always, never NaN, and F_rep is continuous in the voxel positions (S and
//   d_min are, and x / max(|x|, f) is continuous for f > 0; at f = 0, i.e. no voxel within h, F_rep = 0
//   with |F_rep| <= |S| -> 0).
class RepulsionField {
 public:
  explicit RepulsionField(const RepulsionParams& params);
  // F_rep by the rule above. voxels: x0, y0, z0, x1, ... in W.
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
