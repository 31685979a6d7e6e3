// The admittance library against numbers worked out by hand from the paper's formulas.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "admittance_config.hpp"
#include "controller.hpp"
#include "input_checks.hpp"

using namespace mri::admittance;
using mri::Nanoseconds;
using Eigen::Vector3d;

// ------------------------------------------------------------------------------------ repulsive field

TEST(Repulsion, SingleVoxelLawMatchesHandValues) {
  // |F| = (F_s/k) e^(-d) (1 - e^(1.5 - d)), k = 1 - e^1.5 = -3.481689
  RepulsionParams p;  // F_s = 8 N, lambda = 1, h = 1.5 m
  EXPECT_NEAR(voxel_force_magnitude(0.0, p), 8.0, 1e-12);
  EXPECT_NEAR(voxel_force_magnitude(0.5, p), 2.3947, 1e-4);  // 8/-3.481689 * 0.606531 * -1.718282
  EXPECT_NEAR(voxel_force_magnitude(1.0, p), 0.5484, 1e-4);  // 8/-3.481689 * 0.367879 * -0.648721
  EXPECT_NEAR(voxel_force_magnitude(1.5, p), 0.0, 1e-12);
  EXPECT_EQ(voxel_force_magnitude(2.0, p), 0.0);
}

TEST(Repulsion, PointsFromTheVoxelToTheDrone) {
  const std::vector<float> voxel{1.5f, 0.f, 1.f};
  const auto r = repulsive_force(Vector3d(1.0, 0, 1), voxel, RepulsionParams{});
  EXPECT_NEAR(r.force_n.x(), -2.3947, 1e-4);
  EXPECT_NEAR(r.force_n.y(), 0, 1e-12);
  EXPECT_NEAR(r.nearest_m, 0.5, 1e-6);
  EXPECT_EQ(r.voxels_in_horizon, 1);
}

TEST(Repulsion, MagnitudeIsTheLawAtTheNearestVoxelNotASum) {
  // Three voxels on the same side at 0.5, 0.6 and 1.0 m: the direction is -x, the magnitude the law at 0.5.
  const std::vector<float> voxels{0.5f, 0, 0, 0.6f, 0, 0, 1.0f, 0, 0};
  const auto r = repulsive_force(Vector3d::Zero(), voxels, RepulsionParams{});
  EXPECT_NEAR(r.force_n.norm(), 2.3947, 1e-4);
  EXPECT_NEAR(r.force_n.x(), -2.3947, 1e-4);
  EXPECT_EQ(r.voxels_in_horizon, 3);
}

TEST(Repulsion, CancellingVoxelsGiveZeroNotNaN) {
  const std::vector<float> voxels{0.5f, 0, 0, -0.5f, 0, 0};
  const auto r = repulsive_force(Vector3d::Zero(), voxels, RepulsionParams{});
  EXPECT_TRUE(r.force_n.allFinite());
  EXPECT_EQ(r.force_n.norm(), 0.0);
  // A voxel exactly at the drone has no direction: no NaN either.
  const auto at = repulsive_force(Vector3d::Zero(), std::vector<float>{0, 0, 0}, RepulsionParams{});
  EXPECT_TRUE(at.force_n.allFinite());
}

TEST(Repulsion, ANearlyCancellingPairGivesANearlyZeroForce) {
  // Two voxels at +-(0.3, 0.4, 0) m: 0.5 m each, so each pushes 2.3947 N and the pair cancels up to
  // float rounding. The force is as small as the sum, not the full law in a rounding-defined direction.
  const Vector3d drone(1.1, -0.7, 0.8);
  const std::vector<float> voxels{static_cast<float>(drone.x() + 0.3), static_cast<float>(drone.y() + 0.4), 0.8f,
                                  static_cast<float>(drone.x() - 0.3), static_cast<float>(drone.y() - 0.4), 0.8f};
  const auto r = repulsive_force(drone, voxels, RepulsionParams{});
  EXPECT_LT(r.force_n.norm(), 1e-5);
  EXPECT_NEAR(r.nearest_m, 0.5, 1e-6);
}

TEST(Repulsion, SymmetricVoxelsGiveExactlyZero) {
  // Six voxels at 0.4 m along +-x, +-y, +-z around the origin.
  const std::vector<float> voxels{0.4f, 0, 0, -0.4f, 0, 0, 0, 0.4f, 0, 0, -0.4f, 0, 0, 0, 0.4f, 0, 0, -0.4f};
  EXPECT_EQ(repulsive_force(Vector3d::Zero(), voxels, RepulsionParams{}).force_n.norm(), 0.0);
}

TEST(Repulsion, AFlatWallGivesTheLawAlongItsNormal) {
  // A 2 m x 2 m wall of voxels every 0.05 m in the plane x = 0.5: the sum far outgrows the nearest voxel,
  // so F_rep is the law at 0.5 m (2.3947 N) along -x.
  std::vector<float> voxels;
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j) voxels.insert(voxels.end(), {0.5f, 0.05f * static_cast<float>(i), 0.05f * static_cast<float>(j)});
  const auto r = repulsive_force(Vector3d::Zero(), voxels, RepulsionParams{});
  EXPECT_NEAR(r.force_n.x(), -2.3947, 1e-4);
  EXPECT_NEAR(r.force_n.y(), 0, 1e-6);
  EXPECT_NEAR(r.force_n.z(), 0, 1e-6);
}

TEST(Repulsion, NeverAboveTheSurfaceForceAndContinuousInTheVoxelPositions) {
  // A corridor: two walls at y = +-0.6 m; one voxel of one wall slides through 2 mm in 0.1 mm steps.
  // The force never exceeds F_s, and no step changes it by more than a small multiple of the step.
  RepulsionParams p;
  std::vector<float> voxels;
  for (int i = -10; i <= 10; ++i)
    for (float y : {0.6f, -0.6f}) voxels.insert(voxels.end(), {0.05f * static_cast<float>(i), y, 0.0f});
  const RepulsionField field(p);
  Vector3d previous = field.compute(Vector3d::Zero(), voxels).force_n;
  EXPECT_LT(previous.norm(), 1e-6);  // symmetric: zero
  double largest_change = 0;
  for (int k = 1; k <= 20; ++k) {
    voxels[1] = 0.6f - 0.0001f * static_cast<float>(k);
    const Vector3d f = field.compute(Vector3d::Zero(), voxels).force_n;
    EXPECT_LE(f.norm(), p.surface_force_n);
    largest_change = std::max(largest_change, (f - previous).norm());
    previous = f;
  }
  // d|F_ri|/dd at 0.6 m is about 2.5 N/m: 0.1 mm moves one voxel's force by about 0.25 mN.
  EXPECT_LT(largest_change, 1e-3);
  // Random clouds all around and inside the horizon: bounded by F_s.
  unsigned state = 7;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<float> cloud;
    for (int i = 0; i < 30; ++i) {
      state = state * 1103515245u + 12345u;
      const float a = static_cast<float>((state >> 8) % 2000) / 1000.0f - 1.0f;
      state = state * 1103515245u + 12345u;
      const float b = static_cast<float>((state >> 8) % 2000) / 1000.0f - 1.0f;
      cloud.insert(cloud.end(), {a, b, 0.5f * a * b});
    }
    const auto r = field.compute(Vector3d::Zero(), cloud);
    EXPECT_LE(r.force_n.norm(), p.surface_force_n + 1e-9);
    EXPECT_TRUE(r.force_n.allFinite());
  }
}

TEST(Repulsion, VoxelsBeyondTheHorizonAreIgnored) {
  const auto r = repulsive_force(Vector3d::Zero(), std::vector<float>{2.0f, 0, 0}, RepulsionParams{});
  EXPECT_EQ(r.voxels_in_horizon, 0);
  EXPECT_EQ(r.force_n.norm(), 0.0);
  EXPECT_EQ(r.nearest_m, -1);
}

// ------------------------------------------------------------------------------------ variable damping

