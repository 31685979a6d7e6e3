#include "session.hpp"

#include <limits>

#include "geometry/segment.hpp"

namespace mri::planning {

const char* to_string(State s) {
  switch (s) {
    case State::idle: return "idle";
    case State::planning: return "planning";
    case State::following: return "following";
    case State::reached: return "reached";
    case State::failed: return "failed";
    case State::paused: return "paused";
  }
  return "?";
}

Session::Session(PlannerParams planner, SessionParams params) : planner_(planner), params_(params) {}

void Session::set_goal(std::uint32_t id, const Eigen::Vector3d& goal) {
  // A new goal ends the old one's path and bypass: the next update latches an empty path.
  if (!path_.empty()) clear_path_ = true;
  path_.clear();
  path_valid_ = false;
  active_ = true;
  goal_ = goal;
  status_.goal_id = id;
  status_.goal = goal;
  next_plan_s_ = 0;  // plan at once
}

bool Session::cancel(std::uint32_t id) {
  if (active_ && id != 0 && id != status_.goal_id) return false;  // not the goal being pursued
  if (!active_ && id == 0) return false;                            // nothing to cancel
  if (id != 0) status_.goal_id = id;
  active_ = false;
  status_.state = State::failed;
  status_.reason = Reason::cancelled;
  status_.detail = "cancelled";
  next_plan_s_ = -1;  // publish the change at the next update
  return true;
}

void Session::set_map(std::vector<float> voxels, double res, const Eigen::Vector3d& center, std::vector<float> unknown,
                      double unknown_cell_m) {
  pending_map_ = PendingMap{std::move(voxels), std::move(unknown), res, unknown_cell_m, center};
  map_changed_ = true;
}

void Session::apply_map() {
  if (!pending_map_) return;
  planner_.set_map(pending_map_->voxels, pending_map_->resolution_m, pending_map_->center, pending_map_->unknown,
                   pending_map_->unknown_cell_m);
  pending_map_.reset();
}

void Session::set_status(SessionOutput& out, State s, Reason r, const std::string& detail, double t) {
  Status next = status_;
  next.state = s;
  next.reason = r;
  next.detail = detail;
  next.planning_time_s = t;
  if (!(next == status_)) {
    status_ = next;
    out.status = next;
  }
}

double Session::distance_to_path(const Eigen::Vector3d& drone) const {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < path_.size(); ++i)
    best = std::min(best, (geometry::project_onto_segment(drone, path_[i - 1], path_[i]).point - drone).norm());
  return best;
}

double Session::remaining_cost(const Eigen::Vector3d& drone) const {
  double best = std::numeric_limits<double>::infinity();
  std::size_t seg = 1;
  Eigen::Vector3d at = drone;
  for (std::size_t i = 1; i < path_.size(); ++i) {
    const auto p = geometry::project_onto_segment(drone, path_[i - 1], path_[i]);
    const double d = (p.point - drone).norm();
    if (d < best) {
      best = d;
      seg = i;
      at = p.point;
    }
  }
  double cost = best + (path_.empty() ? 0 : (path_[seg] - at).norm());
  for (std::size_t i = seg + 1; i < path_.size(); ++i) cost += (path_[i] - path_[i - 1]).norm();
  return cost;
}

void Session::try_plan(SessionOutput& out, double now, const Eigen::Vector3d& drone, bool have_valid_path) {
  if (!have_valid_path) set_status(out, State::planning, Reason::none, "planning");
  apply_map();
  PlanResult r = planner_.plan(drone, goal_);
  next_plan_s_ = now + params_.replan_period_s;
  if (r.reason != Reason::none) {
    if (have_valid_path) {  // keep following the current path; try again later
      out.kept_path_because = r.detail.empty() ? to_string(r.reason) : r.detail;
      return;
    }
    // Unobserved space may open up as the map grows: only what the observed map rules out is final.
    const bool terminal = r.reason == Reason::goal_occupied || r.reason == Reason::goal_invalid ||
                          (r.reason == Reason::unreachable && !r.toward_unobserved);
    if (terminal) {
      active_ = false;
      path_.clear();
      path_valid_ = false;
      out.path = path_;
    }
    set_status(out, terminal ? State::failed : State::planning, r.reason, r.detail, r.time_s);
    return;
  }
  bool accept = !have_valid_path;
  if (have_valid_path) {
    const double old_cost = remaining_cost(drone);
    const double old_end = (path_.back() - goal_).norm(), new_end = (r.path.back() - goal_).norm();
    accept = new_end < old_end - params_.progress_m ||
             (std::abs(new_end - old_end) <= params_.progress_m && r.cost_m < old_cost * (1 - params_.improvement));
  }
  if (accept) {
    path_ = r.path;
    path_valid_ = true;  // checked against the map it was planned on, the current one
    out.path = path_;
  }
  set_status(out, State::following, Reason::none,
             r.corridor            ? "following the distance field's corridor (RRT* found no path within its budget)"
             : r.target_is_goal    ? "following a path to the goal"
             : r.toward_unobserved ? "following a path toward the goal (the rest of the way is unobserved)"
                                   : "following a path toward the goal (beyond the horizon)",
             r.time_s);
}

SessionOutput Session::update(double now, const Eigen::Vector3d& drone) {
  SessionOutput out;
  if (clear_path_) {
    clear_path_ = false;
    out.path = std::vector<Eigen::Vector3d>{};
  }
  if (next_plan_s_ < 0) {  // a cancel to report
    next_plan_s_ = 0;
    path_.clear();
    path_valid_ = false;
    out.path = path_;
    out.status = status_;
    return out;
  }
  if (!active_) return out;
  if ((drone - goal_).norm() <= params_.reached_radius_m) {
    active_ = false;
    path_.clear();  // the reached goal's path and bypass end with it
    path_valid_ = false;
    out.path = path_;
    set_status(out, State::reached, Reason::none, "goal reached");
    return out;
  }
  const bool have_path = path_.size() >= 2;
  double dev = 0;
  if (have_path) {
    dev = distance_to_path(drone);
    if (status_.state == State::paused) {
      if (dev > params_.resume_m) return out;  // the person is still taking the drone around
      // Back near the path: it is followed again (as it was before the pause, even when the replan
      // below fails and the path stays), and planned again from here.
      set_status(out, before_pause_.state, before_pause_.reason, before_pause_.detail, before_pause_.planning_time_s);
      next_plan_s_ = 0;
    } else if (dev > params_.deviation_m) {
      before_pause_ = status_;
      set_status(out, State::paused, Reason::none, "the person is guiding the drone off the path");
      return out;
    }
  }
  // A path is valid once checked against the map it is flown in; it stays so until the map changes.
  if (have_path && map_changed_) {
    apply_map();
    path_valid_ = planner_.path_clear(path_);
  }
  map_changed_ = false;
  const bool valid = have_path && path_valid_;
  if (have_path && !valid) next_plan_s_ = 0;  // the map grew into the path: replan now
  // Farther than resume_m from a valid path the person is taking the drone off it: a new path from
  // there would follow the hand and hide the bypass, so the path stays until the drone is back on it
  // or past deviation_m (paused).
  if (valid && dev > params_.resume_m) return out;
  if (now >= next_plan_s_) try_plan(out, now, drone, valid);
  return out;
}

}  // namespace mri::planning
