#include "repulsion.hpp"

#include <cmath>

namespace mri::admittance {

double voxel_force_magnitude(double d, const RepulsionParams& p) {
  if (!(d < p.horizon_m)) return 0.0;
  d = std::max(d, 0.0);
  const double k = 1.0 - std::exp(p.horizon_m);
  return (p.surface_force_n / k) * std::exp(-p.decay_per_m * d) * (1.0 - std::exp(p.horizon_m - d));
}

RepulsionResult repulsive_force(const Eigen::Vector3d& drone, const std::vector<float>& xyz, const RepulsionParams& p) {
  RepulsionResult r;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  const double h2 = p.horizon_m * p.horizon_m;
  double nearest2 = h2;
  const std::size_t n = xyz.size() / 3;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d delta(drone.x() - xyz[3 * i], drone.y() - xyz[3 * i + 1], drone.z() - xyz[3 * i + 2]);
    const double d2 = delta.squaredNorm();
    if (!(d2 < h2)) continue;
    ++r.voxels_in_horizon;
    const double d = std::sqrt(d2);
    nearest2 = std::min(nearest2, d2);
    if (d > 1e-9) sum += delta * (voxel_force_magnitude(d, p) / d);
  }
  if (r.voxels_in_horizon == 0) return r;
  r.nearest_m = std::sqrt(nearest2);
  const double norm = sum.norm();
  if (norm > 1e-9) r.force_n = sum / norm * voxel_force_magnitude(r.nearest_m, p);
  return r;
}

}  // namespace mri::admittance