TEST(Damping, EachFunctionAtZeroHalfPiAndPi) {
  const double lo = 1, hi = 70;
  EXPECT_NEAR(damping(DampingFunction::linear, 0, lo, hi), 1.0, 1e-12);
  EXPECT_NEAR(damping(DampingFunction::linear, M_PI / 2, lo, hi), 35.5, 1e-12);
  EXPECT_NEAR(damping(DampingFunction::linear, M_PI, lo, hi), 70.0, 1e-12);
  EXPECT_NEAR(damping(DampingFunction::squared, 0, lo, hi), 1.0, 1e-12);
  EXPECT_NEAR(damping(DampingFunction::squared, M_PI / 2, lo, hi), 18.25, 1e-12);  // 1 + 69/4
  EXPECT_NEAR(damping(DampingFunction::squared, M_PI, lo, hi), 70.0, 1e-12);
  EXPECT_NEAR(damping(DampingFunction::exponential, 0, lo, hi), 1.0, 1e-12);
  EXPECT_NEAR(damping(DampingFunction::exponential, M_PI / 2, lo, hi), std::sqrt(70.0), 1e-12);  // 8.3666
  EXPECT_NEAR(damping(DampingFunction::exponential, M_PI, lo, hi), 70.0, 1e-12);
}

TEST(Damping, AngleIsBetweenForceAndSegment) {
  const Vector3d l(1, 0, 0);
  EXPECT_NEAR(force_angle(l, Vector3d(3, 0, 0)), 0.0, 1e-12);
  EXPECT_NEAR(force_angle(l, Vector3d(0, 2, 0)), M_PI / 2, 1e-12);
  EXPECT_NEAR(force_angle(l, Vector3d(-1, 0, 0)), M_PI, 1e-12);
  EXPECT_NEAR(force_angle(l, Vector3d(1, 1, 0)), M_PI / 4, 1e-12);
  // No force: theta = 0, so D = D_min.
  EXPECT_EQ(force_angle(l, Vector3d::Zero()), 0.0);
  EXPECT_EQ(damping(DampingFunction::linear, force_angle(l, Vector3d::Zero()), 1, 70), 1.0);
}

// ------------------------------------------------------------------------------------ admittance

namespace {
// Analytic step response of M x'' + D x' + K x = F from rest.
double analytic_step(double m, double d, double k, double f, double t) {
  const double wn = std::sqrt(k / m), zeta = d / (2 * std::sqrt(k * m)), xs = f / k;
  if (zeta > 1 + 1e-12) {
    const double s = std::sqrt(d * d - 4 * m * k);
    const double l1 = (-d + s) / (2 * m), l2 = (-d - s) / (2 * m);
    return xs * (1 - (l2 * std::exp(l1 * t) - l1 * std::exp(l2 * t)) / (l2 - l1));
  }
  if (zeta < 1 - 1e-12) {
    const double wd = wn * std::sqrt(1 - zeta * zeta);
    return xs * (1 - std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t)));
  }
  return xs * (1 - (1 + wn * t) * std::exp(-wn * t));
}

void check_against_analytic(double d, double dt) {
  const AxisParams p{2.4, d, 20};
  AxisState s;
  for (int i = 1; i * dt <= 3.0 + 1e-9; ++i) {
    s = step_exact(s, p, 5.0, dt);
    ASSERT_NEAR(s.x, analytic_step(2.4, d, 20, 5.0, i * dt), 1e-9) << "D " << d << " dt " << dt << " step " << i;
  }
}
}  // namespace

TEST(MassSpringDamper, StepResponseMatchesTheAnalyticSolution) {
  for (double dt : {0.01, 0.1}) {
    check_against_analytic(20.0, dt);                       // FPVI: overdamped (zeta 1.443)
    check_against_analytic(1.0, dt);                        // APVI D_min: underdamped (zeta 0.072)
    check_against_analytic(70.0, dt);                       // APVI D_max: strongly overdamped
    check_against_analytic(2 * std::sqrt(20.0 * 2.4), dt);  // critical
  }
}

TEST(MassSpringDamper, HandWorkedOverdampedValue) {
  // D = 20: lambda = (-20 +- sqrt(400 - 192)) / 4.8 = -1.16204, -7.17129;
  // x(1) = 0.25 (1 - (l2 e^l1 - l1 e^l2) / (l2 - l1)) = 0.25 (1 - 0.373201) = 0.15670 m.
  AxisState s;
  for (int i = 0; i < 100; ++i) s = step_exact(s, AxisParams{2.4, 20, 20}, 5.0, 0.01);
  EXPECT_NEAR(s.x, 0.15670, 1e-4);
}

TEST(MassSpringDamper, SteadyStateIsForceOverStiffness) {
  AxisState s;
  for (int i = 0; i < 2000; ++i) s = step_exact(s, AxisParams{2.4, 20, 20}, 5.0, 0.01);
  EXPECT_NEAR(s.x, 5.0 / 20.0, 1e-9);
  EXPECT_NEAR(s.v, 0.0, 1e-9);
}

TEST(MassSpringDamper, StableAtAnyStep) {
  for (double dt : {1.0, 10.0, 1000.0, 1e6}) {
    for (double d : {1.0, 20.0, 70.0}) {
      const AxisState s = step_exact(AxisState{0.3, -2.0}, AxisParams{2.4, d, 20}, 5.0, dt);
      ASSERT_TRUE(std::isfinite(s.x) && std::isfinite(s.v));
      // The slowest pole (D = 70: -0.289 1/s) has long decayed after 1000 s.
      if (dt >= 1000) {
        EXPECT_NEAR(s.x, 0.25, 1e-9) << "D " << d << " dt " << dt;
      }
    }
  }
}

TEST(MassSpringDamper, VelocityAndAccelerationAreConsistentWithPosition) {
  const AxisParams p{2.4, 1.0, 20};
  AxisState s;
  const double dt = 1e-4;
  for (int i = 0; i < 5000; ++i) {
    const AxisState n = step_exact(s, p, 5.0, dt);
    ASSERT_NEAR((n.x - s.x) / dt, 0.5 * (n.v + s.v), 1e-6);
    ASSERT_NEAR((n.v - s.v) / dt, 0.5 * (acceleration(n, p, 5.0) + acceleration(s, p, 5.0)), 1e-5);
    s = n;
  }
}

// ------------------------------------------------------------------------------------ path reference

TEST(PathReference, ProjectsOntoHorizontalVerticalAndDiagonalSegments) {
  auto pr = project_onto_segment(Vector3d(1, 1, 0), Vector3d(0, 0, 0), Vector3d(2, 0, 0));
  EXPECT_TRUE(pr.point.isApprox(Vector3d(1, 0, 0)));
  EXPECT_NEAR(pr.t, 0.5, 1e-12);
  pr = project_onto_segment(Vector3d(1, 0, 1), Vector3d(0, 0, 0), Vector3d(0, 0, 2));
  EXPECT_TRUE(pr.point.isApprox(Vector3d(0, 0, 1)));
  pr = project_onto_segment(Vector3d(1, 0, 0), Vector3d(0, 0, 0), Vector3d(1, 1, 0));
  EXPECT_TRUE(pr.point.isApprox(Vector3d(0.5, 0.5, 0)));
  // Any orientation: the same segment walked backwards.
  pr = project_onto_segment(Vector3d(1, 0, 0), Vector3d(1, 1, 0), Vector3d(0, 0, 0));
  EXPECT_TRUE(pr.point.isApprox(Vector3d(0.5, 0.5, 0)));
  EXPECT_NEAR(pr.t, 0.5, 1e-12);
}

TEST(PathReference, ClampsToTheSegment) {
  auto pr = project_onto_segment(Vector3d(3, 1, 0), Vector3d(0, 0, 0), Vector3d(2, 0, 0));
  EXPECT_TRUE(pr.point.isApprox(Vector3d(2, 0, 0)));
  EXPECT_GT(pr.t, 1.0);
  pr = project_onto_segment(Vector3d(-1, 1, 0), Vector3d(0, 0, 0), Vector3d(2, 0, 0));
  EXPECT_TRUE(pr.point.isApprox(Vector3d(0, 0, 0)));
  // A degenerate segment gives its point.
  pr = project_onto_segment(Vector3d(5, 5, 5), Vector3d(1, 1, 1), Vector3d(1, 1, 1));
  EXPECT_TRUE(pr.point.isApprox(Vector3d(1, 1, 1)));
}

