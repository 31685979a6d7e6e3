// When map/local goes out: as soon as a cloud went into the map, at most rate_hz apart; when the
// drone moved more than move_m from where the last one was centred (or the map was cleared), at most
// rate_hz after the last one; and at least every keepalive_s. A move does not hold back the next
// cloud's map/local (the odometry that comes with a cloud comes first), so receivers see at most
// twice rate_hz. Time is an argument (steady s); no DDS, no clock.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace mri::mapping {

struct LocalPacerParams {
  double rate_hz = 10.0;     // at most this often
  double move_m = 0.1;       // the drone moved this far from the last map/local's centre
  double keepalive_s = 1.0;  // at least this often, changed or not
};

class LocalPacer {
 public:
  explicit LocalPacer(const LocalPacerParams& p) : p_(p) {}
  // clouds: how many clouds the map has taken so far; forced: a change that is no cloud (a clear).
  bool due(double t_s, std::uint64_t clouds, const Eigen::Vector3d& drone, bool forced = false) const {
    if (!published_) return true;
    const double period = 1.0 / p_.rate_hz;
    if (clouds != last_clouds_ && t_s - last_cloud_s_ >= period) return true;
    return t_s - last_s_ >= period && (forced || (drone - last_drone_).norm() > p_.move_m || t_s - last_s_ >= p_.keepalive_s);
  }
  void published(double t_s, std::uint64_t clouds, const Eigen::Vector3d& drone) {
    if (!published_ || clouds != last_clouds_) last_cloud_s_ = t_s;
    published_ = true;
    last_s_ = t_s;
    last_clouds_ = clouds;
    last_drone_ = drone;
  }

 private:
  LocalPacerParams p_;
  bool published_ = false;
  double last_s_ = 0, last_cloud_s_ = 0;
  std::uint64_t last_clouds_ = 0;
  Eigen::Vector3d last_drone_ = Eigen::Vector3d::Zero();
};

}  // namespace mri::mapping
