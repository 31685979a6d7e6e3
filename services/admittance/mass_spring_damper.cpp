#include "mass_spring_damper.hpp"

#include <cmath>

namespace mri::admittance {

AxisState step_exact(const AxisState& s, const AxisParams& p, double force_n, double dt_s) {
  const double m = p.mass_kg, d = p.damping_kg_s, k = p.stiffness_kg_s2, t = dt_s;
  // Shift to the equilibrium: y = x - F/K obeys the free system y' = A y with
  // A = [[0, 1], [-k/m, -d/m]]. exp(A t) = C I + S (A - a I), a = -d/(2m) (half the trace),
  // with C = e^(a t) cosh(r t), S = e^(a t) sinh(r t) / r and r^2 = a^2 - k/m.
  const double x_eq = force_n / k;
  const double y0 = s.x - x_eq, v0 = s.v;
  const double a = -d / (2 * m);
  const double r2 = a * a - k / m;
  double C, S;
  if (r2 > 0) {
    const double r = std::sqrt(r2);
    if (r * t < 1.0) {
      const double ea = std::exp(a * t);
      C = ea * std::cosh(r * t);
      S = ea * std::sinh(r * t) / r;
    } else {
      // Both exponents a + r and a - r are negative for k > 0: no overflow at any dt.
      const double e1 = std::exp((a + r) * t), e2 = std::exp((a - r) * t);
      C = 0.5 * (e1 + e2);
      S = 0.5 * (e1 - e2) / r;
    }
  } else if (r2 < 0) {
    const double w = std::sqrt(-r2);
    const double ea = std::exp(a * t);
    C = ea * std::cos(w * t);
    S = ea * std::sin(w * t) / w;
  } else {
    const double ea = std::exp(a * t);
    C = ea;
    S = ea * t;
  }
  // (A - a I) = [[-a, 1], [-k/m, a]]
  AxisState out;
  out.x = x_eq + C * y0 + S * (-a * y0 + v0);
  out.v = C * v0 + S * (-(k / m) * y0 + a * v0);
  return out;
}

double acceleration(const AxisState& s, const AxisParams& p, double force_n) {
  return (force_n - p.damping_kg_s * s.v - p.stiffness_kg_s2 * s.x) / p.mass_kg;
}

}  // namespace mri::admittance
