// The scripted person: what a headset user does over a scenario, step by step, as data, and a player
// that turns the script into the marker position, the pinch and the discrete actions (goal, mode,
// cancel, clear map) at a given time. No DDS, no sockets, no clock: time and the drone's position
// come in as arguments.
//
//   person:
//     script:
//       - {wait_s: 2}
//       - {grab: true}                          # pinch the interaction cube (it appears at the drone)
//       - {drag_by_m: [1.0, 0, 0], duration_s: 4}   # move the marker relative to where it is
//       - {drag_to_m: [3, 1, 0.8], duration_s: 4}   # ... or to a point in W
//       - {drag_to: path, duration_s: 4}        # ... or back to the planner's path (its point nearest the drone)
//       - {drag_along: path, duration_s: 10}    # ... or along the planner's path, from the drone to its end
//       - {follow: path, speed_m_s: 0.4, timeout_s: 60}   # keep guiding along the path as it is
//                                               # replanned, until the goal is reached
//       - {release: true}                       # let go: the cube stays where it is
//       - {goal_m: [6, 0, 0.8]}                 # place the goal
//       - {mode: apvi, damping: linear}         # fpvi | apvi; linear | squared | exponential
//       - {wait_for: goal_reached, timeout_s: 60}
//       - {cancel_goal: true}
//       - {clear_map: true}
//       - {disconnect_s: 3}                     # the headset's link drops for 3 s, then reconnects
//     repeat: 1                                 # the script runs this many times (a soak)
//
// Every step may carry `label: text`, shown as progress.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "config/config.hpp"

namespace mri::sim {

struct ScriptStep {
  enum class Kind { wait, grab, release, drag, goal, mode, wait_for_goal, cancel_goal, clear_map, disconnect, follow_path };
  Kind kind = Kind::wait;
  double duration_s = 0;  // wait, drag, disconnect; the timeout of wait_for_goal and follow_path
  double speed_m_s = 0.4;  // follow_path: the hand's speed along the path
  Eigen::Vector3d vector = Eigen::Vector3d::Zero();  // drag target or offset, goal position (m, W)
  bool relative = false;                             // drag_by_m
  bool to_path = false;                              // drag_to: path
  bool along_path = false;                           // drag_along: path
  int mode = 0;                                      // 0 FPVI, 1 APVI
  int damping_function = 0;                          // 0 linear, 1 squared, 2 exponential
  std::string label;

  std::string describe() const;
};

struct PersonScript {
  std::vector<ScriptStep> steps;
};

// Reads `script` (a list of steps) and `repeat` (how many times the script runs, default 1);
// repeat_override > 0 replaces `repeat`. Throws config::Error naming the bad step and key.
PersonScript load_script(config::Node person, int repeat_override = 0);

// What the person does at one instant.
struct PersonOutput {
  bool marker_valid = false;  // false until the drone's position is known
  Eigen::Vector3d marker = Eigen::Vector3d::Zero();  // m, W
  bool pinch = false;
  std::vector<const ScriptStep*> actions;  // goal, mode, cancel_goal, clear_map, disconnect steps that fire now
  std::optional<std::size_t> started_step;  // index of a step that began at this update
  bool done = false;                       // the whole script has run
  std::string failure;                     // non-empty: a wait_for timed out; the run has failed
};

struct PersonInputs {
  double t_s = 0;                                  // since the script started
  std::optional<Eigen::Vector3d> drone_position;   // m, W, from odometry
  bool goal_reached = false;                       // the planner reports the newest goal reached
  std::vector<Eigen::Vector3d> path;               // the planner's newest path, as the headset shows it
};

class ScriptPlayer {
 public:
  explicit ScriptPlayer(PersonScript script) : script_(std::move(script)) {}
  // Advances to t and returns what the person does then. Time must not go backwards.
  PersonOutput update(const PersonInputs& in);
  std::size_t step_index() const { return index_; }
  std::size_t step_count() const { return script_.steps.size(); }

 private:
  void begin(std::size_t index, const PersonInputs& in, PersonOutput& out);

  PersonScript script_;
  std::size_t index_ = 0;
  bool started_ = false;
  double step_start_s_ = 0;
  bool pinch_ = false;
  Eigen::Vector3d marker_ = Eigen::Vector3d::Zero();
  bool marker_known_ = false;
  Eigen::Vector3d drag_from_ = Eigen::Vector3d::Zero(), drag_to_ = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> drag_route_;  // drag_along, follow: the marker's way, from where it is
  double drag_route_length_m_ = 0;
  std::vector<Eigen::Vector3d> followed_path_;  // follow: the path the route was taken from
  double follow_along_m_ = 0;                   // follow: how far along the route the hand is
  double last_t_s_ = 0;
};

// The minimum-jerk blend 10 s^3 - 15 s^4 + 6 s^5 for s in [0, 1] (clamped): how a hand moves between
// two points.
double minimum_jerk(double s);

}  // namespace mri::sim
