// The safety layer between the admittance and the flight stack.
//
// What must stay clear is the vehicle, not the command. The filter reads the vehicle's measured
// position and velocity (odometry) and works with a stated model of how a multicopter follows
// position setpoints:
//
//   (M1) after a change of the commanded velocity, the vehicle's velocity follows within the
//        response lag tau (vehicle_lag_s); while the command runs ahead of the vehicle by L along a
//        direction, the vehicle moves toward it at up to L / tau faster than the command does;
//   (M2) the vehicle can brake at braking_m_s2, in every direction, up and down included (what it
//        achieves when the setpoint ahead of it stops, which can be less than the rate
//        max_acceleration_m_s2 that the command itself is limited to);
//   (M3) odometry is current to within one control period.
// A vehicle measured faster toward a keep-out point than its stopping curve allows (a gust, a map that
// just revealed a wall) gets a command that approaches no further along that direction; one inside a
// point's boundary (clearance s < 0) gets a command that backs out at -s / tau.
//
// The keep-out set is every occupied voxel and every unobserved cell next to observed space, each
// inflated by inflation_m (robot radius plus margin) and half its cell's diagonal. For each keep-out point at
// clearance s from the vehicle (distance minus that boundary) along the unit direction n, the
// braking-distance governor keeps
//
//   v_c . n + max(0, (p_c - p) . n) / tau  <=  v_allow(s) = a_b (sqrt(tau^2 + 2 s / a_b) - tau)
//
// which is the speed from which a vehicle that reacts after tau and then brakes at a_b stops within
// s, for every keep-out point within the stopping reach. So the vehicle's approach toward any keep-out
// point stays on its stopping curve and it comes to rest before the boundary. The nearest point's
// constraint is met by removing the motion toward it (a slide along the nearest surface stays), and
// so is every constraint that allows no approach at all (b <= 0: the lead is too long, the vehicle
// past its curve), in turn until all of them hold; the others (b > 0) only scale the motion down,
// never turn it. While the command itself can still stop short of every boundary at
// max_acceleration_m_s2, it slows down at that limit; only when it cannot (a map that just revealed
// a near wall) does braking win over the limit. On top of that the commanded position itself never
// moves deeper into the inflated keep-out set (motion along it is kept), the geofence box is never
// left, speed and acceleration are limited, and HOLD decelerates to a stop.
//
// When no rule binds, the admittance state passes through unchanged: the output is exactly the
// desired position, velocity and acceleration. When one binds, a saturated tracker takes over from
// the last output and hands back once it has caught the desired state again; its error is measured
// where the output would be at the end of the step following the desired velocity.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <vector>

