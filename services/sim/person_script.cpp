#include "person_script.hpp"

#include <algorithm>
#include <limits>
#include <sstream>

#include "damping.hpp"
#include "geometry/segment.hpp"
#include "config/vector3.hpp"

namespace mri::sim {

double minimum_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
}

namespace {
std::string vec(const Eigen::Vector3d& v) {
  std::ostringstream o;
  o << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return o.str();
}
}  // namespace

namespace {
// The hand's way along a path: from where it is to the path's point nearest `near`, then along the
// path to its end.
std::vector<Eigen::Vector3d> route_along(const Eigen::Vector3d& hand, const Eigen::Vector3d& near,
                                         const std::vector<Eigen::Vector3d>& path) {
  std::size_t seg = 1;
  Eigen::Vector3d start = path[0];
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector3d q = geometry::project_onto_segment(near, path[i - 1], path[i]).point;
    if ((q - near).norm() < best) best = (q - near).norm(), start = q, seg = i;
  }
  std::vector<Eigen::Vector3d> route{hand, start};
  route.insert(route.end(), path.begin() + static_cast<std::ptrdiff_t>(seg), path.end());
  return route;
}

// The point `along` metres along a route (its end beyond it).
Eigen::Vector3d point_along(const std::vector<Eigen::Vector3d>& route, double along) {
  for (std::size_t i = 1; i < route.size(); ++i) {
    const double len = (route[i] - route[i - 1]).norm();
    if (along <= len && len > 0) return route[i - 1] + (along / len) * (route[i] - route[i - 1]);
    along -= len;
  }
  return route.back();
}
}  // namespace

std::string ScriptStep::describe() const {
  std::ostringstream o;
  switch (kind) {
    case Kind::wait: o << "wait " << duration_s << " s"; break;
    case Kind::grab: o << "grab the drone"; break;
    case Kind::release: o << "release the drone"; break;
    case Kind::drag:
      if (to_path) o << "drag back to the planned path over " << duration_s << " s";
      else if (along_path) o << "drag along the planned path over " << duration_s << " s";
      else o << (relative ? "drag by " : "drag to ") << vec(vector) << " over " << duration_s << " s";
      break;
    case Kind::goal: o << "place the goal at " << vec(vector); break;
    case Kind::mode:
      o << "switch to " << (mode == 1 ? "APVI" : "FPVI");
      if (mode == 1) o << " (" << admittance::damping_name(static_cast<admittance::DampingFunction>(damping_function)) << " damping)";
      break;
    case Kind::wait_for_goal: o << "wait for the goal (at most " << duration_s << " s)"; break;
    case Kind::cancel_goal: o << "cancel the goal"; break;
    case Kind::clear_map: o << "clear the map"; break;
    case Kind::disconnect: o << "drop the headset's link for " << duration_s << " s"; break;
    case Kind::follow_path:
      o << "guide along the planned path at " << speed_m_s << " m/s until the goal is reached (at most " << duration_s << " s)";
      break;
  }
  if (!label.empty()) o << ": " << label;
  return o.str();
}