TEST(PathReference, SegmentAdvancesAsTheDronePassesSetpoints) {
  PathReference path;
  path.set_path({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {2, 1, 0}}, Vector3d(0.1, 0, 0));
  EXPECT_EQ(path.segment_index(), 1u);
  path.advance(Vector3d(0.5, 0, 0), 0.1, 0.6);
  EXPECT_EQ(path.segment_index(), 1u);
  path.advance(Vector3d(0.95, 0.02, 0), 0.1, 0.6);  // within 0.1 m of P_S1
  EXPECT_EQ(path.segment_index(), 2u);
  EXPECT_TRUE(path.direction().isApprox(Vector3d(0, 1, 0)));
  path.advance(Vector3d(1.0, 1.3, 0), 0.1, 0.6);  // past the end of segment 2
  EXPECT_EQ(path.segment_index(), 3u);
  path.advance(Vector3d(5, 1, 0), 0.1, 0.6);  // never beyond the last segment
  EXPECT_EQ(path.segment_index(), 3u);
  EXPECT_FALSE(path.at_end(Vector3d(5, 1, 0), 0.1));
  EXPECT_TRUE(path.at_end(Vector3d(2, 1.05, 0), 0.1));
}

TEST(PathReference, ASegmentEndPassedFarToTheSideIsNotPassed) {
  // (0,0) -> (2,0) -> (2,2). The drone at (2.5, -2) projects beyond the first segment's end (t > 1) but
  // is 2.06 m from it, beyond the 0.6 m bound: the person is taking it round, the segment stays. At
  // (2.3, 0.1), 0.32 m from the end, it has passed it.
  PathReference r;
  r.set_path({Vector3d(0, 0, 1), Vector3d(2, 0, 1), Vector3d(2, 2, 1)}, Vector3d(0, 0, 1));
  r.advance(Vector3d(2.5, -2, 1), 0.15, 0.6);
  EXPECT_EQ(r.segment_index(), 1u);
  r.advance(Vector3d(2.3, 0.1, 1), 0.15, 0.6);
  EXPECT_EQ(r.segment_index(), 2u);
}

TEST(PathReference, ABypassRejoinsThePathFurtherOn) {
  // A U: (0,0) -> (2,0) -> (2,2) -> (0,2). Near the first segment the index stays; guided across to
  // the last segment (1.9 m from the first, 0.1 m from the last) it jumps there, and never back.
  PathReference r;
  r.set_path({Vector3d(0, 0, 1), Vector3d(2, 0, 1), Vector3d(2, 2, 1), Vector3d(0, 2, 1)}, Vector3d(0, 0, 1));
  r.advance(Vector3d(1.0, 0.1, 1), 0.15, 0.6);
  EXPECT_EQ(r.segment_index(), 1u);
  r.advance(Vector3d(0.5, 1.9, 1), 0.15, 0.6);
  EXPECT_EQ(r.segment_index(), 3u);
  r.advance(Vector3d(1.0, 0.1, 1), 0.15, 0.6);
  EXPECT_EQ(r.segment_index(), 3u);
}

TEST(PathReference, NewPathStartsAtTheSegmentNearestTheDrone) {
  PathReference path;
  path.set_path({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {2, 1, 0}}, Vector3d(1.1, 0.5, 0));
  EXPECT_EQ(path.segment_index(), 2u);
  path.set_path({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {2, 1, 0}}, Vector3d(1.8, 1.2, 0));
  EXPECT_EQ(path.segment_index(), 3u);
}

TEST(PathReference, ReferenceVelocityIsTheMarkerVelocityAlongTheSegment) {
  PathReference path;
  path.set_path({{0, 0, 0}, {2, 0, 0}}, Vector3d::Zero());
  EXPECT_TRUE(path.reference_velocity(Vector3d(1, 1, 0), Vector3d(0.3, 0.5, 0)).isApprox(Vector3d(0.3, 0, 0)));
  EXPECT_EQ(path.reference_velocity(Vector3d(3, 1, 0), Vector3d(0.3, 0.5, 0)).norm(), 0.0);  // clamped
}

// ------------------------------------------------------------------------------------ safety layer

namespace {
// The shipped limits with the geofence opened wide, so only the keep-out points bind.
SafetyParams open_geofence() {
  SafetyParams p;
  p.geofence_min_m = Vector3d(-100, -100, -100);
  p.geofence_max_m = Vector3d(100, 100, 100);
  return p;
}

SafetyParams loose_safety() {
  SafetyParams p = open_geofence();
  p.max_speed_m_s = 1e3;
  p.max_acceleration_m_s2 = 1e6;
  p.tracking_gain_per_s = 50;
  return p;
}

KeepOut keep_out(const std::vector<float>& occupied, double edge_m = 0, const std::vector<float>& unknown = {},
                 double unknown_edge_m = 0) {
  KeepOut k;
  k.occupied = std::make_shared<std::vector<float>>(occupied);
  k.occupied_edge_m = edge_m;
  k.unknown = std::make_shared<std::vector<float>>(unknown);
  k.unknown_edge_m = unknown_edge_m;
  k.mapped = true;
  return k;
}

// One step with a vehicle that tracks the command perfectly (it is where the command was).
SafetyOutput step_k(SafetyFilter& f, const Vector3d& p, const Vector3d& v, const KeepOut& k, double dt, bool hold) {
  return f.step(p, v, Vector3d::Zero(), f.position(), f.velocity(), k, dt, hold);
}
SafetyOutput step(SafetyFilter& f, const Vector3d& p, const Vector3d& v, const std::vector<float>& occupied, double dt,
                  bool hold) {
  return step_k(f, p, v, keep_out(occupied), dt, hold);
}
}  // namespace

TEST(Safety, SpeedAndAccelerationAreLimited) {
  SafetyParams p;
  p.max_speed_m_s = 1.0;
  p.max_acceleration_m_s2 = 2.0;
  SafetyFilter f(p);
  f.reset(Vector3d(0, 0, 1));
  Vector3d last_v = Vector3d::Zero();
  for (int i = 0; i < 300; ++i) {
    const auto o = step(f, Vector3d(10, 0, 1), Vector3d::Zero(), {}, 0.01, false);
    EXPECT_LE(o.velocity.norm(), 1.0 + 1e-9);
    EXPECT_LE((o.velocity - last_v).norm(), 2.0 * 0.01 + 1e-9);
    last_v = o.velocity;
  }
  EXPECT_NEAR(last_v.norm(), 1.0, 1e-6);
}

TEST(Safety, PositionIntegratesTheLimitedVelocity) {
  SafetyParams p;
  SafetyFilter f(p);
  f.reset(Vector3d(0, 0, 1));
  Vector3d prev = f.position(), prev_v = f.velocity();
  for (int i = 0; i < 200; ++i) {
    const auto o = step(f, Vector3d(3, 2, 1), Vector3d::Zero(), {}, 0.01, false);
    EXPECT_TRUE((o.position - prev).isApprox(0.5 * (prev_v + o.velocity) * 0.01, 1e-9) || (o.position - prev).norm() < 1e-12);
    EXPECT_TRUE(o.acceleration.isApprox((o.velocity - prev_v) / 0.01, 1e-9) || o.acceleration.norm() < 1e-9);
    prev = o.position;
    prev_v = o.velocity;
  }
}

TEST(Safety, GeofenceClampsWithoutAJump) {
  SafetyParams p = loose_safety();
  p.geofence_min_m = Vector3d(-1, -1, 0);
  p.geofence_max_m = Vector3d(1, 1, 2);
  SafetyFilter f(p);
  f.reset(Vector3d(0.9, 0, 1));
  for (int i = 0; i < 100; ++i) {
    const auto o = step(f, Vector3d(5, 0, 1), Vector3d::Zero(), {}, 0.01, false);
    EXPECT_LE(o.position.x(), 1.0 + 1e-12);
  }
  EXPECT_NEAR(f.position().x(), 1.0, 1e-9);
  // Starting outside (say, below the floor of the box): never pulled in by a jump, only allowed inward.
  p.max_speed_m_s = 1.5;
  SafetyFilter g(p);
  g.reset(Vector3d(0, 0, -0.5));
  auto o = step(g, Vector3d(0, 0, -1.0), Vector3d::Zero(), {}, 0.01, false);
  EXPECT_NEAR(o.position.z(), -0.5, 1e-12);
  o = step(g, Vector3d(0, 0, 1.0), Vector3d::Zero(), {}, 0.01, false);
  EXPECT_GT(o.position.z(), -0.5);
  EXPECT_LE(o.position.z(), -0.5 + 1.5 * 0.01 + 1e-12);  // moved in at the speed limit, no jump to the box
}

