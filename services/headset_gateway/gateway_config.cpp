#include "gateway_config.hpp"

#include "config/vector3.hpp"

namespace mri::gateway {

namespace {
// A size read through the config's unsigned reader, with its range.
void read_size(config::Node& n, const std::string& key, std::size_t& v, unsigned lo, unsigned hi) {
  unsigned u = static_cast<unsigned>(v);
  n.read(key, u, lo, hi);
  v = u;
}
}  // namespace

void GatewayConfig::load(config::Node n) {
  n.read("bind_address", bind_address);
  n.read("port", port, 0, 65535);
  n.read("token", token);
  read_size(n, "max_frame_bytes", max_frame_bytes, 1024u, 64u << 20);
  read_size(n, "max_points", max_points, 1u, 10000000u);
  n.read("max_messages_per_s", max_messages_per_s, 1.0, 100000.0);
  read_size(n, "max_queue", max_queue, 1u, 100000u);
  read_size(n, "max_queue_bytes", max_queue_bytes, 65536u, 1u << 30);
  read_size(n, "max_subscriptions", max_subscriptions, 1u, 10000u);
  n.read("auth_max_skew_s", auth_max_skew_s, 0.0, 86400.0);
  n.read("force_rate_hz", force_rate_hz, 1.0, 1000.0);
  n.read("force_max_rate_hz", force_max_rate_hz, 1.0, 10000.0);
  config::require(force_max_rate_hz >= force_rate_hz, n, "force_max_rate_hz", "must be at least force_rate_hz");
  n.read("marker_timeout_s", marker_timeout_s, 0.02, 10.0);
  config::Node sr = n.child("sr_to_world");
  config::read_vector(sr, "translation_m", sr_translation_m, -1e4, 1e4);
  sr.read("yaw_rad", sr_yaw_rad, -7.0, 7.0);
  config::Node kf = n.child("marker_filter");
  kf.read("jerk_density", marker_filter.jerk_density, 1e-6, 1e6);
  kf.read("measurement_sigma_m", marker_filter.measurement_sigma_m, 1e-6, 1.0);
  kf.read("max_dt_s", marker_filter.max_dt_s, 0.01, 10.0);
  config::Node ms = n.child("marker_stamps");
  unsigned window = static_cast<unsigned>(marker_stamps.window);
  ms.read("window", window, 1u, 100000u);
  marker_stamps.window = window;
  ms.read("max_age_s", marker_stamps.max_age_s, 0.001, 10.0);
  ms.read("max_ahead_s", marker_stamps.max_ahead_s, 0.0, 10.0);
  ms.read("resync_after", marker_stamps.resync_after, 1, 100000);
  config::Node uf = n.child("user_force");
  config::read_vector(uf, "stiffness_n_m", user_force.stiffness_n_m, 0.0, 1e4);
  config::read_vector(uf, "damping_n_s_m", user_force.damping_n_s_m, 0.0, 1e4);
  uf.read("max_force_n", user_force.max_force_n, 0.0, 1e4);
  n.read("web_root", web_root);
}

}  // namespace mri::gateway