PersonScript load_script(config::Node person, int repeat_override) {
  PersonScript script;
  for (config::Node n : person.children("script")) {
    ScriptStep s;
    n.read("label", s.label);
    int kinds = 0;
    if (n.has("wait_s")) {
      s.kind = ScriptStep::Kind::wait;
      n.read("wait_s", s.duration_s, 0.0, 3600.0);
      ++kinds;
    }
    if (n.has("grab")) {
      bool v = true;
      n.read("grab", v);
      if (!v) n.fail("grab", "write grab: true (release: true lets go)");
      s.kind = ScriptStep::Kind::grab;
      ++kinds;
    }
    if (n.has("release")) {
      bool v = true;
      n.read("release", v);
      if (!v) n.fail("release", "write release: true");
      s.kind = ScriptStep::Kind::release;
      ++kinds;
    }
    if (n.has("drag_along")) {
      std::string what;
      n.read_choice("drag_along", what, {"path"});
      s.kind = ScriptStep::Kind::drag;
      s.along_path = true;
      s.duration_s = 1.0;
      n.read("duration_s", s.duration_s, 0.05, 3600.0);
      ++kinds;
    }
    if (n.has("drag_to")) {
      std::string what;
      n.read_choice("drag_to", what, {"path"});
      s.kind = ScriptStep::Kind::drag;
      s.to_path = true;
      s.duration_s = 1.0;
      n.read("duration_s", s.duration_s, 0.05, 3600.0);
      ++kinds;
    }
    if (n.has("drag_by_m") || n.has("drag_to_m")) {
      s.kind = ScriptStep::Kind::drag;
      s.relative = n.has("drag_by_m");
      if (n.has("drag_by_m") && n.has("drag_to_m")) n.fail("drag_to_m", "give drag_by_m or drag_to_m, not both");
      s.vector = Eigen::Vector3d::Zero();
      config::read_vector(n, s.relative ? "drag_by_m" : "drag_to_m", s.vector);
      s.duration_s = 1.0;
      n.read("duration_s", s.duration_s, 0.05, 3600.0);
      ++kinds;
    }
    if (n.has("goal_m")) {
      s.kind = ScriptStep::Kind::goal;
      s.vector = Eigen::Vector3d::Zero();
      config::read_vector(n, "goal_m", s.vector);
      ++kinds;
    }
    if (n.has("mode")) {
      s.kind = ScriptStep::Kind::mode;
      std::string mode = "fpvi", damping = "linear";
      n.read_choice("mode", mode, {"fpvi", "apvi"});
      n.read_choice("damping", damping, {admittance::damping_name(admittance::DampingFunction::linear),
                                         admittance::damping_name(admittance::DampingFunction::squared),
                                         admittance::damping_name(admittance::DampingFunction::exponential)});
      s.mode = mode == "apvi" ? 1 : 0;
      s.damping_function = static_cast<int>(*admittance::parse_damping(damping));
      ++kinds;
    }
    if (n.has("follow")) {
      std::string what;
      n.read_choice("follow", what, {"path"});
      s.kind = ScriptStep::Kind::follow_path;
      n.read("speed_m_s", s.speed_m_s, 0.01, 5.0);
      s.duration_s = 60;
      n.read("timeout_s", s.duration_s, 0.1, 3600.0);
      ++kinds;
    }
    if (n.has("wait_for")) {
      std::string what;
      n.read_choice("wait_for", what, {"goal_reached"});
      s.kind = ScriptStep::Kind::wait_for_goal;
      s.duration_s = 60;
      n.read("timeout_s", s.duration_s, 0.1, 3600.0);
      ++kinds;
    }
    if (n.has("cancel_goal")) {
      bool v = true;
      n.read("cancel_goal", v);
      s.kind = ScriptStep::Kind::cancel_goal;
      ++kinds;
    }
    if (n.has("disconnect_s")) {
      s.kind = ScriptStep::Kind::disconnect;
      n.read("disconnect_s", s.duration_s, 0.05, 3600.0);
      ++kinds;
    }
    if (n.has("clear_map")) {
      bool v = true;
      n.read("clear_map", v);
      s.kind = ScriptStep::Kind::clear_map;
      ++kinds;
    }
    if (kinds != 1)
      n.fail("step", kinds == 0 ? "a step needs one of wait_s, grab, release, drag_by_m, drag_to_m, goal_m, mode, wait_for, "
                              "cancel_goal, clear_map, disconnect_s"
                            : "a step does one thing; split it");
    n.finish();
    script.steps.push_back(s);
  }
  int repeat = 1;
  person.read("repeat", repeat, 1, 100000);
  if (repeat_override > 0) repeat = repeat_override;
  const std::vector<ScriptStep> once = script.steps;
  for (int r = 1; r < repeat; ++r) script.steps.insert(script.steps.end(), once.begin(), once.end());
  return script;
}

