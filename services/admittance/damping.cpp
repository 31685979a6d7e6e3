#include "damping.hpp"

#include <algorithm>
#include <cmath>

namespace mri::admittance {

double force_angle(const Eigen::Vector3d& l, const Eigen::Vector3d& f) {
  const double nf = f.norm(), nl = l.norm();
  if (!(nf > 1e-9) || !(nl > 1e-9)) return 0.0;
  return std::acos(std::clamp(l.dot(f) / (nl * nf), -1.0, 1.0));
}

double damping(DampingFunction fn, double theta, double d_min, double d_max) {
  const double u = std::clamp(theta / M_PI, 0.0, 1.0);
  switch (fn) {
    case DampingFunction::linear: return d_min + (d_max - d_min) * u;
    case DampingFunction::squared: return d_min + (d_max - d_min) * u * u;
    case DampingFunction::exponential: return d_min * std::pow(d_max / d_min, u);
  }
  return d_min;
}

}  // namespace mri::admittance
