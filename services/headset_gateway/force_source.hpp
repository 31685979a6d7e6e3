// F_usr from what the headset sends: the marker (through its filter), the pinch, and the drone's state
// from odometry. Time is an argument (steady seconds); no DDS, no threads, no clock.
//
// No marker for marker_timeout_s (a link that dropped without closing, a headset that stopped
// streaming), pinched or not: no force at all, so that the admittance holds when the force's
// liveliness lease runs out. A headset streams its marker all the time it is connected.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <optional>

#include "marker_filter.hpp"

namespace mri::gateway {

struct ForceSourceParams {
  MarkerFilterParams marker_filter;
  UserForceParams user_force;
  double marker_timeout_s = 0.25;
};

// One VirtualForce's content: F_usr (zero unless pinched) and the filtered marker it came from.
struct ForceSample {
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d marker_position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d marker_velocity_m_s = Eigen::Vector3d::Zero();
  bool active = false;  // pinched
};

struct ForceTick {
  std::optional<ForceSample> sample;  // nothing to publish: no marker yet, no drone state, or stale
  bool went_stale = false;            // the marker stopped coming at this tick (once per outage)
};

class ForceSource {
 public:
  explicit ForceSource(const ForceSourceParams& params) : params_(params), filter_(params.marker_filter) {}

  // A marker position in W, measured at measured_s and received at arrival_s (both steady s).
  void marker(const Eigen::Vector3d& position_w, double measured_s, double arrival_s) {
    filter_.update(position_w, measured_s);
    marker_arrival_s_ = arrival_s;
  }
  void pinch(bool pinched) { pinch_ = pinched; }
  void drone(const Eigen::Vector3d& position_w, const Eigen::Vector3d& velocity_w) {
    drone_p_ = position_w;
    drone_v_ = velocity_w;
    have_drone_ = true;
  }
  // The last headset went: no pinch and no marker until one comes again.
  void reset() {
    pinch_ = false;
    filter_.reset();
  }

  // The force at t_s (steady s).
  ForceTick tick(double t_s);

  bool pinched() const { return pinch_; }

 private:
  ForceSourceParams params_;
  MarkerFilter filter_;
  bool pinch_ = false;
  double marker_arrival_s_ = -1e300;
  bool stale_ = false;
  Eigen::Vector3d drone_p_ = Eigen::Vector3d::Zero(), drone_v_ = Eigen::Vector3d::Zero();
  bool have_drone_ = false;
};

// When F_usr goes out: at once when a marker or a pinch arrives, at most max_rate_hz, and at
// keepalive_rate_hz while none arrives (so a marker that stops is reported stale, and the admittance's
// deadline on the force is met). Time is an argument (steady s).
class ForcePacer {
 public:
  ForcePacer(double keepalive_rate_hz, double max_rate_hz)
      : keepalive_s_(1.0 / keepalive_rate_hz), min_interval_s_(1.0 / max_rate_hz) {}
  void event() { pending_ = true; }
  bool due(double t_s) const { return t_s >= next_keepalive_s_ || (pending_ && t_s >= last_s_ + min_interval_s_); }
  void published(double t_s) {
    last_s_ = t_s;
    next_keepalive_s_ = t_s + keepalive_s_;
    pending_ = false;
  }
  // The earliest time due() can turn true without a new event.
  double next_due_s() const { return pending_ ? std::min(next_keepalive_s_, last_s_ + min_interval_s_) : next_keepalive_s_; }

 private:
  double keepalive_s_, min_interval_s_;
  double last_s_ = -1e300, next_keepalive_s_ = -1e300;
  bool pending_ = false;
};

}  // namespace mri::gateway
