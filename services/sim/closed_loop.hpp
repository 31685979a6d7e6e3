// The whole control loop of MRI in one process, without DDS or a wall clock: the person's drag, the
// marker filter and F_usr, the admittance controller with its force field and safety filter, the
// quadrotor with its SO(3) controller, and the map built by the mapping library from the drone's depth
// camera and the headset. Every library takes time as an argument, so an episode runs as fast as the
// machine allows and replays exactly from its seed.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "controller.hpp"
#include "fused_map.hpp"
#include "marker_filter.hpp"
#include "world.hpp"

namespace mri::sim {

// One pinhole sensor that casts a ray per pixel (hits end in an occupied voxel, misses clear up to
// max_range_m).
struct RaySensor {
  int width = 32;
  int height = 24;
  double horizontal_fov_rad = 1.2;
  double max_range_m = 4.0;
  double rate_hz = 5;
};

struct LoopParams {
  admittance::ControllerParams controller;
  mapping::MapParams map;
  double local_radius_m = 3.0;
  std::size_t max_unknown_cells = 30000;
  double takeoff_clear_radius_m = 1.0;
  double takeoff_ground_z_m = 0.0;
  double local_rate_hz = 10;
  gateway::MarkerFilterParams marker;
  gateway::UserForceParams user_force;
  double force_rate_hz = 50;       // F_usr at each marker and pinch, at most force_max_rate_hz, and at least this often
  double force_max_rate_hz = 250;
  double marker_rate_hz = 60;
  double physics_rate_hz = 500;
  double control_rate_hz = 100;
  RaySensor camera;                                     // on the drone, looking along body x
  RaySensor headset{48, 27, 1.7, 5.0, 2};               // the person's spatial mapping
  double robot_radius_m = 0.2;                          // the body, for collisions and clearance
};

// The person's hand: the marker moves in a straight line to `target` at speed_m_s, then stays there
// for hold_s (pulling if the drone cannot follow); release_after lets go at the end.
struct Drag {
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double speed_m_s = 1.0;
  double hold_s = 1.0;
  bool release_after = false;
};

struct Episode {
  std::uint64_t seed = 0;
  World world;
  Eigen::Vector3d start = Eigen::Vector3d(0, 0, 0.8);
  double start_yaw_rad = 0;
  Eigen::Vector3d headset_position = Eigen::Vector3d(0, 0, 1.6);
  double headset_yaw_rad = 0;
  double headset_sweep_rad = 1.0;   // the person looks left and right by this much
  double warmup_s = 2.0;            // the map builds before the first grab
  bool apvi = false;                // follow `path` with variable damping
  std::vector<Eigen::Vector3d> path;
  std::vector<Drag> drags;
};

struct EpisodeResult {
  std::uint64_t seed = 0;
  int collisions = 0;
  double min_clearance_m = 1e9;       // world distance minus the body radius, over the whole flight
  Eigen::Vector3d worst_position = Eigen::Vector3d::Zero();
  double worst_time_s = 0;
  double max_speed_m_s = 0;
  double flight_s = 0;
  double distance_flown_m = 0;
  // The setpoint's largest velocity change per control step over the step, and how many steps
  // changed it faster than admittance.safety.max_acceleration_m_s2 (what the vehicle is asked to do).
  double max_command_acceleration_m_s2 = 0;
  double max_command_acceleration_time_s = 0;
  int command_over_limit_steps = 0;
  double cpu_s = 0;                   // the episode's CPU time on its thread
  std::size_t occupied_voxels = 0;    // at the end
  std::size_t unknown_border_cells = 0;
  bool apvi = false;
};

// The loop with the shipped settings: config_dir/admittance.yaml, mapping.yaml and headset_gateway.yaml
// (the simulated camera and headset keep their own small resolutions). Throws config::Error.
LoopParams shipped_loop_params(const std::string& config_dir);

// One control step of an episode, for a trace.
struct TraceRow {
  double t_s;
  Eigen::Vector3d position, velocity;              // the vehicle, true
  Eigen::Vector3d command, command_velocity;       // the setpoint
  Eigen::Vector3d marker;
  double clearance_m;                              // world distance minus the body radius
  double keep_out_clearance_m;                     // what the safety filter saw
  bool governed, pinched;
};

// Runs one episode to its end (warm-up, every drag, then 2 s more); trace, when given, receives every
// control step.
EpisodeResult run_episode(const Episode& episode, const LoopParams& params, std::vector<TraceRow>* trace = nullptr);

// A random world and person for a seed: a room with walls (some with doors), boxes, pillars, the floor
// and, for some seeds, a ceiling; the drone starts where the take-off volume the operator checks
// (a sphere of takeoff_clear_m, taken as free before any sensor has looked) holds nothing but the
// ground under it; the person drags the marker up to 2 m behind obstacles, into the floor and the
// ceiling, at random speeds, with pinch and release, in FPVI or APVI.
Episode random_episode(std::uint64_t seed, double takeoff_clear_m);

}  // namespace mri::sim
