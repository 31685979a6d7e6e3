#include "damping.hpp"

#include <algorithm>
#include <cmath>

namespace mri::admittance {

double force_angle(const Eigen::Vector3d& l, const Eigen::Vector3d& f) {
  const double nf = f.norm(), nl = l.norm();
  if (!(nf > 1e-9) || !(nl > 1e-9)) return 0.0;
  return std::acos(std::clamp(l.dot(f) / (nl * nf), -1.0, 1.0));
}

const char* damping_name(DampingFunction fn) {
  switch (fn) {
    case DampingFunction::linear: return "linear";
    case DampingFunction::squared: return "squared";
    case DampingFunction::exponential: return "exponential";
  }
  return "?";
}

std::optional<DampingFunction> parse_damping(const std::string& name) {
  for (const DampingFunction fn : {DampingFunction::linear, DampingFunction::squared, DampingFunction::exponential})
    if (name == damping_name(fn)) return fn;
  return std::nullopt;
}

bool damping_from_wire(unsigned value, std::optional<DampingFunction>& fn) {
  if (value == kDampingConfigured) {
    fn.reset();
    return true;
  }
  if (value > 2) return false;
  fn = static_cast<DampingFunction>(value);
  return true;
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