namespace mri::admittance {

struct SafetyParams {
  double max_speed_m_s = 1.5;
  double max_acceleration_m_s2 = 3.0;
  double tracking_gain_per_s = 8.0;  // pulls the output onto the desired position while a rule binds
  Eigen::Vector3d geofence_min_m{-20, -20, 0.0};
  Eigen::Vector3d geofence_max_m{20, 20, 3.0};
  double inflation_m = 0.25;             // robot radius plus margin
  double clearance_tolerance_m = 0.005;  // how far below the boundary a slide of the command may dip
  double vehicle_lag_s = 0.35;           // tau of (M1)
  double braking_m_s2 = 2.0;             // a_b of (M2)
  // Fixed-altitude flight: the filter corrects the motion in the horizontal plane only, so a keep-out
  // point above or below ahead stops the vehicle instead of pushing it up or down (a purely vertical
  // constraint is still met vertically).
  bool hold_altitude = false;
  // Leave out the constraints of keep-out points too far to bind at this step's speeds (the output is
  // the same; see build_constraints). false: build every one, for checking that it is the same.
  bool skip_far_constraints = true;
};

// What the vehicle must stay out of, from one local map. Points are cell centres in W: x0, y0, z0, ...
struct KeepOut {
  std::shared_ptr<const std::vector<float>> occupied;  // occupied voxels
  double occupied_edge_m = 0;                          // their edge
  std::shared_ptr<const std::vector<float>> unknown;   // unobserved cells bordering observed space
  double unknown_edge_m = 0;
  bool mapped = false;  // false until a map arrived: nothing is known, nothing may move
};

struct SafetyOutput {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
  bool limited = false;   // any rule changed the desired motion
  bool geofenced = false;
  bool obstacle_blocked = false;  // the command's position was kept out of the inflated keep-out set
  bool governed = false;          // the braking-distance governor reduced the approach speed
  bool unmapped = false;          // no map yet: held
  double vehicle_clearance_m = INFINITY;  // vehicle to the nearest keep-out boundary
};

// Distance from p to the nearest of the voxel centres (x0, y0, z0, ...); +inf when there are none.
// nearest receives that voxel's centre.
double nearest_voxel(const Eigen::Vector3d& p, const std::vector<float>& voxels_xyz, Eigen::Vector3d* nearest);

// The speed toward an obstacle at clearance s from which a vehicle reacting after lag_s and braking at
// braking_m_s2 stops within s: a (sqrt(lag^2 + 2 s / a) - lag); 0 for s <= 0.
double stopping_speed(double clearance_m, double lag_s, double braking_m_s2);

class SafetyFilter {
 public:
  explicit SafetyFilter(SafetyParams params = {}) : params_(params) {}
  // The boundary kept from cells of the given edge: inflation_m plus half the cell's diagonal (a
  // surface inside a cell may lie that much nearer than its centre, toward a corner). A bad edge adds
  // nothing.
  double boundary_m(double edge_m) const {
    return params_.inflation_m + (std::isfinite(edge_m) && edge_m > 0 ? 0.5 * std::sqrt(3.0) * edge_m : 0.0);
  }
  void reset(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity = Eigen::Vector3d::Zero());
  // One step of dt seconds toward the desired state at the end of the step (ignored when hold).
  // vehicle_position/velocity: the measured state (odometry).
  SafetyOutput step(const Eigen::Vector3d& desired_position, const Eigen::Vector3d& desired_velocity,
                    const Eigen::Vector3d& desired_acceleration, const Eigen::Vector3d& vehicle_position,
                    const Eigen::Vector3d& vehicle_velocity, const KeepOut& keep_out, double dt_s, bool hold);
  const Eigen::Vector3d& position() const { return p_; }
  const Eigen::Vector3d& velocity() const { return v_; }
  const SafetyParams& params() const { return params_; }

 private:
  struct Point {
    Eigen::Vector3d at;
    double boundary;
  };
  // Clearance of p from the keep-out points (distance minus boundary); +inf without points.
  static double clearance(const Eigen::Vector3d& p, const std::vector<Point>& points, Eigen::Vector3d* nearest);
  struct Row {  // one governor constraint: v . n <= b
    Eigen::Vector3d n;
    double b;
  };
  // The governor's constraints for this step, from near_, the vehicle's state and the last output.
  // With speed_bound_m_s > 0, the constraints of points so far that their bound b is at least that
  // speed are left out: govern() never moves a motion no faster than that for them (v . n <= |v| <= b),
  // so leaving them out changes nothing as long as every motion it is given and makes stays within
  // the bound, which govern() watches (bound_exceeded_).
  void build_constraints(const Eigen::Vector3d& vehicle, const Eigen::Vector3d& vehicle_v, double dt, double speed_bound_m_s);
  // Reduces v until every constraint of this step holds; true when it had to.
  bool govern(Eigen::Vector3d& v) const;
  SafetyOutput step_once(const Eigen::Vector3d& desired_position, const Eigen::Vector3d& desired_velocity,
                         const Eigen::Vector3d& desired_acceleration, const Eigen::Vector3d& vehicle_position,
                         const Eigen::Vector3d& vehicle_velocity, const KeepOut& keep_out, double dt_s, bool hold, bool prune);
  // The direction along which a correction of e along the unit normal n is made (moving by e times it
  // changes the motion along n by e): n itself, or, holding altitude, n's horizontal part.
  Eigen::Vector3d correction_direction(const Eigen::Vector3d& n) const;

  SafetyParams params_;
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_ = Eigen::Vector3d::Zero();
  std::vector<Point> near_;  // scratch: the keep-out points within reach this step
  std::vector<Row> rows_;    // scratch: the governor's constraints this step
  int nearest_row_ = -1;     // the row of the nearest keep-out point, -1 without any (or left out)
  double speed_bound_ = 0;   // the bound the rows were pruned at this step; 0: none left out
  mutable bool bound_exceeded_ = false;  // govern() saw a motion faster than speed_bound_
};

}  // namespace mri::admittance