TEST(Safety, CommandStaysOutOfInflatedObstaclesAndSlidesAlongThem) {
  SafetyParams p = loose_safety();
  p.inflation_m = 0.25;
  std::vector<float> wall;  // the plane x = 1 m, y in [-2, 2], z in [0, 2], 5 cm voxels
  for (int iy = -40; iy <= 40; ++iy)
    for (int iz = 0; iz <= 40; ++iz) wall.insert(wall.end(), {1.0f, 0.05f * iy, 0.05f * iz});
  SafetyFilter f(p);
  f.reset(Vector3d(0, 0, 1));
  for (int i = 0; i < 300; ++i) {
    const auto o = step(f, Vector3d(2, 0.0, 1), Vector3d::Zero(), wall, 0.01, false);
    EXPECT_GE(nearest_voxel(o.position, wall, nullptr), 0.25 - 0.02) << i;
  }
  EXPECT_LT(f.position().x(), 0.76);
  EXPECT_GT(f.position().x(), 0.6);
  // Pushed into the wall and sideways: it slides along y. Pinned at the boundary the slide is slow (the
  // voxels ahead along the wall come nearer, each on its own stopping curve: about 0.06 m/s here), but
  // it does not stop.
  for (int i = 0; i < 1000; ++i) {
    const double y = f.position().y();
    step(f, Vector3d(2, 1.0, 1), Vector3d::Zero(), wall, 0.01, false);
    EXPECT_GE(f.position().y(), y - 1e-12) << i;
  }
  EXPECT_GT(f.position().y(), 0.5);
  EXPECT_LT(f.position().x(), 0.76);
}

TEST(Safety, TheBoundaryKeepsHalfACellDiagonalMoreThanTheInflation) {
  // Voxel centres on the plane x = 1 m of a 10 cm map: the surface they stand for may reach a corner
  // of its cell, half a diagonal (0.0866 m) from the centre, so the command stops at
  // 1 - 0.25 - 0.0866 = 0.6634 m, not 0.75 m. Realistic limits make the approach creep onto the
  // boundary (loose ones stop up to one sub-step short of it).
  SafetyParams p = open_geofence();
  p.inflation_m = 0.25;
  std::vector<float> wall;
  for (int iy = -20; iy <= 20; ++iy)
    for (int iz = 0; iz <= 20; ++iz) wall.insert(wall.end(), {1.0f, 0.1f * iy, 0.1f * iz});
  SafetyFilter f(p);
  EXPECT_NEAR(f.boundary_m(0.1), 0.25 + 0.05 * std::sqrt(3.0), 1e-12);
  f.reset(Vector3d(0, 0, 1));
  const KeepOut k = keep_out(wall, 0.1);
  // Long enough for the braking approach to settle on the boundary (without the half diagonal: 0.75).
  for (int i = 0; i < 2000; ++i) {
    const auto o = step_k(f, Vector3d(2, 0.0, 1), Vector3d::Zero(), k, 0.01, false);
    EXPECT_GE(nearest_voxel(o.position, wall, nullptr), f.boundary_m(0.1) - p.clearance_tolerance_m - 1e-9) << i;
  }
  EXPECT_NEAR(f.position().x(), 1 - 0.25 - 0.05 * std::sqrt(3.0), 0.01);
  EXPECT_DOUBLE_EQ(f.boundary_m(std::nan("")), 0.25);  // a bad resolution adds nothing rather than poisoning it
}

TEST(Safety, HoldingAltitudeAPointAboveAheadStopsTheVehicleInsteadOfPushingItDown) {
  // A slab of keep-out points 0.2 m above the flight level, starting 0.5 m ahead (inflation 0.25 m).
  // Without the altitude hold the filter slides the vehicle down under them; with it the height stays
  // exact and the vehicle stops where the boundary begins, 0.5 - sqrt(0.25^2 - 0.2^2) = 0.35 m.
  std::vector<float> slab;
  for (int ix = 0; ix < 20; ++ix)
    for (int iy = -10; iy <= 10; ++iy) slab.insert(slab.end(), {0.5f + 0.05f * ix, 0.05f * iy, 1.0f});
  for (bool hold_altitude : {false, true}) {
    SafetyParams p = open_geofence();
    p.hold_altitude = hold_altitude;
    SafetyFilter f(p);
    f.reset(Vector3d(0, 0, 0.8));
    double lowest = 0.8;
    for (int i = 0; i < 400; ++i) {
      const auto o = step(f, Vector3d(3, 0, 0.8), Vector3d::Zero(), slab, 0.01, false);
      lowest = std::min(lowest, o.position.z());
    }
    if (hold_altitude) {
      EXPECT_NEAR(lowest, 0.8, 1e-9);
      EXPECT_LT(f.position().x(), 0.36);  // stopped at the slab's boundary
    } else {
      EXPECT_LT(lowest, 0.79);  // pushed down under the slab
    }
  }
}

TEST(Safety, StoppingSpeedIsTheLaggedBrakingCurve) {
  // v = a (sqrt(tau^2 + 2 s / a) - tau): the speed that, held for tau and then braked at a, covers s.
  // s = 0.5 m, tau = 0.35 s, a = 2 m/s^2: 2 (sqrt(0.1225 + 0.5) - 0.35) = 0.877 m/s;
  // check: 0.877 * 0.35 + 0.877^2 / 4 = 0.307 + 0.193 = 0.5 m.
  const double v = stopping_speed(0.5, 0.35, 2.0);
  EXPECT_NEAR(v, 2.0 * (std::sqrt(0.1225 + 0.5) - 0.35), 1e-12);
  EXPECT_NEAR(v * 0.35 + v * v / (2 * 2.0), 0.5, 1e-12);
  EXPECT_EQ(stopping_speed(0.0, 0.35, 2.0), 0.0);
  EXPECT_EQ(stopping_speed(-0.1, 0.35, 2.0), 0.0);
  EXPECT_EQ(stopping_speed(std::nan(""), 0.35, 2.0), 0.0);
}

namespace {
// The plane x = x_wall, 5 cm voxels, y and z within 1 m of (0, 1).
std::vector<float> wall_at(double x_wall) {
  std::vector<float> wall;
  for (int iy = -20; iy <= 20; ++iy)
    for (int iz = -20; iz <= 20; ++iz) wall.insert(wall.end(), {static_cast<float>(x_wall), 0.05f * iy, 1.0f + 0.05f * iz});
  return wall;
}
// One 10 ms step of a command at x = 0 moving at 1 m/s toward a wall at x = wall_x, with the vehicle
// 0.2 m behind it at the same speed (tau 0.35 s, a_b 2 m/s^2, acceleration limit 3 m/s^2).
SafetyOutput approach_step(double wall_x) {
  SafetyParams p = open_geofence();
  p.inflation_m = 0.25;
  p.vehicle_lag_s = 0.35;
  p.braking_m_s2 = 2.0;
  p.max_acceleration_m_s2 = 3.0;
  SafetyFilter f(p);
  f.reset(Vector3d(0, 0, 1), Vector3d(1, 0, 0));
  return f.step(Vector3d(0.01, 0, 1), Vector3d(1, 0, 0), Vector3d::Zero(), Vector3d(-0.2, 0, 1), Vector3d(1, 0, 0),
                keep_out(wall_at(wall_x), 0.05), 0.01, false);
}
}  // namespace

TEST(Safety, TheGovernorSlowsTheCommandAtTheAccelerationLimitWhileTheCommandCanStillStop) {
  // Command at x = 0 moving at 1 m/s toward a wall at x = 1 m; the vehicle 0.2 m behind it at the same
  // speed. Boundary 0.25 + 0.0433 = 0.2933 m. The vehicle's clearance 1.2 - 0.2933 = 0.907 m allows
  // 2 (sqrt(0.1225 + 2 * 0.907 / 2) - 0.35) = 1.329 m/s; the lead 0.2 + 0.005 m over tau 0.35 s takes
  // 0.586 m/s of it, and the lead's growth within the step divides the rest by 1 + 0.005 / 0.35:
  // the row asks for 0.733 m/s, a step of 0.267 m/s in 10 ms (26.7 m/s^2). The command itself can
  // still stop short of the wall at the limit (1 m/s needs 1 / 6 m, it has 0.70 m), so it slows at
  // 3 m/s^2: 0.97 m/s after the step.
  const SafetyOutput o = approach_step(1.0);
  EXPECT_TRUE(o.governed);
  EXPECT_NEAR(o.velocity.x(), 0.97, 1e-9);
  EXPECT_NEAR(o.acceleration.norm(), 3.0, 1e-6);
}

