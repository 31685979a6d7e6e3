// Every rejection counter of the headset gateway, as it appears on `diagnostics`: the protocol's
// (rosbridge.cpp) and the messages' (the node). A client that sends garbage is answered with a status
// message and counted under one of these; nothing it sends can stop the gateway.
#pragma once

#include <optional>

#include "stamp_sync.hpp"

namespace mri::gateway::rejected {

// The rosbridge protocol.
inline constexpr const char* malformed_json = "rejected.malformed_json";
inline constexpr const char* malformed_cbor = "rejected.malformed_cbor";
inline constexpr const char* not_object = "rejected.not_object";
inline constexpr const char* oversize = "rejected.oversize";
inline constexpr const char* unknown_op = "rejected.unknown_op";
inline constexpr const char* missing_field = "rejected.missing_field";
inline constexpr const char* wrong_type = "rejected.wrong_type";
inline constexpr const char* out_of_range = "rejected.out_of_range";
inline constexpr const char* compression = "rejected.compression";
inline constexpr const char* fragments = "rejected.fragments";
inline constexpr const char* rate_limited = "rejected.rate_limited";
// The session.
inline constexpr const char* unauthenticated = "rejected.unauthenticated";
inline constexpr const char* bad_token = "rejected.bad_token";
inline constexpr const char* unknown_topic = "rejected.unknown_topic";
inline constexpr const char* unknown_service = "rejected.unknown_service";
inline constexpr const char* too_many_subscriptions = "rejected.too_many_subscriptions";
// The headset's messages.
inline constexpr const char* bad_marker = "rejected.bad_marker";
inline constexpr const char* marker_stale = "rejected.marker_stale";
inline constexpr const char* marker_ahead = "rejected.marker_ahead";
inline constexpr const char* marker_out_of_order = "rejected.marker_out_of_order";
inline constexpr const char* bad_pinch = "rejected.bad_pinch";
inline constexpr const char* bad_goal = "rejected.bad_goal";
inline constexpr const char* bad_mode = "rejected.bad_mode";
inline constexpr const char* bad_pose = "rejected.bad_pose";
inline constexpr const char* bad_colocalization = "rejected.bad_colocalization";
inline constexpr const char* bad_points = "rejected.bad_points";
// The pipeline's messages on their way out.
inline constexpr const char* odometry_nonfinite = "rejected.odometry_nonfinite";
inline constexpr const char* odometry_bad_quaternion = "rejected.odometry_bad_quaternion";
inline constexpr const char* voxels_layout = "rejected.voxels_layout";

inline constexpr const char* all[] = {
    malformed_json, malformed_cbor,  not_object,          oversize,        unknown_op,       missing_field,
    wrong_type,     out_of_range,    compression,         fragments,       rate_limited,     unauthenticated,
    bad_token,      unknown_topic,   unknown_service,     too_many_subscriptions, bad_marker, marker_stale,
    marker_ahead,   marker_out_of_order, bad_pinch,       bad_goal,        bad_mode,         bad_pose,
    bad_colocalization, bad_points,  odometry_nonfinite,  odometry_bad_quaternion, voxels_layout};

// Why a marker is refused by its stamp's verdict, for the counter and the client's status message;
// nothing for a marker that is taken (stamped or not).
struct MarkerRefusal {
  const char* counter;
  const char* message;
};
inline std::optional<MarkerRefusal> marker_refusal(StampVerdict v) {
  switch (v) {
    case StampVerdict::stale:
      return MarkerRefusal{marker_stale, "marker refused: its header.stamp is too old (delayed beyond marker_stamps.max_age_s)"};
    case StampVerdict::ahead:
      return MarkerRefusal{marker_ahead, "marker refused: its header.stamp is ahead of the gateway's clock"};
    case StampVerdict::out_of_order:
      return MarkerRefusal{marker_out_of_order, "marker refused: its header.stamp is before the previous marker's"};
    case StampVerdict::accepted:
    case StampVerdict::unstamped:
      return std::nullopt;
  }
  return std::nullopt;
}

}  // namespace mri::gateway::rejected
