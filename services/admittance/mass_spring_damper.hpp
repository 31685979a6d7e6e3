// Exact discrete-time step of the per-axis admittance M x'' + D x' + K x = F.
//
// Over one step F and D are constant, so the state (x, x') evolves as the matrix exponential of the
// linear system. The step is exact for any dt: no integration error, stable for every dt > 0.
#pragma once

namespace mri::admittance {

struct AxisState {
  double x = 0;  // m, perturbation p_c - p_r
  double v = 0;  // m/s, its rate
};

struct AxisParams {
  double mass_kg = 2.4;
  double damping_kg_s = 20;
  double stiffness_kg_s2 = 20;  // > 0
};

// The state after dt seconds under constant force f (N).
AxisState step_exact(const AxisState& s, const AxisParams& p, double force_n, double dt_s);
// x'' of the state under force f: (f - D v - K x) / M.
double acceleration(const AxisState& s, const AxisParams& p, double force_n);

}  // namespace mri::admittance