TEST(Safety, BrakingWinsOverTheAccelerationLimitWhenTheCommandCannotStopInTime) {
  // The same motion with the wall revealed at x = 0.35 m: the command has 0.35 - 0.2933 - 0.01 =
  // 0.047 m left and 1 m/s needs 1 / 6 m at 3 m/s^2, so the limit cannot save it. The vehicle's
  // clearance 0.257 m allows 2 (sqrt(0.1225 + 0.257) - 0.35) = 0.532 m/s, less than the lead's 0.586:
  // the row's bound is 0 and the command stops approaching within the step.
  const SafetyOutput o = approach_step(0.35);
  EXPECT_TRUE(o.governed);
  EXPECT_LE(o.velocity.x(), 1e-9);
  EXPECT_GT(o.acceleration.norm(), 3.0 * 10);
}

TEST(Safety, ACommandMovingAwayFromAWallTheVehicleRunsIntoKeepsMovingAway) {
  // The vehicle is 0.023 m inside the wall's boundary (x = 0.73 against 1 - 0.2933) and moving along
  // and into it at (0.3, 0.3, 0) m/s: past its stopping curve toward the wall points ahead of it,
  // which then allow no approach (b = 0); the point at y = 0.2 m, say, at 0.043 m clearance allows
  // 0.21 m/s and is approached at 0.42 m/s. The admittance moves the command away from the wall and
  // along it, a little toward that point. The motion away is never stopped: only what goes toward
  // such points is taken out (scaling the whole motion down for them stopped the command, and at the
  // boundary it stopped and went by turns while the vehicle drifted on).
  SafetyParams p = open_geofence();
  p.inflation_m = 0.25;
  SafetyFilter f(p);
  const KeepOut k = keep_out(wall_at(1.0), 0.05);
  const Vector3d v_des(-0.02, 0.03, 0);
  f.reset(Vector3d(0.70, 0, 1), v_des);
  Vector3d p_des = f.position();
  for (int i = 0; i < 30; ++i) {
    p_des += v_des * 0.01;
    const auto o = f.step(p_des, v_des, Vector3d::Zero(), Vector3d(0.73, 0, 1), Vector3d(0.3, 0.3, 0), k, 0.01, false);
    EXPECT_LT(o.velocity.x(), -0.01) << i;
  }
}

TEST(Safety, AVehicleInsideTheBoundaryIsBackedOutAtItsDepthOverTheLag) {
  // One voxel (5 cm map) at 0.2583 m from a vehicle at rest: its boundary is 0.25 + 0.0433 = 0.2933 m,
  // so the vehicle is 0.035 m inside it (a map that revealed the voxel late). The person asks for no
  // motion; the command backs out along -x at 0.035 / 0.35 = 0.1 m/s, reached at the 3 m/s^2 limit in
  // 4 steps of 10 ms (0.03 m/s each), and holds that while the vehicle stays where it is.
  SafetyParams p = open_geofence();
  p.inflation_m = 0.25;
  SafetyFilter f(p);
  const Vector3d vehicle(0, 0, 1);
  const double d = f.boundary_m(0.05) - 0.035;
  const KeepOut k = keep_out({static_cast<float>(d), 0.0f, 1.0f}, 0.05);
  f.reset(vehicle);
  SafetyOutput o;
  for (int i = 0; i < 3; ++i) {
    o = f.step(vehicle, Vector3d::Zero(), Vector3d::Zero(), vehicle, Vector3d::Zero(), k, 0.01, false);
    EXPECT_NEAR(o.velocity.x(), -0.03 * (i + 1), 1e-9) << i;
  }
  for (int i = 0; i < 20; ++i) o = f.step(vehicle, Vector3d::Zero(), Vector3d::Zero(), vehicle, Vector3d::Zero(), k, 0.01, false);
  EXPECT_NEAR(o.velocity.x(), -0.1, 1e-6);
  EXPECT_NEAR(o.velocity.y(), 0.0, 1e-9);
}

TEST(Safety, HoldDeceleratesToAStop) {
  SafetyParams p;
  p.max_acceleration_m_s2 = 2.0;
  SafetyFilter f(p);
  f.reset(Vector3d(0, 0, 1), Vector3d(1.0, 0, 0));
  double last_x = 0;
  for (int i = 0; i < 100; ++i) {
    const auto o = step(f, Vector3d(5, 0, 1), Vector3d::Zero(), {}, 0.01, true);
    EXPECT_GE(o.position.x(), last_x - 1e-12);  // no reversal
    last_x = o.position.x();
  }
  EXPECT_EQ(f.velocity().norm(), 0.0);
  EXPECT_NEAR(f.position().x(), 0.25, 0.01);  // v^2 / (2 a) = 1 / 4
}

// ------------------------------------------------------------------------------------ controller

namespace {
constexpr Nanoseconds kMs = 1000000;

struct Rig {
  Controller c;
  Nanoseconds now = 1000 * kMs;
  explicit Rig(ControllerParams p = {}) : c(p) { c.on_local_map(std::make_shared<std::vector<float>>(), 0.05); }
  void odom(const Vector3d& p) { c.on_odometry({p, Vector3d::Zero(), 0.0, now}); }
  void force(const Vector3d& f, const Vector3d& marker, bool active = true) {
    c.on_force({f, marker, Vector3d::Zero(), active, now});
  }
  ControllerOutput step(double dt = 0.01) {
    now += static_cast<Nanoseconds>(dt * 1e9);
    return c.step(now, dt);
  }
};

ControllerParams transparent_params() {
  ControllerParams p;
  p.safety = open_geofence();
  p.safety.max_speed_m_s = 1e3;
  p.safety.max_acceleration_m_s2 = 1e6;
  p.safety.tracking_gain_per_s = 100;
  return p;
}
}  // namespace

TEST(Controller, NoSetpointWithoutOdometry) {
  Rig r;
  const auto o = r.step();
  EXPECT_FALSE(o.publish_setpoint);
  EXPECT_EQ(o.hold, HoldReason::no_odometry);
}

TEST(Controller, HoldsWithoutAForceThenFollowsTheMarkerInFpvi) {
  Rig r(transparent_params());
  r.odom(Vector3d(0, 0, 1));
  auto o = r.step();
  EXPECT_EQ(o.hold, HoldReason::no_force);
  EXPECT_TRUE(o.publish_setpoint);
  for (int i = 0; i < 1500; ++i) {
    r.odom(Vector3d(0, 0, 1));
    r.force(Vector3d(0, 0, 0), Vector3d(1, 0, 1));
    o = r.step();
  }
  EXPECT_EQ(o.hold, HoldReason::none);
  EXPECT_EQ(o.mode, Mode::fpvi);
  EXPECT_TRUE(o.reference.isApprox(Vector3d(1, 0, 1)));
  EXPECT_NEAR(o.position.x(), 1.0, 1e-3);  // p_c settles on p_r when F_v = 0
  EXPECT_TRUE(o.damping.isApprox(Vector3d(20, 20, 20)));
}

TEST(Controller, EachStepNamesTheForceItUsedAndAHoldNamesNone) {
  Rig r(transparent_params());
  r.odom(Vector3d(0, 0, 1));
  EXPECT_EQ(r.step().force_stamp_ns, 0);  // no force: holding
  ForceInput f{Vector3d(1, 0, 0), Vector3d(0, 0, 1), Vector3d::Zero(), true, r.now};
  f.stamp_ns = r.now - 3 * kMs;  // computed by the gateway 3 ms before it arrived
  r.c.on_force(f);
  ControllerOutput o = r.step();
  EXPECT_EQ(o.hold, HoldReason::none);
  EXPECT_EQ(o.force_stamp_ns, f.stamp_ns);
  EXPECT_EQ(r.step().force_stamp_ns, f.stamp_ns);  // the next step still uses it
  f.stamp_ns = r.now;
  f.received_ns = r.now;
  r.c.on_force(f);
  EXPECT_EQ(r.step().force_stamp_ns, f.stamp_ns);
  r.now += 2000 * kMs;  // the force times out: a hold uses none
  r.odom(Vector3d(0, 0, 1));
  o = r.step();
  EXPECT_NE(o.hold, HoldReason::none);
  EXPECT_EQ(o.force_stamp_ns, 0);
}

TEST(Controller, ConstantForceOffsetsTheCommandByForceOverStiffness) {
  Rig r(transparent_params());
  ControllerOutput o;
  for (int i = 0; i < 1000; ++i) {
    r.odom(Vector3d(0, 0, 1));
    r.force(Vector3d(5, 0, 0), Vector3d(0, 0, 1));
    o = r.step();
  }
  EXPECT_NEAR(o.position.x() - o.reference.x(), 5.0 / 20.0, 1e-3);
}

