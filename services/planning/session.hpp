// The planner's online behaviour around one goal: when to plan, when to keep the current path, when
// to pause for the person's bypass and resume, and what to report. Time is passed in.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "planner.hpp"

namespace mri::planning {

// Matches mri_msgs PlannerStatus_Constants::STATE_*.
enum class State : std::uint8_t { idle = 0, planning = 1, following = 2, reached = 3, failed = 4, paused = 5 };
const char* to_string(State s);

struct SessionParams {
  double replan_period_s = 0.5;   // replan at this period while following
  double reached_radius_m = 0.2;  // the goal is reached within this distance
  double deviation_m = 0.6;       // farther than this from the path: the person is bypassing, pause
  double resume_m = 0.3;          // back within this of the path: resume toward the goal; farther
                                  // than this from a valid path, it is not replanned
  double improvement = 0.1;       // a new path replaces a valid one only when 10 % shorter, or when it
                                  // ends closer to the goal (by `progress_m`)
  double progress_m = 0.2;
};

struct Status {
  State state = State::idle;
  Reason reason = Reason::none;
  std::uint32_t goal_id = 0;
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
  std::string detail;
  double planning_time_s = 0;
  bool operator==(const Status& o) const {
    return state == o.state && reason == o.reason && goal_id == o.goal_id && detail == o.detail;
  }
};

struct SessionOutput {
  std::optional<std::vector<Eigen::Vector3d>> path;  // a new path to publish (empty vector: clear it)
  std::optional<Status> status;                      // a changed status to publish
  std::string kept_path_because;                     // a replan failed and the current path stays: why
};

class Session {
 public:
  Session(PlannerParams planner, SessionParams params);

  void set_goal(std::uint32_t id, const Eigen::Vector3d& goal);
  // Ends the goal being pursued (id 0: whichever it is); the status carries the cancel's id. False,
  // and nothing changes, when id names another goal than the active one, or id is 0 and no goal is
  // active.
  bool cancel(std::uint32_t id);
  // The local map around center (the drone when the map was made).
  // unknown_xyz: the border of unobserved space (see Planner::set_map); empty when it counts as free.
  // Kept until update() needs it (a plan, or the check of a path against it): the planner's distance
  // field is built from the newest map only then, not for every map that comes while no goal is active.
  void set_map(std::vector<float> voxels_xyz, double resolution_m, const Eigen::Vector3d& center,
               std::vector<float> unknown_xyz = {}, double unknown_cell_m = 0);

  // One step at time now with the drone at `drone`.
  SessionOutput update(double now_s, const Eigen::Vector3d& drone);

  const Status& status() const { return status_; }
  const std::vector<Eigen::Vector3d>& path() const { return path_; }
  // The planner, with the newest map given to it.
  Planner& planner() {
    apply_map();
    return planner_;
  }

 private:
  void set_status(SessionOutput& out, State s, Reason r, const std::string& detail = "", double t = 0);
  void try_plan(SessionOutput& out, double now_s, const Eigen::Vector3d& drone, bool have_valid_path);
  double remaining_cost(const Eigen::Vector3d& drone) const;
  double distance_to_path(const Eigen::Vector3d& drone) const;
  // Gives the planner the map set_map() kept, if any.
  void apply_map();

  Planner planner_;
  struct PendingMap {
    std::vector<float> voxels, unknown;
    double resolution_m = 0, unknown_cell_m = 0;
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
  };
  std::optional<PendingMap> pending_map_;
  SessionParams params_;
  bool active_ = false;
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> path_;
  double next_plan_s_ = 0;
  bool map_changed_ = false;
  bool path_valid_ = false;  // path_ checked against the current map
  bool clear_path_ = false;  // an empty path to publish (a new goal ended the old one's)
  Status status_;
  Status before_pause_;  // what the status said when the person took the drone off the path
};

}  // namespace mri::planning
