// Config of the headset gateway.
#pragma once

#include <string>

#include "config/config.hpp"
#include "marker_filter.hpp"
#include "stamp_sync.hpp"

namespace mri::gateway {

struct GatewayConfig {
  std::string bind_address = "127.0.0.1";
  int port = 9090;
  std::string token;                     // non-empty: clients must present it (?token= or an auth op)
  std::size_t max_frame_bytes = 4 << 20;
  std::size_t max_points = 200000;       // spatial-mapping points per message; more are refused
  double max_messages_per_s = 200;       // per client; excess is refused with a status and counted
  std::size_t max_queue = 64;            // per client outgoing frames; the oldest is dropped beyond
  std::size_t max_queue_bytes = 32 << 20;  // per client outgoing bytes; the oldest is dropped beyond
  std::size_t max_subscriptions = 64;    // per client; more are refused
  double auth_max_skew_s = 30;           // rosauth: t within this of the gateway's clock
  double force_rate_hz = 50;             // headset/force at least this often while a marker streams
  double force_max_rate_hz = 250;        // and at each marker or pinch, at most this often
  double marker_timeout_s = 0.25;        // pinched, no marker for this long: no force (the admittance holds)
  Eigen::Vector3d sr_translation_m = Eigen::Vector3d::Zero();  // T_SR^W
  double sr_yaw_rad = 0;
  MarkerFilterParams marker_filter;
  StampSyncParams marker_stamps;         // the headset's marker stamps onto the gateway's clock
  UserForceParams user_force;
  std::string web_root;                  // served over HTTP at / when set

  void load(config::Node node);
};

}  // namespace mri::gateway