namespace {
// x(t) of M x'' + D x' + K x = F from rest, overdamped (D^2 > 4 M K): the roots r1, r2 of M r^2 + D r + K.
double overdamped(double F, double M, double D, double K, double t) {
  const double disc = std::sqrt(D * D - 4 * M * K);
  const double r1 = (-D + disc) / (2 * M), r2 = (-D - disc) / (2 * M);
  return F / K * (1.0 + (r2 * std::exp(r1 * t) - r1 * std::exp(r2 * t)) / (r1 - r2));
}
double overdamped_acceleration(double F, double M, double D, double K, double t) {
  const double disc = std::sqrt(D * D - 4 * M * K);
  const double r1 = (-D + disc) / (2 * M), r2 = (-D - disc) / (2 * M);
  return F / K * (r2 * r1 * r1 * std::exp(r1 * t) - r1 * r2 * r2 * std::exp(r2 * t)) / (r1 - r2);
}
}  // namespace

TEST(Controller, AtTheShippedLimitsTheSafetyLayerPassesTheAdmittanceStateThrough) {
  // From rest, F = (1, 0, 0) N with M 2.4, D 20, K 20 (FPVI): |v| stays below 0.04 m/s, no limit binds,
  // so p_c - p_r is the exact solution: 1.597 mm at 0.1 s, 9.018 mm at 0.3 s (roots -1.162, -7.171 1/s).
  EXPECT_NEAR(overdamped(1, 2.4, 20, 20, 0.1), 1.597e-3, 1e-6);
  EXPECT_NEAR(overdamped(1, 2.4, 20, 20, 0.3), 9.018e-3, 1e-6);
  Rig r;  // the shipped ControllerParams: 1.5 m/s, 3 m/s^2
  r.odom(Vector3d(0, 0, 1));
  ControllerOutput o;
  int active = 0;
  for (int i = 0; i < 40; ++i) {
    r.odom(Vector3d(0, 0, 1));
    r.force(Vector3d(1, 0, 0), Vector3d(0, 0, 1));
    o = r.step();
    if (o.hold != HoldReason::none) continue;
    ++active;
    const double t = 0.01 * active;
    ASSERT_FALSE(o.safety_limited) << t;
    EXPECT_NEAR(o.position.x() - o.reference.x(), overdamped(1, 2.4, 20, 20, t), 1e-9) << t;
    EXPECT_NEAR(o.acceleration.x(), overdamped_acceleration(1, 2.4, 20, 20, t), 1e-9) << t;
    if (active == 10) {
      EXPECT_NEAR(o.position.x() - o.reference.x(), 1.597e-3, 1e-6);
    }
    if (active == 30) {
      EXPECT_NEAR(o.position.x() - o.reference.x(), 9.018e-3, 1e-6);
    }
  }
  EXPECT_GE(active, 30);
}

TEST(Controller, ALateStepIntegratesTheTimeThatPassed) {
  // After the first 10 ms step, steps of 10, 50 (an overrun), 10 and 30 ms: the state is the exact
  // solution at the elapsed 0.11 s.
  Rig r;
  r.odom(Vector3d(0, 0, 1));
  r.force(Vector3d(1, 0, 0), Vector3d(0, 0, 1));
  ASSERT_EQ(r.step().hold, HoldReason::none);  // resumes with x = 0 at this step's end
  ControllerOutput o;
  for (double dt : {0.01, 0.05, 0.01, 0.03}) {
    r.odom(Vector3d(0, 0, 1));
    r.force(Vector3d(1, 0, 0), Vector3d(0, 0, 1));
    o = r.step(dt);
  }
  EXPECT_NEAR(o.position.x() - o.reference.x(), overdamped(1, 2.4, 20, 20, 0.11), 1e-9);
}

TEST(Controller, WithoutAMapNothingMovesAndTheFirstMapReleasesIt) {
  // Before any map has arrived nothing is known: the vehicle is held where it is, whatever the pull.
  Controller c;
  Nanoseconds now = 1000 * kMs;
  ControllerOutput o;
  for (int i = 0; i < 100; ++i) {
    now += 10 * kMs;
    c.on_odometry({Vector3d(0, 0, 1), Vector3d::Zero(), 0.0, now});
    c.on_force({Vector3d(20, 0, 0), Vector3d(2, 0, 1), Vector3d::Zero(), true, now});
    o = c.step(now, 0.01);
  }
  EXPECT_TRUE(o.unmapped);
  EXPECT_LT((o.position - Vector3d(0, 0, 1)).norm(), 1e-9);
  c.on_local_map(std::make_shared<std::vector<float>>(), 0.05);
  for (int i = 0; i < 100; ++i) {
    now += 10 * kMs;
    c.on_odometry({o.position, o.velocity, 0.0, now});
    c.on_force({Vector3d(20, 0, 0), Vector3d(2, 0, 1), Vector3d::Zero(), true, now});
    o = c.step(now, 0.01);
  }
  EXPECT_FALSE(o.unmapped);
  EXPECT_GT(o.position.x(), 0.3);
}

TEST(Controller, TheHeadingTurnsTowardThePullAtItsRate) {
  // Pulled along +y from a heading of 0: the heading turns at 1 rad/s to pi/2 and stays; a pull
  // weaker than 2 N, or the option off, leaves the heading alone.
  Rig r;
  ControllerOutput o;
  for (int i = 0; i < 50; ++i) {
    r.odom(Vector3d(0, 0, 1));
    r.force(Vector3d(0, 10, 0), Vector3d(0, 0, 1));
    o = r.step();
  }
  EXPECT_NEAR(o.yaw_rad, 0.49, 0.011);  // 49 active steps of 10 ms (the first resumes from the hold)
  EXPECT_NEAR(o.yaw_rate_rad_s, 1.0, 1e-9);
  for (int i = 0; i < 200; ++i) {
    r.odom(Vector3d(0, 0, 1));
    r.force(Vector3d(0, 10, 0), Vector3d(0, 0, 1));
    o = r.step();
  }
  EXPECT_NEAR(o.yaw_rad, M_PI / 2, 1e-9);
  EXPECT_NEAR(o.yaw_rate_rad_s, 0.0, 1e-9);
  r.odom(Vector3d(0, 0, 1));
  r.force(Vector3d(-1.5, 0, 0), Vector3d(0, 0, 1));
  EXPECT_NEAR(r.step().yaw_rad, M_PI / 2, 1e-9);
  ControllerParams fixed;
  fixed.yaw_follows_pull = false;
  Rig f(fixed);
  for (int i = 0; i < 50; ++i) {
    f.odom(Vector3d(0, 0, 1));
    f.force(Vector3d(0, 10, 0), Vector3d(0, 0, 1));
    o = f.step();
  }
  EXPECT_EQ(o.yaw_rad, 0.0);
}

TEST(Controller, AModeWithoutADampingFunctionKeepsTheConfiguredOne) {
  // Configured squared: a mode message that names no function keeps squared (theta = pi/2 gives
  // D = 1 + 69 / 4 = 18.25); one that names linear switches (D = 35.5); none again: back to squared.
  ControllerParams p = transparent_params();
  p.damping_function = DampingFunction::squared;
  p.repulsion_in_apvi = false;
  p.handover_s = 0;
  Rig r(p);
  r.odom(Vector3d(0, 0, 1));
  r.force(Vector3d::Zero(), Vector3d(0, 0, 1));
  r.step();
  r.c.on_path({{0, 0, 1}, {2, 0, 1}}, 5);
  auto damping_across = [&] {
    r.odom(Vector3d(0, 0, 1));
    r.force(Vector3d(0, 3, 0), Vector3d(1, 0.5, 1));
    return r.step().damping.x();
  };
  r.c.on_mode(Mode::apvi);
  EXPECT_NEAR(damping_across(), 18.25, 1e-9);
  r.c.on_mode(Mode::apvi, DampingFunction::linear);
  EXPECT_NEAR(damping_across(), 35.5, 1e-9);
  r.c.on_mode(Mode::apvi, std::nullopt);
  EXPECT_NEAR(damping_across(), 18.25, 1e-9);
  // The names and the wire numbers, in one place.
  EXPECT_STREQ(damping_name(DampingFunction::exponential), "exponential");
  EXPECT_EQ(parse_damping("squared"), DampingFunction::squared);
  EXPECT_FALSE(parse_damping("cubic").has_value());
  std::optional<DampingFunction> fn = DampingFunction::linear;
  EXPECT_TRUE(damping_from_wire(255, fn));
  EXPECT_FALSE(fn.has_value());
  EXPECT_TRUE(damping_from_wire(2, fn));
  EXPECT_EQ(fn, DampingFunction::exponential);
  EXPECT_FALSE(damping_from_wire(3, fn));
}

