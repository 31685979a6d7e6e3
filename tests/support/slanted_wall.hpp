// A wall 0.1 m thick through (1.5 + offset, 0.7 offset) at `angle_rad` from the y axis, 4.5 m long
// each way, with a gap of `gap_m` between its ends centred near the x axis, voxelised as a depth
// sensor may mark it: every voxel (edge res_m, on the lattice of multiples of res_m) whose cube
// overlaps the wall's solid, for z cells [z_lo, z_hi). Voxel centres as x0, y0, z0, x1, ...
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <vector>

namespace mri::test {

inline std::vector<float> slanted_wall_voxels(double angle_rad, double gap_m, double offset_m, double res_m, int z_lo,
                                              int z_hi) {
  const Eigen::Vector3d along(std::sin(angle_rad), std::cos(angle_rad), 0), normal(std::cos(angle_rad), -std::sin(angle_rad), 0);
  const Eigen::Vector3d mid(1.5 + offset_m, offset_m * 0.7, 0);
  // Half the cube's extent along the wall's axes in the plane.
  const double half_cube = 0.5 * res_m * (std::abs(std::cos(angle_rad)) + std::abs(std::sin(angle_rad)));
  auto centre = [res_m](int k) { return (k + 0.5) * res_m; };
  std::vector<float> v;
  const int n = static_cast<int>(std::ceil(7.0 / res_m));
  for (int ix = -n; ix < n; ++ix)
    for (int iy = -n; iy < n; ++iy) {
      const Eigen::Vector3d c(centre(ix), centre(iy), 0);
      const Eigen::Vector3d d = c - mid;
      const double across = std::abs(d.dot(normal)), at = std::abs(d.dot(along));
      if (across > 0.05 + half_cube || at > 4.5) continue;  // off the wall
      if (at < gap_m / 2 - half_cube) continue;             // wholly in the gap
      for (int iz = z_lo; iz < z_hi; ++iz) v.insert(v.end(), {float(c.x()), float(c.y()), float(centre(iz))});
    }
  return v;
}

}  // namespace mri::test
