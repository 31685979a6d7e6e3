// The safety layer between the admittance and the flight stack.
//
// What must stay clear is the vehicle, not the command. The filter works with a stated model of how a
// multicopter follows an acceleration-limited position setpoint:
//
//   (M1) the vehicle follows the command's path to within tracking_error_m (e) and, when the command
//        stops, runs on past its stop by at most the lag tau (vehicle_lag_s) times its speed along
//        the path or the command's, whichever is faster;
//   (M2) the vehicle can brake at braking_m_s2 (a_b, at least max_acceleration_m_s2, the rate the
//        command itself is limited to), in every direction, up and down included;
//   (M3) odometry is current to within one control period.
//
// The keep-out set is every occupied voxel, inflated by inflation_m (robot radius plus margin), and
// every unobserved cell next to observed space, inflated by unobserved_inflation_m (the robot radius:
// the body stays inside observed space), each plus half its cell's diagonal. The command's
// braking path, the straight segment from its position along its velocity v of length
//
//   L = max(|v|, v_vehicle . v / |v|) tau + |v|^2 / (2 A)        (A = max_acceleration_m_s2),
//
// where a command braking at A comes to rest plus the vehicle's run-on (M1), is kept e clear of that
// set, and its end inside the geofence box. For a vehicle that keeps up with its command the set of
// such states is forward invariant under braking at A: braking straight at A moves the path's end
// back by tau A dt and its start forward along it, so the next path is a part of this one. And a step
// is only asked to keep its path as clear as braking's would be, so every step has a feasible command
// within the acceleration limit: the governor takes the tracker's acceleration-limited step when its path is
// clear, else that step with the motion toward the nearest keep-out point removed (a slide along the
// surface), else the largest blend of that and braking at A whose path is clear. A map that reveals
// space nearer than the path does not make the step infeasible: braking is always allowed, and no
// path gets worse than braking's.
//
// The measured state (odometry) is the check of the model: when the vehicle itself, braking at a_b at
// once, would not stop outside the keep-out set (a gust, a late map, a vehicle that does not follow),
// the command brakes at a_b (counted as an emergency). On top of that the commanded position itself
// never moves more than the tolerance into the inflated keep-out set unless braking: where a map put
// it inside, its approach to the surface falls by A dt per step and its motion along the surface is
// kept. The geofence box is never left, speed and acceleration are limited, and HOLD decelerates to
// a stop.
//
// When no rule binds, the admittance state passes through unchanged: the output is exactly the
// desired position, velocity and acceleration. When one binds, a saturated tracker takes over from
// the last output and hands back once it has caught the desired state again.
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
  double inflation_m = 0.25;             // robot radius plus margin: kept from occupied voxels
  double unobserved_inflation_m = 0.2;   // robot radius: kept from unobserved cells (the body stays in observed space)
  double clearance_tolerance_m = 0.005;  // how far below the boundary a slide of the command may dip
  double vehicle_lag_s = 0.35;           // tau of (M1): the vehicle's run-on past a stopped command
  double tracking_error_m = 0.03;        // e of (M1): how far the vehicle strays from the command's path
  double braking_m_s2 = 3.0;             // a_b of (M2): the vehicle's braking, used when it leaves the model
  // Fixed-altitude flight: the filter corrects the motion in the horizontal plane only, so a keep-out
  // point above or below ahead stops the vehicle instead of pushing it up or down (a purely vertical
  // constraint is still met vertically).
  bool hold_altitude = false;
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
  bool governed = false;          // the braking-path governor changed the tracker's step
  bool emergency = false;         // the vehicle could not stop outside the keep-out set: braked at a_b
  bool unmapped = false;          // no map yet: held
  double vehicle_clearance_m = INFINITY;  // vehicle to the nearest keep-out boundary
};

// Distance from p to the nearest of the voxel centres (x0, y0, z0, ...); +inf when there are none.
// nearest receives that voxel's centre.
double nearest_voxel(const Eigen::Vector3d& p, const std::vector<float>& voxels_xyz, Eigen::Vector3d* nearest);


class SafetyFilter {
 public:
  explicit SafetyFilter(SafetyParams params = {}) : params_(params) {}
  // The boundary kept from cells of the given edge: inflation_m plus half the cell's diagonal (a
  // surface inside a cell may lie that much nearer than its centre, toward a corner). A bad edge adds
  // nothing.
  double boundary_m(double edge_m) const { return params_.inflation_m + half_diagonal(edge_m); }
  // The same for unobserved cells: the body, without the margin, stays in observed space.
  double unobserved_boundary_m(double edge_m) const { return params_.unobserved_inflation_m + half_diagonal(edge_m); }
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
  static double half_diagonal(double edge_m) { return std::isfinite(edge_m) && edge_m > 0 ? 0.5 * std::sqrt(3.0) * edge_m : 0.0; }
  struct Point {
    Eigen::Vector3d at;
    double boundary;
  };
  // Clearance of p from the keep-out points (distance minus boundary); +inf without points.
  static double clearance(const Eigen::Vector3d& p, const std::vector<Point>& points, Eigen::Vector3d* nearest);
  // How a segment fails to keep clear of the keep-out points' boundaries (less depth_m), in two parts
  // that are never traded against each other: beyond, how much of it lies past its first entry into a
  // boundary it starts outside; deeper, when it starts inside some boundary, how far it moves toward
  // the surface (along the surface's normal where it starts, toward_surface), less allowed. Motion
  // along the surface or out of it adds nothing. Inside and toward are judged from `from` when given
  // (the command's position before the step that leads to a), so that a step cannot go deeper
  // unseen. first receives the point entered first (or, entering none, a point along the normal);
  // record, the motion toward the surface before allowed is taken off.
  struct Shortfall {
    double beyond = 0, deeper = 0;
    bool any() const { return beyond > 0 || deeper > 0; }
    bool within(const Shortfall& f) const { return beyond <= f.beyond && deeper <= f.deeper; }
  };
  Shortfall shortfall(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double depth_m, Eigen::Vector3d* first,
                      const Eigen::Vector3d* from = nullptr, double* record = nullptr, const double* allowed = nullptr) const;
  // The end of the braking path of a command at p moving at v (M1, braking at the acceleration limit).
  Eigen::Vector3d path_end(const Eigen::Vector3d& p, const Eigen::Vector3d& v) const;
  // How far the point lies outside the geofence box (sum over the axes), 0 inside.
  double outside_fence(const Eigen::Vector3d& p) const;
  // The unit direction from p toward the keep-out surface nearest it: the directions to the points
  // within 5 cm of the nearest boundary, weighted down to 0 at that depth (one voxel centre alone is
  // off the normal of a wall of voxels by up to half their spacing over the distance). Zero without
  // points.
  Eigen::Vector3d toward_surface(const Eigen::Vector3d& p) const;
  // The direction along which a correction of e along the unit normal n is made (moving by e times it
  // changes the motion along n by e): n itself, or, holding altitude, n's horizontal part.
  Eigen::Vector3d correction_direction(const Eigen::Vector3d& n) const;

  SafetyParams params_;
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_ = Eigen::Vector3d::Zero();
  std::vector<Point> near_;  // scratch: the keep-out points within reach this step
  double brake_toward_ = 0;  // scratch: braking's motion toward the surface the command is inside of
  Eigen::Vector3d vehicle_v_ = Eigen::Vector3d::Zero();  // the measured velocity this step
};

}  // namespace mri::admittance
