#include "force_source.hpp"

namespace mri::gateway {

ForceTick ForceSource::tick(double t_s) {
  ForceTick out;
  const bool stale = t_s - marker_arrival_s_ > params_.marker_timeout_s;
  out.went_stale = stale && !stale_ && filter_.initialised();
  stale_ = stale;
  if (!filter_.initialised() || !have_drone_ || stale) return out;
  ForceSample s;
  s.marker_position_m = filter_.position(t_s);
  s.marker_velocity_m_s = filter_.velocity(t_s);
  s.force_n = pinch_ ? user_force(s.marker_position_m, s.marker_velocity_m_s, drone_p_, drone_v_, params_.user_force)
                     : Eigen::Vector3d::Zero();
  s.active = pinch_;
  out.sample = s;
  return out;
}

}  // namespace mri::gateway