TEST(Controller, HoldOnStaleOdometryLivelinessLossAndForceDeadline) {
  ControllerParams p = transparent_params();
  Rig r(p);
  r.odom(Vector3d(0, 0, 1));
  r.force(Vector3d::Zero(), Vector3d(0, 0, 1));
  EXPECT_EQ(r.step().hold, HoldReason::none);
  // Odometry stops: after its timeout, HOLD.
  r.force(Vector3d::Zero(), Vector3d(0, 0, 1));
  for (int i = 0; i < 15; ++i) r.step();
  r.force(Vector3d::Zero(), Vector3d(0, 0, 1));
  EXPECT_EQ(r.step().hold, HoldReason::odometry_stale);
  r.odom(Vector3d(0, 0, 1));
  r.force(Vector3d::Zero(), Vector3d(0, 0, 1));
  EXPECT_EQ(r.step().hold, HoldReason::none);
  // Liveliness lost: HOLD until alive again and a fresh sample arrives.
  r.c.on_force_liveliness(false);
  EXPECT_EQ(r.step().hold, HoldReason::force_liveliness_lost);
  r.c.on_force_liveliness(true);
  r.odom(Vector3d(0, 0, 1));
  EXPECT_EQ(r.step().hold, HoldReason::force_liveliness_lost);  // no fresh force yet
  r.force(Vector3d::Zero(), Vector3d(0, 0, 1));
  r.odom(Vector3d(0, 0, 1));
  EXPECT_EQ(r.step().hold, HoldReason::none);
  // The force stops coming: after force_timeout_s, HOLD.
  ControllerOutput o;
  for (int i = 0; i < 35; ++i) {
    r.odom(Vector3d(0, 0, 1));
    o = r.step();
  }
  EXPECT_EQ(o.hold, HoldReason::force_deadline_missed);
}

TEST(Controller, ApviUsesThePathAndVariableDamping) {
  ControllerParams p = transparent_params();
  p.damping_function = DampingFunction::linear;
  p.repulsion_in_apvi = false;
  p.handover_s = 0;  // the reference is exactly the projection, with no blend
  Rig r(p);
  r.odom(Vector3d(0, 0, 1));
  r.force(Vector3d::Zero(), Vector3d(0, 0, 1));
  r.step();
  r.c.on_path({{0, 0, 1}, {2, 0, 1}}, 5);
  r.c.on_mode(Mode::apvi, DampingFunction::linear);
  // Force along the path: theta = 0, D = D_min.
  r.odom(Vector3d(0, 0, 1));
  r.force(Vector3d(3, 0, 0), Vector3d(1, 0.5, 1));
  auto o = r.step();
  EXPECT_EQ(o.mode, Mode::apvi);
  EXPECT_NEAR(o.theta_rad, 0.0, 1e-9);
  EXPECT_TRUE(o.damping.isApprox(Vector3d(1, 1, 1)));
  EXPECT_TRUE(o.reference.isApprox(Vector3d(1, 0, 1)));  // the marker projected onto the segment
  EXPECT_EQ(o.segment_index, 1u);
  // Force across the path: theta = pi/2, D = 35.5.
  r.odom(Vector3d(0, 0, 1));
  r.force(Vector3d(0, 3, 0), Vector3d(1, 0.5, 1));
  o = r.step();
  EXPECT_NEAR(o.theta_rad, M_PI / 2, 1e-9);
  EXPECT_NEAR(o.damping.x(), 35.5, 1e-9);
  // Goal reached (newer than the path): back to FPVI, reference is the marker again.
  r.c.on_goal_finished(6);
  r.odom(Vector3d(0, 0, 1));
  r.force(Vector3d::Zero(), Vector3d(1, 0.5, 1));
  o = r.step();
  EXPECT_EQ(o.mode, Mode::fpvi);
  EXPECT_TRUE(o.reference.isApprox(Vector3d(1, 0.5, 1)));
  // A status older than the path (latched samples in any order) does not end it.
  r.c.on_path({{0, 0, 1}, {2, 0, 1}}, 10);
  r.c.on_goal_finished(8);
  r.odom(Vector3d(0, 0, 1));
  r.force(Vector3d::Zero(), Vector3d(1, 0.5, 1));
  EXPECT_EQ(r.step().mode, Mode::apvi);
}

TEST(Controller, ModeHandOverHasNoStepInTheCommand) {
  Rig r(transparent_params());
  ControllerOutput o;
  for (int i = 0; i < 300; ++i) {
    r.odom(Vector3d(0, 0, 1));
    r.force(Vector3d::Zero(), Vector3d(0, 0, 1));
    o = r.step();
  }
  // The path is 1 m away from the marker: p_r jumps by 1 m at the switch, p_c must not.
  r.c.on_path({{0, 1, 1}, {3, 1, 1}}, 1);
  r.c.on_mode(Mode::apvi, DampingFunction::linear);
  Vector3d last = o.position;
  double max_step = 0;
  for (int i = 0; i < 300; ++i) {
    r.odom(last);
    r.force(Vector3d::Zero(), Vector3d(0, 0, 1));
    o = r.step();
    max_step = std::max(max_step, (o.position - last).norm());
    last = o.position;
  }
  EXPECT_EQ(o.mode, Mode::apvi);
  EXPECT_LT(max_step, 0.02);                  // under 2 m/s at 100 Hz; a step would be 1 m
  EXPECT_NEAR(o.position.y(), 1.0, 1e-3);     // it did move onto the path, without overshoot
  // And back to FPVI: no step either.
  r.c.on_goal_finished(2);
  max_step = 0;
  for (int i = 0; i < 300; ++i) {
    r.odom(last);
    r.force(Vector3d::Zero(), Vector3d(0, 0, 1));
    o = r.step();
    max_step = std::max(max_step, (o.position - last).norm());
    last = o.position;
  }
  EXPECT_EQ(o.mode, Mode::fpvi);
  EXPECT_LT(max_step, 0.02);
}

TEST(Controller, FixedAltitudeHoldsTheHeight) {
  ControllerParams p = transparent_params();
  p.fixed_altitude = true;
  p.altitude_m = 0.8;
  Rig r(p);
  ControllerOutput o;
  for (int i = 0; i < 1000; ++i) {
    r.odom(Vector3d(0, 0, 0.5));
    r.force(Vector3d(0, 0, 30), Vector3d(0, 0, 2.0));
    o = r.step();
  }
  EXPECT_NEAR(o.position.z(), 0.8, 1e-3);
  EXPECT_EQ(o.virtual_force.z(), 0.0);
}

TEST(Controller, WallKeepsTheCommandOutWhileAForcePushesIntoIt) {
  ControllerParams p;  // default safety: 1.5 m/s, inflation 0.25 m
  p.safety.inflation_m = 0.25;
  Rig r(p);
  auto wall = std::make_shared<std::vector<float>>();
  for (int iy = -20; iy <= 20; ++iy)
    for (int iz = 0; iz <= 40; ++iz) wall->insert(wall->end(), {1.0f, 0.05f * iy, 0.05f * iz});
  r.c.on_local_map(wall);
  ControllerOutput o;
  Vector3d drone(0, 0, 1);
  double max_f_rep = 0;
  for (int i = 0; i < 600; ++i) {
    r.odom(drone);
    r.force(Vector3d(20, 0, 0), Vector3d(1.5, 0, 1));  // marker inside the wall, pulling hard
    o = r.step();
    drone = o.position;  // a perfect tracker
    EXPECT_GE(nearest_voxel(o.position, *wall, nullptr), 0.23);
    max_f_rep = std::max(max_f_rep, o.repulsive_force.norm());
  }
  EXPECT_LT(o.position.x(), 0.76);
  EXPECT_GT(max_f_rep, 2.0);              // the field pushed back
  EXPECT_LT(o.repulsive_force.x(), 0.0);  // away from the wall
  EXPECT_TRUE(o.position.allFinite());
}

TEST(Controller, HugeForcesAreSaturated) {
  ControllerParams p = transparent_params();
  p.max_user_force_n = 40;
  Rig r(p);
  r.odom(Vector3d(0, 0, 1));
  r.force(Vector3d(1e9, 0, 0), Vector3d(0, 0, 1));
  const auto o = r.step();
  EXPECT_NEAR(o.user_force.norm(), 40.0, 1e-9);
  EXPECT_TRUE(o.position.allFinite());
}