void ScriptPlayer::begin(std::size_t index, const PersonInputs& in, PersonOutput& out) {
  index_ = index;
  step_start_s_ = in.t_s;
  if (index_ >= script_.steps.size()) return;
  out.started_step = index_;
  const ScriptStep& s = script_.steps[index_];
  if (s.kind == ScriptStep::Kind::disconnect) out.actions.push_back(&s);  // fires as it begins, then lasts
  if (s.kind == ScriptStep::Kind::follow_path) {
    followed_path_.clear();  // the route is taken from the first path seen in the step
    drag_route_.clear();
  }
  if (s.kind == ScriptStep::Kind::drag) {
    drag_from_ = marker_;
    drag_to_ = s.relative ? marker_ + s.vector : s.vector;
    drag_route_.clear();
    drag_route_length_m_ = 0;
    if (s.along_path && in.path.size() >= 2) {
      // From the marker to the path's point nearest the drone, then along the path to its end.
      drag_route_ = route_along(marker_, in.drone_position.value_or(marker_), in.path);
      for (std::size_t i = 1; i < drag_route_.size(); ++i) drag_route_length_m_ += (drag_route_[i] - drag_route_[i - 1]).norm();
      drag_to_ = drag_route_.back();
    }
    if (s.to_path) {  // the path's point nearest the drone; with no path the hand stays
      const Eigen::Vector3d from = in.drone_position.value_or(marker_);
      drag_to_ = marker_;
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t i = 1; i < in.path.size(); ++i) {
        const Eigen::Vector3d q = geometry::project_onto_segment(from, in.path[i - 1], in.path[i]).point;
        if ((q - from).norm() < best) best = (q - from).norm(), drag_to_ = q;
      }
    }
  }
}

PersonOutput ScriptPlayer::update(const PersonInputs& in) {
  PersonOutput out;
  // The marker is the interaction cube: it appears at the drone's first known position, moves only
  // while the hand pinches it, and stays where it is let go. Nothing happens before the first odometry.
  if (!marker_known_) {
    if (!in.drone_position) return out;
    marker_ = *in.drone_position;
    marker_known_ = true;
  }
  if (!started_) {
    started_ = true;
    begin(0, in, out);
  }
  // Steps that take no time run back to back within one update.
  for (int guard = 0; guard < 1000 && index_ < script_.steps.size(); ++guard) {
    const ScriptStep& s = script_.steps[index_];
    const double elapsed = in.t_s - step_start_s_;
    bool next = false;
    switch (s.kind) {
      case ScriptStep::Kind::wait:
      case ScriptStep::Kind::disconnect: next = elapsed >= s.duration_s; break;
      case ScriptStep::Kind::grab:
        pinch_ = true;
        next = true;
        break;
      case ScriptStep::Kind::release:
        pinch_ = false;
        next = true;
        break;
      case ScriptStep::Kind::drag:
        if (!drag_route_.empty()) {
          marker_ = point_along(drag_route_, minimum_jerk(elapsed / s.duration_s) * drag_route_length_m_);
        } else {
          marker_ = drag_from_ + minimum_jerk(elapsed / s.duration_s) * (drag_to_ - drag_from_);
        }
        next = elapsed >= s.duration_s;
        break;
      case ScriptStep::Kind::goal:
      case ScriptStep::Kind::mode:
      case ScriptStep::Kind::cancel_goal:
      case ScriptStep::Kind::clear_map:
        out.actions.push_back(&s);
        next = true;
        break;
      case ScriptStep::Kind::follow_path:
        if (in.goal_reached) {
          next = true;
          break;
        }
        if (elapsed >= s.duration_s) {
          out.failure = "step " + std::to_string(index_ + 1) + " (" + s.describe() + ") timed out";
          index_ = script_.steps.size();
          break;
        }
        if (in.path.size() >= 2 && in.path != followed_path_) {
          // A new path: from where the hand is to the path's point nearest it, then along the path.
          followed_path_ = in.path;
          drag_route_ = route_along(marker_, marker_, in.path);
          follow_along_m_ = 0;
        }
        if (!drag_route_.empty()) {
          follow_along_m_ += s.speed_m_s * std::max(0.0, in.t_s - last_t_s_);
          marker_ = point_along(drag_route_, follow_along_m_);
        }
        break;
      case ScriptStep::Kind::wait_for_goal:
        if (in.goal_reached) next = true;
        else if (elapsed >= s.duration_s) {
          out.failure = "step " + std::to_string(index_ + 1) + " (" + s.describe() + ") timed out";
          index_ = script_.steps.size();
        }
        break;
    }
    if (!out.failure.empty() || !next) break;
    begin(index_ + 1, in, out);
  }
  last_t_s_ = in.t_s;
  out.marker_valid = true;
  out.marker = marker_;
  out.pinch = pinch_;
  out.done = index_ >= script_.steps.size();
  return out;
}

}  // namespace mri::sim
