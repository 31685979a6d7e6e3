// Config of the planning service.
#pragma once

#include "config/config.hpp"
#include "session.hpp"

namespace mri::planning {

struct PlanningConfig {
  PlannerParams planner;
  SessionParams session;
  double update_rate_hz = 10;  // how often the session looks at the drone, the map and the path
  bool unknown_is_free = false;  // false: the border of unobserved space (map/local) is kept out like occupied voxels

  void load(config::Node node);
};

}  // namespace mri::planning