// ------------------------------------------------------------------------------------ inputs and config

TEST(InputChecks, PathsAndQuaternions) {
  auto c = check_path({{0, 0, 0}, {0, 0, 0}, {1, 0, 0}, {1, 0, 0.0001}, {2, 0, 0}}, 100);
  EXPECT_TRUE(c.error.empty());
  EXPECT_EQ(c.points.size(), 3u);
  EXPECT_EQ(c.repeated_removed, 2u);
  c = check_path({{0, 0, 0}, {NAN, 0, 0}}, 100);
  EXPECT_FALSE(c.error.empty());
  c = check_path(std::vector<Vector3d>(101, Vector3d::Zero()), 100);
  EXPECT_FALSE(c.error.empty());
  c = check_path({{1, 1, 1}}, 100);  // one point: valid, but no path
  EXPECT_TRUE(c.error.empty());
  EXPECT_EQ(c.points.size(), 1u);
  EXPECT_FALSE(valid_rotation(0, 0, 0, 0));
  EXPECT_FALSE(valid_rotation(NAN, 0, 0, 1));
  EXPECT_FALSE(valid_rotation(0, 0, 0, 2));
  EXPECT_TRUE(valid_rotation(0, 0, std::sin(0.5), std::cos(0.5)));
  EXPECT_NEAR(yaw_of(0, 0, std::sin(0.5), std::cos(0.5)), 1.0, 1e-12);
}

TEST(AdmittanceConfig, DefaultsAreThePapersAndBadValuesAreNamed) {
  AdmittanceConfig c;
  EXPECT_EQ(c.controller.mass_kg.x(), 2.4);
  EXPECT_EQ(c.controller.stiffness_kg_s2.x(), 20);
  EXPECT_EQ(c.controller.apvi_damping_min_kg_s.x(), 1);
  EXPECT_EQ(c.controller.apvi_damping_max_kg_s.x(), 70);
  EXPECT_EQ(c.controller.fpvi_damping_kg_s.x(), 20);
  EXPECT_EQ(c.controller.repulsion.surface_force_n, 8);
  auto error = [](const std::string& text) -> std::string {
    try {
      AdmittanceConfig cfg;
      auto root = mri::config::Node::load_string(text, "a.yaml");
      cfg.load(root.child("admittance"));
      root.finish();
      return "";
    } catch (const mri::config::Error& e) {
      return e.what();
    }
  };
  EXPECT_EQ(error("admittance: {damping_function: cubic}"),
            "a.yaml: admittance.damping_function: must be one of linear, squared, exponential, got 'cubic'");
  EXPECT_EQ(error("admittance: {apvi_damping_min_kg_s: [10, 10, 10], apvi_damping_max_kg_s: [5, 70, 70]}"),
            "a.yaml: admittance.apvi_damping_max_kg_s: must not be below apvi_damping_min_kg_s on any axis");
  EXPECT_EQ(error("admittance: {safety: {geofence_min_m: [0, 0, 0], geofence_max_m: [1, 1, 0]}}"),
            "a.yaml: admittance.safety.geofence_max_m: must be above geofence_min_m on every axis");
  EXPECT_NE(error("admittance: {mass_kg: [2.4, -1, 2.4]}").find("admittance.mass_kg: each element must be in"),
            std::string::npos);
  EXPECT_EQ(error("admittance: {repulsion: {horizon: 2}}"), "a.yaml: admittance.repulsion.horizon: unknown key");
}

TEST(Repulsion, TabulatedFieldAgreesWithTheExactSum) {
  // 500 voxels scattered around the drone; the exact per-voxel law summed by hand.
  std::vector<float> voxels;
  unsigned state = 12345;
  auto next = [&] {
    state = state * 1103515245u + 12345u;
    return static_cast<float>((state >> 8) % 3000) / 1000.0f - 1.5f;
  };
  for (int i = 0; i < 500; ++i) voxels.insert(voxels.end(), {next(), next(), next()});
  const Vector3d drone(0.1, -0.2, 0.05);
  RepulsionParams p;
  Vector3d sum = Vector3d::Zero();
  double nearest = p.horizon_m;
  for (std::size_t i = 0; i < voxels.size() / 3; ++i) {
    const Vector3d d = drone - Vector3d(voxels[3 * i], voxels[3 * i + 1], voxels[3 * i + 2]);
    if (d.norm() >= p.horizon_m) continue;
    nearest = std::min(nearest, d.norm());
    sum += d.normalized() * voxel_force_magnitude(d.norm(), p);
  }
  const double f = voxel_force_magnitude(nearest, p);
  const Vector3d expected = sum * (f / std::max(sum.norm(), f));
  const auto r = RepulsionField(p).compute(drone, voxels);
  EXPECT_LT((r.force_n - expected).norm(), 1e-5 * expected.norm());
  EXPECT_NEAR(r.nearest_m, nearest, 1e-6);
}

TEST(Safety, LeavingOutTheFarConstraintsChangesNoOutputBitForBit) {
  // Two filters, one building every keep-out point's constraint, over random runs: voxels and
  // unknown cells all round, the vehicle lagging the command and pushed about (gusts, a vehicle
  // inside the boundary), random desired motions (some too fast, some jumps), hold now and then, with
  // and without fixed altitude.
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int bound_kept = 0;
  for (int run = 0; run < 40; ++run) {
    SafetyParams p = open_geofence();
    p.hold_altitude = run % 4 == 3;
    SafetyParams all = p;
    all.skip_far_constraints = false;
    SafetyFilter fast(p), every(all);
    auto occupied = std::make_shared<std::vector<float>>();
    auto unknown = std::make_shared<std::vector<float>>();
    // Points all round the start, 0.4 to 1.6 m away, sparse enough that a far one can be the one that
    // binds in the direction of a motion.
    for (int i = 0; i < 300; ++i) {
      Vector3d d(u(rng), u(rng), u(rng));
      if (d.norm() < 1e-3) continue;
      d = d.normalized() * (0.4 + 0.6 * (u(rng) + 1.0));
      auto& list = i % 3 ? *occupied : *unknown;
      list.insert(list.end(), {float(d.x()), float(d.y()), float(1.0 + d.z())});
    }
    KeepOut keep{occupied, 0.05, unknown, 0.1, true};
    Vector3d vehicle(0, 0, 1), vehicle_v = Vector3d::Zero(), p_des = vehicle, v_des = Vector3d::Zero();
    fast.reset(vehicle);
    every.reset(vehicle);
    for (int k = 0; k < 200; ++k) {
      if (k % 20 == 0) v_des = Vector3d(u(rng), u(rng), 0.5 * u(rng)).normalized() * (0.75 * (u(rng) + 1.0));
      if (k % 37 == 0) v_des *= 2;  // too fast
      p_des = fast.position() + 0.01 * v_des + (k % 53 == 0 ? Vector3d(0.2, 0, 0) : Vector3d::Zero());
      const bool hold = k % 61 == 60;
      const SafetyOutput a = fast.step(p_des, v_des, Vector3d::Zero(), vehicle, vehicle_v, keep, 0.01, hold);
      const SafetyOutput b = every.step(p_des, v_des, Vector3d::Zero(), vehicle, vehicle_v, keep, 0.01, hold);
      ASSERT_EQ(a.position, b.position) << "run " << run << " step " << k;
      ASSERT_EQ(a.velocity, b.velocity) << "run " << run << " step " << k;
      ASSERT_EQ(a.acceleration, b.acceleration) << "run " << run << " step " << k;
      ASSERT_EQ(a.limited, b.limited);
      ASSERT_EQ(a.governed, b.governed);
      ASSERT_EQ(a.obstacle_blocked, b.obstacle_blocked);
      ASSERT_EQ(a.vehicle_clearance_m, b.vehicle_clearance_m);
      if (k % 37 == 0) v_des /= 2;
      // The vehicle lags the command and is pushed about now and then.
      vehicle += 0.6 * (a.position - vehicle) + (k % 29 == 0 ? Vector3d(0.05 * u(rng), 0.05 * u(rng), 0) : Vector3d::Zero());
      vehicle_v = 0.6 * a.velocity + (k % 31 == 0 ? Vector3d(u(rng), u(rng), 0) : Vector3d::Zero());
      if (a.governed) ++bound_kept;
    }
  }
  EXPECT_GT(bound_kept, 100);  // the governor bound in many of the steps compared
}
