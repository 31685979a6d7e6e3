#include "repulsion.hpp"

#include <algorithm>
#include <cmath>

namespace mri::admittance {

double voxel_force_magnitude(double d, const RepulsionParams& p) {
  if (!(d < p.horizon_m)) return 0.0;
  d = std::max(d, 0.0);
  const double k = 1.0 - std::exp(p.horizon_m);
  return (p.surface_force_n / k) * std::exp(-p.decay_per_m * d) * (1.0 - std::exp(p.horizon_m - d));
}

RepulsionField::RepulsionField(const RepulsionParams& params) : params_(params) {
  constexpr int kSamples = 4096;
  step_ = params_.horizon_m / kSamples;
  table_.resize(kSamples + 2);
  for (int i = 0; i <= kSamples + 1; ++i) table_[static_cast<std::size_t>(i)] = voxel_force_magnitude(i * step_, params_);
}

RepulsionResult RepulsionField::compute(const Eigen::Vector3d& drone, const std::vector<float>& xyz) const {
  RepulsionResult r;
  double sx = 0, sy = 0, sz = 0;
  const double h2 = params_.horizon_m * params_.horizon_m;
  double nearest2 = h2;
  const double px = drone.x(), py = drone.y(), pz = drone.z();
  const double inv_step = 1.0 / step_;
  const std::size_t n = xyz.size() / 3;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = px - xyz[3 * i], dy = py - xyz[3 * i + 1], dz = pz - xyz[3 * i + 2];
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (!(d2 < h2)) continue;
    ++r.voxels_in_horizon;
    nearest2 = std::min(nearest2, d2);
    const double d = std::sqrt(d2);
    if (d < 1e-9) continue;
    const double u = d * inv_step;
    const auto k = static_cast<std::size_t>(u);
    const double frac = u - static_cast<double>(k);
    const double mag = table_[k] + frac * (table_[k + 1] - table_[k]);
    const double w = mag / d;
    sx += dx * w;
    sy += dy * w;
    sz += dz * w;
  }
  if (r.voxels_in_horizon == 0) return r;
  r.nearest_m = std::sqrt(nearest2);
  const Eigen::Vector3d sum(sx, sy, sz);
  const double f = voxel_force_magnitude(r.nearest_m, params_);
  const double denominator = std::max(sum.norm(), f);
  if (denominator > 0) r.force_n = sum * (f / denominator);
  return r;
}

RepulsionResult repulsive_force(const Eigen::Vector3d& drone, const std::vector<float>& xyz, const RepulsionParams& p) {
  return RepulsionField(p).compute(drone, xyz);
}

}  // namespace mri::admittance
