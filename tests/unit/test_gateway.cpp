// The headset gateway's algorithms: the marker's Kalman filter, the user force law, headset frames.
#include <gtest/gtest.h>

#include <random>
#include <set>
#include <string>

#include "frames.hpp"
#include "marker_filter.hpp"
#include "rejections.hpp"

using namespace mri::gateway;
using Eigen::Vector3d;

TEST(MarkerFilter, FirstMeasurementInitialisesAtRest) {
  MarkerFilter f;
  EXPECT_FALSE(f.initialised());
  f.update(Vector3d(1, 2, 3), 10.0);
  EXPECT_TRUE(f.initialised());
  EXPECT_TRUE(f.position(10.0).isApprox(Vector3d(1, 2, 3)));
  EXPECT_EQ(f.velocity(10.0).norm(), 0.0);
}

TEST(MarkerFilter, TracksAConstantAccelerationExactlyWithoutNoise) {
  MarkerFilterParams p;
  p.measurement_sigma_m = 1e-4;
  MarkerFilter f(p);
  // p(t) = 0.5 + 0.3 t + 0.5 * 0.4 t^2 along x, sampled at 60 Hz (a headset's rate).
  auto truth = [](double t) { return Vector3d(0.5 + 0.3 * t + 0.2 * t * t, -0.1 * t, 1.0); };
  for (int i = 0; i <= 180; ++i) f.update(truth(i / 60.0), i / 60.0);
  EXPECT_NEAR(f.position(3.0).x(), truth(3.0).x(), 1e-3);
  EXPECT_NEAR(f.velocity(3.0).x(), 0.3 + 0.4 * 3.0, 0.02);  // v = 0.3 + a t
  EXPECT_NEAR(f.velocity(3.0).y(), -0.1, 0.02);
  // Prediction between measurements follows the model: 0.1 s ahead.
  EXPECT_NEAR(f.position(3.1).x(), truth(3.1).x(), 5e-3);
}

TEST(MarkerFilter, SmoothsNoiseBelowTheMeasurementNoise) {
  MarkerFilterParams p;
  p.measurement_sigma_m = 0.01;
  p.jerk_density = 1.0;
  MarkerFilter f(p);
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 0.01);
  double err2 = 0, raw2 = 0;
  int count = 0;
  for (int i = 0; i <= 600; ++i) {
    const double t = i / 60.0;
    const Vector3d truth(0.2 * t, 0, 1);
    const Vector3d z = truth + Vector3d(n(rng), n(rng), n(rng));
    f.update(z, t);
    if (i > 120) {
      err2 += (f.position(t) - truth).squaredNorm();
      raw2 += (z - truth).squaredNorm();
      ++count;
    }
  }
  EXPECT_LT(std::sqrt(err2 / count), 0.6 * std::sqrt(raw2 / count));
  EXPECT_LT(f.position_variance(), 0.01 * 0.01);
}

TEST(MarkerFilter, ALongGapRestartsAtTheMeasurement) {
  MarkerFilter f;
  f.update(Vector3d(0, 0, 0), 0.0);
  f.update(Vector3d(0.1, 0, 0), 0.1);
  f.update(Vector3d(5, 5, 5), 2.0);  // 1.9 s later: a new grab, not a 50 m/s flick
  EXPECT_TRUE(f.position(2.0).isApprox(Vector3d(5, 5, 5)));
  EXPECT_EQ(f.velocity(2.0).norm(), 0.0);
}

TEST(UserForce, PullsTheDroneTowardTheMarker) {
  UserForceParams k;
  k.stiffness_n_m = Vector3d(30, 30, 30);
  k.damping_n_s_m = Vector3d(8, 8, 8);
  k.max_force_n = 40;
  // Marker 0.5 m ahead in x, moving at 0.2 m/s; the drone at rest: F = 30 * 0.5 + 8 * 0.2 = 16.6 N.
  const Vector3d f = user_force(Vector3d(1.5, 0, 1), Vector3d(0.2, 0, 0), Vector3d(1.0, 0, 1), Vector3d::Zero(), k);
  EXPECT_NEAR(f.x(), 16.6, 1e-12);
  EXPECT_NEAR(f.y(), 0.0, 1e-12);
  // The drone moving faster than the marker is braked: K_d (v_u - v) < 0.
  EXPECT_LT(user_force(Vector3d(1, 0, 1), Vector3d::Zero(), Vector3d(1, 0, 1), Vector3d(0.5, 0, 0), k).x(), 0.0);
  // Saturation keeps the direction.
  const Vector3d big = user_force(Vector3d(10, 10, 1), Vector3d::Zero(), Vector3d(0, 0, 1), Vector3d::Zero(), k);
  EXPECT_NEAR(big.norm(), 40.0, 1e-9);
  EXPECT_NEAR(big.x(), big.y(), 1e-9);
}

TEST(Frames, UnityAxesBecomeRightHandedZUp) {
  // Unity: x right, y up, z forward. SR: x forward, y left, z up.
  EXPECT_TRUE(unity_to_sr(Vector3d(0, 0, 1)).isApprox(Vector3d(1, 0, 0)));   // forward
  EXPECT_TRUE(unity_to_sr(Vector3d(1, 0, 0)).isApprox(Vector3d(0, -1, 0)));  // right
  EXPECT_TRUE(unity_to_sr(Vector3d(0, 1, 0)).isApprox(Vector3d(0, 0, 1)));   // up
  EXPECT_TRUE(sr_to_unity(unity_to_sr(Vector3d(0.3, -1.2, 2.5))).isApprox(Vector3d(0.3, -1.2, 2.5)));
}

TEST(Frames, AUnityTurnToTheRightIsANegativeYawInSr) {
  // Unity's +90 deg about its up axis turns forward (+z) to the right (+x).
  const Eigen::Quaterniond qu(std::cos(M_PI / 4), 0, std::sin(M_PI / 4), 0);
  const Eigen::Quaterniond qs = unity_to_sr(qu);
  const Vector3d forward_sr = qs * Vector3d(1, 0, 0);
  EXPECT_TRUE(forward_sr.isApprox(unity_to_sr(Vector3d(1, 0, 0)), 1e-12));  // SR "right" = -y
  // Any rotation: rotating a Unity vector then converting equals converting then rotating.
  const Eigen::Quaterniond any(Eigen::AngleAxisd(0.7, Vector3d(0.3, -0.5, 0.8).normalized()));
  const Vector3d u(0.2, 1.1, -0.4);
  EXPECT_TRUE(unity_to_sr(Vector3d(any * u)).isApprox(unity_to_sr(any) * unity_to_sr(u), 1e-12));
}

#include "rosbridge.hpp"

TEST(Rosbridge, ParsesEveryOpAndRefusesWhatIsWrong) {
  ProtocolError e;
  auto op = parse_op(R"({"op":"subscribe","topic":"/a","type":"nav_msgs/Odometry","throttle_rate":100,"queue_length":2,"id":"s1"})", 1000, e);
  ASSERT_TRUE(op.has_value());
  EXPECT_EQ(op->op, "subscribe");
  EXPECT_EQ(op->throttle_rate_ms, 100);
  EXPECT_EQ(op->queue_length, 2);
  EXPECT_EQ(op->id, "s1");
  op = parse_op(R"({"op":"publish","topic":"/a","msg":{"data":true}})", 1000, e);
  ASSERT_TRUE(op.has_value());
  EXPECT_TRUE(op->msg["data"].get<bool>());
  struct Case {
    const char* text;
    const char* counter;
  };
  for (const Case& c : {Case{"{oops", "rejected.malformed_json"}, Case{"42", "rejected.not_object"},
                        Case{R"({"topic":"/a"})", "rejected.missing_field"}, Case{R"({"op":1})", "rejected.wrong_type"},
                        Case{R"({"op":"dance"})", "rejected.unknown_op"},
                        Case{R"({"op":"publish","topic":"/a"})", "rejected.wrong_type"},
                        Case{R"({"op":"subscribe","topic":"/a","throttle_rate":"fast"})", "rejected.wrong_type"},
                        Case{R"({"op":"advertise","topic":"/a"})", "rejected.missing_field"}}) {
    ProtocolError err;
    EXPECT_FALSE(parse_op(c.text, 1000, err).has_value()) << c.text;
    EXPECT_EQ(err.counter, c.counter) << c.text;
    EXPECT_FALSE(err.message.empty());
  }
  ProtocolError big;
  EXPECT_FALSE(parse_op(std::string(2000, ' '), 1000, big).has_value());
  EXPECT_EQ(big.counter, "rejected.oversize");
}

TEST(Rosbridge, Base64RoundTripsAndRejectsGarbage) {
  for (const std::string s : {"", "a", "ab", "abc", "abcd", "hello world!"}) {
    const auto enc = base64_encode(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
    std::vector<std::uint8_t> dec;
    ASSERT_TRUE(base64_decode(enc, dec)) << enc;
    EXPECT_EQ(std::string(dec.begin(), dec.end()), s);
  }
  EXPECT_EQ(base64_encode(reinterpret_cast<const std::uint8_t*>("Man"), 3), "TWFu");
  std::vector<std::uint8_t> out;
  EXPECT_FALSE(base64_decode("abc", out));    // not a multiple of 4
  EXPECT_FALSE(base64_decode("ab!d", out));   // not in the alphabet
  EXPECT_FALSE(base64_decode("a=bc", out));   // padding in the middle
}

TEST(Rosbridge, RateLimiterAllowsTheRateAndBursts) {
  RateLimiter r(10, 5);
  int allowed = 0;
  for (int i = 0; i < 20; ++i) allowed += r.allow(0.0);
  EXPECT_EQ(allowed, 5);  // the burst
  allowed = 0;
  for (int i = 1; i <= 100; ++i) allowed += r.allow(i * 0.01);  // 1 s at 100 messages/s
  EXPECT_NEAR(allowed, 10, 1);
}

#include "headset_messages.hpp"

namespace {
std::string b64(const std::vector<float>& v) {
  return mri::gateway::base64_encode(reinterpret_cast<const std::uint8_t*>(v.data()), v.size() * sizeof(float));
}
}  // namespace

TEST(HeadsetMessages, PosesAndModes) {
  using mri::gateway::Json;
  std::string err;
  Eigen::Vector3d p;
  EXPECT_TRUE(mri::gateway::decode_position(Json::parse(R"({"pose":{"position":{"x":1,"y":2,"z":3}}})"), p, err));
  EXPECT_EQ(p, Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(mri::gateway::decode_position(Json::parse(R"({"pose":{"position":{"x":1,"y":"2","z":3}}})"), p, err));
  EXPECT_FALSE(mri::gateway::decode_position(Json::parse(R"([1, 2])"), p, err));
  EXPECT_EQ(err, "'pose.position' is required");
  Eigen::Quaterniond q;
  bool present = true;
  EXPECT_TRUE(mri::gateway::decode_orientation(Json::parse(R"({"pose":{"position":{}}})"), q, present, err));
  EXPECT_FALSE(present);
  EXPECT_FALSE(mri::gateway::decode_orientation(Json::parse(R"({"pose":{"orientation":{"x":0,"y":0,"z":0,"w":0}}})"), q, present, err));
  EXPECT_EQ(err, "the orientation is not a unit quaternion");
  EXPECT_TRUE(mri::gateway::decode_orientation(Json::parse(R"({"pose":{"orientation":{"x":0,"y":0,"z":0,"w":1.005}}})"), q, present, err));
  EXPECT_NEAR(q.norm(), 1.0, 1e-12);
  std::uint8_t mode = 9, fn = 9;
  EXPECT_TRUE(mri::gateway::decode_mode(Json::parse(R"({"mode":1,"damping_function":2})"), mode, fn, err));
  EXPECT_EQ(mode, 1);
  EXPECT_EQ(fn, 2);
  EXPECT_FALSE(mri::gateway::decode_mode(Json::parse(R"({"mode":0.5})"), mode, fn, err));
  // No damping function: the admittance keeps its configured one (255), never a silent linear.
  EXPECT_TRUE(mri::gateway::decode_mode(Json::parse(R"({"mode":1})"), mode, fn, err));
  EXPECT_EQ(fn, 255);
  EXPECT_FALSE(mri::gateway::decode_mode(Json::parse(R"({"mode":1,"damping_function":3})"), mode, fn, err));
  EXPECT_EQ(mri::gateway::frame_id(Json::parse(R"({"header":{"frame_id":"unity"}})")), "unity");
  EXPECT_EQ(mri::gateway::frame_id(Json::parse(R"({"header":{"frame_id":7}})")), "");
}

TEST(HeadsetMessages, PointsAreCheckedBeforeAnyByteIsRead) {
  using mri::gateway::Json;
  std::string err;
  std::vector<Eigen::Vector3f> pts;
  // Two points of 16 bytes (x, y, z and one more float).
  Json m = {{"width", 2}, {"height", 1}, {"point_step", 16}, {"data", b64({1, 2, 3, 0, 4, 5, 6, 0})}};
  ASSERT_TRUE(mri::gateway::decode_points(m, 100, pts, err)) << err;
  ASSERT_EQ(pts.size(), 2u);
  EXPECT_EQ(pts[1], Eigen::Vector3f(4, 5, 6));
  // Sizes that disagree with the data, fractional or huge sizes, too many points, bad base64.
  m["width"] = 3;
  EXPECT_FALSE(mri::gateway::decode_points(m, 100, pts, err));
  EXPECT_EQ(err, "data size 32 does not match width * height * point_step = 48 (x, y, z float32 first)");
  m["width"] = 1.5;
  EXPECT_FALSE(mri::gateway::decode_points(m, 100, pts, err));
  m["width"] = 1e30;  // would overflow any size computation
  EXPECT_FALSE(mri::gateway::decode_points(m, 100, pts, err));
  m["width"] = 4294967296.0;
  m["height"] = 4294967296.0;  // 2^64 points: wraps to 0 in size_t, must not pass for empty data
  m["data"] = "";
  EXPECT_FALSE(mri::gateway::decode_points(m, 100, pts, err));
  m["width"] = 200;
  m["height"] = 1;
  EXPECT_FALSE(mri::gateway::decode_points(m, 100, pts, err));
  EXPECT_EQ(err, "more than 100 points");
  m["width"] = 2;
  m["point_step"] = 8;  // shorter than x, y, z
  EXPECT_FALSE(mri::gateway::decode_points(m, 100, pts, err));
  m["point_step"] = 16;
  m["data"] = "@@@@";
  EXPECT_FALSE(mri::gateway::decode_points(m, 100, pts, err));
  EXPECT_EQ(err, "'data' is not valid base64");
  EXPECT_TRUE(pts.empty());
}

TEST(HeadsetMessages, StampsInRos2AndRos1SpellingsAndNothingElse) {
  using mri::gateway::Json;
  std::string err;
  std::int64_t ns = -1;
  EXPECT_TRUE(mri::gateway::decode_stamp(Json::parse(R"({"header":{"stamp":{"sec":12,"nanosec":345}}})"), ns, err));
  EXPECT_EQ(ns, 12000000345);
  EXPECT_TRUE(mri::gateway::decode_stamp(Json::parse(R"({"header":{"stamp":{"secs":2,"nsecs":5}}})"), ns, err));
  EXPECT_EQ(ns, 2000000005);
  EXPECT_TRUE(mri::gateway::decode_stamp(Json::parse(R"({"header":{"frame_id":"sr"}})"), ns, err));
  EXPECT_EQ(ns, 0);  // none: taken at arrival
  EXPECT_FALSE(mri::gateway::decode_stamp(Json::parse(R"({"header":{"stamp":{"sec":1,"nanosec":1000000000}}})"), ns, err));
  EXPECT_FALSE(mri::gateway::decode_stamp(Json::parse(R"({"header":{"stamp":{"sec":-1}}})"), ns, err));
  EXPECT_FALSE(mri::gateway::decode_stamp(Json::parse(R"({"header":{"stamp":{"sec":1.5}}})"), ns, err));
  EXPECT_FALSE(mri::gateway::decode_stamp(Json::parse(R"({"header":{"stamp":7}})"), ns, err));
}

#include "stamp_sync.hpp"

namespace {
constexpr std::int64_t kMs = 1000000;
}

// The headset's clock runs 1000 s behind the gateway's; deliveries take 5 ms at best. Worked by hand:
// offset = min(arrival - stamp) = 1000 s + 5 ms, so a marker stamped at t arrives whenever and is
// taken at t + 1000.005 s.
TEST(StampSync, AMarkerIsTakenWhenItWasMeasuredNotWhenItArrived) {
  mri::gateway::StampSync sync;
  std::int64_t at = 0;
  const std::int64_t skew = 1000000 * kMs;
  using V = mri::gateway::StampVerdict;
  EXPECT_EQ(sync.map(100 * kMs, 100 * kMs + skew + 20 * kMs, at), V::accepted);  // the first: 20 ms late
  EXPECT_EQ(at, 100 * kMs + skew + 20 * kMs);
  EXPECT_EQ(sync.map(116 * kMs, 116 * kMs + skew + 5 * kMs, at), V::accepted);  // the fastest so far
  EXPECT_EQ(sync.offset_ns(), skew + 5 * kMs);
  EXPECT_EQ(at, 116 * kMs + skew + 5 * kMs);
  // Jitter: stamped 16 ms apart, arriving 1 ms and 60 ms late; the filter sees them 16 ms apart.
  std::int64_t a = 0, b = 0;
  EXPECT_EQ(sync.map(132 * kMs, 132 * kMs + skew + 60 * kMs, a), V::accepted);
  EXPECT_EQ(sync.map(148 * kMs, 148 * kMs + skew + 6 * kMs, b), V::accepted);
  EXPECT_EQ(b - a, 16 * kMs);
  // Delayed by 300 ms beyond the fastest: stale, refused. An older stamp than the last one: out of order.
  EXPECT_EQ(sync.map(164 * kMs, 164 * kMs + skew + 305 * kMs, at), V::stale);
  EXPECT_EQ(sync.map(140 * kMs, 170 * kMs + skew, at), V::out_of_order);
  // "Arrived before it was stamped" by 100 ms (> max_ahead_s 50 ms): refused.
  EXPECT_EQ(sync.map(400 * kMs, 400 * kMs + skew - 95 * kMs, at), V::ahead);
  // No stamp: taken at arrival.
  EXPECT_EQ(sync.map(0, 777, at), V::unstamped);
  EXPECT_EQ(at, 777);
}

TEST(StampSync, AClockThatSteppedIsFollowedAfterResyncAfterRefusals) {
  mri::gateway::StampSyncParams p;
  p.resync_after = 3;
  mri::gateway::StampSync sync(p);
  std::int64_t at = 0;
  using V = mri::gateway::StampVerdict;
  for (int i = 0; i < 5; ++i) ASSERT_EQ(sync.map((10 + i) * kMs, (10 + i) * kMs + 2 * kMs, at), V::accepted);
  // The headset's clock steps 10 s forward: each marker now looks 10 s ahead.
  const std::int64_t step = 10000 * kMs;
  EXPECT_EQ(sync.map(20 * kMs + step, 22 * kMs, at), V::ahead);
  EXPECT_EQ(sync.map(36 * kMs + step, 38 * kMs, at), V::ahead);
  EXPECT_EQ(sync.resyncs(), 0);
  EXPECT_EQ(sync.map(52 * kMs + step, 54 * kMs, at), V::accepted);  // the third in a row: synchronised again
  EXPECT_EQ(sync.resyncs(), 1);
  EXPECT_EQ(at, 54 * kMs);
  EXPECT_EQ(sync.map(68 * kMs + step, 71 * kMs, at), V::accepted);
  EXPECT_EQ(at, 68 * kMs + step + (54 * kMs - 52 * kMs - step));
}

#include "auth.hpp"
#include "subscriptions.hpp"
#include "voxel_delta.hpp"

TEST(Rosbridge, TypeNamesAreReadInBothSpellings) {
  EXPECT_EQ(ros2_type("nav_msgs/Odometry"), "nav_msgs/msg/Odometry");
  EXPECT_EQ(ros2_type("nav_msgs/msg/Odometry"), "nav_msgs/msg/Odometry");
  EXPECT_EQ(ros2_type("rosapi/Topics", "srv"), "rosapi/srv/Topics");
  ProtocolError e;
  auto a = parse_op(R"({"op":"subscribe","topic":"/a","type":"geometry_msgs/PoseStamped"})", 1000, e);
  auto b = parse_op(R"({"op":"subscribe","topic":"/a","type":"geometry_msgs/msg/PoseStamped"})", 1000, e);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->type, b->type);
}

TEST(Rosbridge, TheNewerOpsAndOptionsAreParsed) {
  ProtocolError e;
  auto sub = parse_op(R"({"op":"subscribe","topic":"/a","compression":"cbor-raw","fragment_size":100,"queue_length":3,"id":7})", 1000, e);
  ASSERT_TRUE(sub.has_value()) << e.message;
  EXPECT_EQ(sub->compression, Compression::cbor_raw);
  EXPECT_EQ(sub->fragment_size, 100u);
  EXPECT_EQ(sub->queue_length, 3);
  EXPECT_EQ(sub->id, "7");
  EXPECT_TRUE(sub->id_json.is_number_integer());  // a number id is echoed as a number
  EXPECT_EQ(status_message("error", "x", sub->id_json), R"({"id":7,"level":"error","msg":"x","op":"status"})");
  auto level = parse_op(R"({"op":"set_level","level":"warning"})", 1000, e);
  ASSERT_TRUE(level.has_value());
  EXPECT_EQ(status_level(level->level), 2);
  auto adv = parse_op(R"({"op":"advertise","topic":"/a","type":"std_msgs/Bool","latch":true})", 1000, e);
  ASSERT_TRUE(adv.has_value());
  EXPECT_TRUE(adv->latch);
  auto frag = parse_op(R"({"op":"fragment","id":"m1","data":"{\"op\"","num":0,"total":2})", 1000, e);
  ASSERT_TRUE(frag.has_value());
  EXPECT_EQ(frag->total, 2);
  auto rosauth = parse_op(R"({"op":"auth","mac":"ab","client":"c","dest":"d","rand":"r","t":{"secs":10,"nsecs":5},"level":"user","end":20})", 1000, e);
  ASSERT_TRUE(rosauth.has_value()) << e.message;
  EXPECT_EQ(rosauth->mac, "ab");
  EXPECT_DOUBLE_EQ(rosauth->end_s, 20);
  EXPECT_NEAR(rosauth->t_s, 10, 1e-6);
  for (const char* bad : {R"({"op":"subscribe","topic":"/a","compression":"png"})", R"({"op":"set_level","level":"loud"})",
                          R"({"op":"fragment","id":"m","data":"x","num":2,"total":2})", R"({"op":"fragment","data":"x","num":0,"total":1})",
                          R"({"op":"subscribe","topic":"/a","fragment_size":0})", R"({"op":"auth","mac":"ab"})"}) {
    ProtocolError err;
    EXPECT_FALSE(parse_op(bad, 1000, err).has_value()) << bad;
    EXPECT_FALSE(err.counter.empty()) << bad;
  }
}

TEST(Rosbridge, FragmentsReassembleInAnyOrderWithinTheirLimits) {
  const std::string text = R"({"op":"publish","topic":"/a","msg":{"data":"0123456789abcdefghij"}})";
  auto parts = fragment(text, 10, "m1");
  ASSERT_EQ(parts.size(), (text.size() + 9) / 10);
  EXPECT_EQ(fragment(text, 1000, "m1"), std::vector<std::string>{text});
  std::reverse(parts.begin(), parts.end());
  Defragmenter d(1000);
  std::string out;
  ProtocolError e;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    auto op = parse_op(parts[i], 1000, e);
    ASSERT_TRUE(op.has_value());
    const auto r = d.add(*op, 1.0, out, e);
    EXPECT_EQ(r, i + 1 < parts.size() ? Defragmenter::Result::incomplete : Defragmenter::Result::complete);
  }
  EXPECT_EQ(out, text);
  EXPECT_EQ(d.bytes(), 0u);
  // Beyond the byte limit: refused, and nothing kept.
  Defragmenter small(15);
  ClientOp f;
  f.op = "fragment";
  f.id = "big";
  f.total = 3;
  f.data = std::string(10, 'x');
  EXPECT_EQ(small.add(f, 0, out, e), Defragmenter::Result::incomplete);
  f.num = 1;
  EXPECT_EQ(small.add(f, 0, out, e), Defragmenter::Result::refused);
  EXPECT_EQ(small.bytes(), 0u);
  // A message that never completes is dropped after the timeout, freeing its bytes.
  Defragmenter slow(1000, 8, 5.0);
  f.num = 0;
  EXPECT_EQ(slow.add(f, 0, out, e), Defragmenter::Result::incomplete);
  EXPECT_EQ(slow.bytes(), 10u);
  ClientOp g = f;
  g.id = "other";
  g.total = 1;
  EXPECT_EQ(slow.add(g, 6.0, out, e), Defragmenter::Result::complete);
  EXPECT_EQ(slow.bytes(), 0u);
}

TEST(Auth, TheQueryIsParsedAndPercentDecodedAndOnlyTheExactTokenPasses) {
  const std::string token = "a+b/c=d";
  EXPECT_TRUE(query_authenticates("/?token=a+b/c=d", token));
  EXPECT_TRUE(query_authenticates("/?token=a%2Bb%2Fc%3Dd", token));  // encodeURIComponent's form
  EXPECT_TRUE(query_authenticates("/?x=1&token=a%2bb%2fc%3dd&y", token));
  for (const char* miss : {"/", "/?token=", "/?token=a+b/c=dabc", "/?notoken=a+b/c=d", "/?token=a+b/c=", "/?tokens=a+b/c=d",
                           "/?token=A+b/c=d", "/?token=a%2Bb%2Fc%3Dd%00", "/?token=a%2", "/?x=a+b/c=d"})
    EXPECT_FALSE(query_authenticates(miss, token)) << miss;
  EXPECT_TRUE(query_authenticates("/?anything", ""));  // no token configured
  std::map<std::string, std::string> q;
  EXPECT_FALSE(parse_query("/?a=%zz", q));
  ASSERT_TRUE(parse_query("/p?a=1&a=2&b=%41", q));
  EXPECT_EQ(q["a"], "1");
  EXPECT_EQ(q["b"], "A");
  EXPECT_TRUE(constant_time_equal("abc", "abc"));
  EXPECT_FALSE(constant_time_equal("abc", "abd"));
  EXPECT_FALSE(constant_time_equal("abc", "abcd"));
  EXPECT_FALSE(constant_time_equal("", "a"));
}

TEST(Auth, RosauthMacsAreCheckedAsRosauthMakesThem) {
  // FIPS 180-2's example.
  EXPECT_EQ(sha512_hex("abc"),
            "ddaf35a193617abacc417349ae20413112e6fa4e89a97ea20a9eeee64b55d39a2192992a274fc1a836ba3c23a3feebbd454d4423643ce80e2a9ac94fa54ca49f");
  ClientOp op;
  op.client = "10.0.0.5";
  op.dest = "10.0.0.1";
  op.rand = "r4nd";
  op.auth_level = "admin";
  op.t_s = 1000.25;
  op.end_s = 2000;
  op.mac = sha512_hex(std::string("s3cret") + "10.0.0.5" + "10.0.0.1" + "r4nd" + "1000" + "admin" + "2000");
  std::string why;
  EXPECT_TRUE(rosauth_valid(op, "s3cret", 1010, 30, why)) << why;
  EXPECT_FALSE(rosauth_valid(op, "s3cre7", 1010, 30, why));
  EXPECT_EQ(why, "the MAC does not match");
  EXPECT_FALSE(rosauth_valid(op, "s3cret", 1100, 30, why));  // t too far from now
  EXPECT_FALSE(rosauth_valid(op, "s3cret", 2001, 5000, why));  // end passed
  ClientOp tampered = op;
  tampered.auth_level = "user";
  EXPECT_FALSE(rosauth_valid(tampered, "s3cret", 1010, 30, why));
  EXPECT_FALSE(rosauth_valid(op, "", 1010, 30, why));  // no token configured: nothing to check against
}

TEST(Subscriptions, TwoIdsOnOneTopicShareAStreamAndEndApart) {
  struct None {};
  Subscriptions<None> subs(3);
  bool created = false;
  SubscribeOptions a;
  a.sid = "a";
  a.throttle_s = 0.5;
  a.queue_length = 4;
  SubscribeOptions b;
  b.sid = "b";
  b.throttle_s = 0.1;
  b.queue_length = 2;
  b.compression = Compression::cbor;
  b.fragment_size = 500;
  ASSERT_NE(subs.subscribe(1, "/t", a, created), nullptr);
  EXPECT_TRUE(created);
  Stream<None>* s = subs.subscribe(1, "/t", b, created);
  ASSERT_NE(s, nullptr);
  EXPECT_FALSE(created);  // one stream: each message reaches the client once
  EXPECT_EQ(subs.streams(), 1u);
  EXPECT_DOUBLE_EQ(s->params.throttle_s, 0.1);
  EXPECT_EQ(s->params.queue_length, 2);
  EXPECT_EQ(s->params.compression, Compression::cbor);
  EXPECT_EQ(s->params.fragment_size, 500u);
  EXPECT_EQ(subs.counts("/t").world, 1);
  EXPECT_EQ(subs.unsubscribe(1, "/t", "b"), 1u);
  ASSERT_EQ(subs.of_topic("/t").size(), 1u);  // a goes on, with its own options again
  EXPECT_DOUBLE_EQ(subs.of_topic("/t")[0]->params.throttle_s, 0.5);
  EXPECT_EQ(subs.of_topic("/t")[0]->params.compression, Compression::none);
  // Another client, and SR, are streams of their own; the limit counts subscriptions per client.
  SubscribeOptions sr = a;
  sr.in_sr = true;
  ASSERT_NE(subs.subscribe(2, "/t", a, created), nullptr);
  ASSERT_NE(subs.subscribe(2, "/t", sr, created), nullptr);
  EXPECT_EQ(subs.counts("/t").world, 2);
  EXPECT_EQ(subs.counts("/t").sr, 1);
  SubscribeOptions c = a;
  c.sid = "c";
  ASSERT_NE(subs.subscribe(2, "/u", c, created), nullptr);
  c.sid = "d";
  EXPECT_EQ(subs.subscribe(2, "/u", c, created), nullptr);  // a fourth for client 2
  EXPECT_NE(subs.subscribe(2, "/u", SubscribeOptions{"c"}, created), nullptr);  // replacing one is not a new one
  EXPECT_EQ(subs.unsubscribe(2, "/t", ""), 2u);  // no id: all of the client's on the topic, both frames
  subs.remove_client(1);
  EXPECT_EQ(subs.counts("/t").world + subs.counts("/t").sr, 0);
  EXPECT_EQ(subs.count(2), 1u);
}

TEST(Subscriptions, ThrottleAndQueueFollowRosbridge) {
  StreamParams p;
  EXPECT_EQ(admit(p, 0.0, 0.0), Admit::send);  // no throttle: everything
  p.throttle_s = 0.1;
  EXPECT_EQ(admit(p, 1.0, 1.05), Admit::drop);  // throttled, no queue: dropped
  EXPECT_EQ(admit(p, 1.0, 1.1), Admit::send);
  p.queue_length = 2;
  EXPECT_EQ(admit(p, 1.0, 1.05), Admit::queue);  // throttled with a queue: kept for later
}

TEST(Subscriptions, AThrottledStreamHoldsTheNewestQueueLengthMessagesAndSendsThemInTurn) {
  StreamParams p;
  p.throttle_s = 0.1;
  p.queue_length = 2;
  HeldBack<int> h;
  double last = -1e18;
  EXPECT_EQ(h.due_s(p, last), std::numeric_limits<double>::infinity());
  EXPECT_TRUE(h.offer(p, last, 0.0, 1));  // the first goes at once
  last = 0.0;
  EXPECT_FALSE(h.offer(p, last, 0.02, 2));
  EXPECT_FALSE(h.offer(p, last, 0.04, 3));
  EXPECT_FALSE(h.offer(p, last, 0.06, 4));  // the queue holds 2: message 2 is dropped
  EXPECT_EQ(h.size(), 2u);
  EXPECT_DOUBLE_EQ(h.due_s(p, last), 0.1);
  EXPECT_FALSE(h.take(p, last, 0.09));  // not yet
  EXPECT_EQ(h.take(p, last, 0.1), 3);
  last = 0.1;
  // While messages are held, a new one queues behind them even when the throttle would allow it.
  EXPECT_FALSE(h.offer(p, last, 0.25, 5));
  EXPECT_EQ(h.take(p, last, 0.25), 4);
  last = 0.25;
  EXPECT_EQ(h.take(p, last, 0.36), 5);
  EXPECT_EQ(h.size(), 0u);
  // No queue: a throttled message is dropped, and nothing is held.
  p.queue_length = 0;
  EXPECT_FALSE(h.offer(p, 0.36, 0.4, 6));
  EXPECT_EQ(h.size(), 0u);
}

TEST(VoxelDelta, AFrameTheClientNeverGotIsCarriedByTheNext) {
  auto vox = [](float x, std::uint32_t src) { return Voxel{voxel_key(x, 0, 0), x, 0, 0, src}; };
  VoxelDelta d;
  auto f1 = d.next({vox(1, 1), vox(2, 1)}, false);
  EXPECT_EQ(f1.voxels.size(), 2u);  // the first frame is the whole set
  EXPECT_TRUE(d.next({vox(1, 1), vox(2, 1)}, false).voxels.empty());  // nothing changed
  auto f2 = d.next({vox(1, 3), vox(3, 1)}, false);  // 1 changed, 3 added, 2 removed
  EXPECT_EQ(f2.changed, 2u);
  ASSERT_EQ(f2.voxels.size(), 3u);
  EXPECT_EQ(f2.voxels[2].source, 0u);
  EXPECT_FLOAT_EQ(f2.voxels[2].x, 2.0f);
  d.lost(f2);  // f2 never reached the client: it still holds 1 (source 1) and 2
  auto f3 = d.next({vox(1, 3), vox(3, 1)}, false);
  EXPECT_EQ(f3.changed, 2u);  // 1 and 3 again
  ASSERT_EQ(f3.voxels.size(), 3u);
  EXPECT_FLOAT_EQ(f3.voxels[2].x, 2.0f);  // and 2's removal again
  EXPECT_TRUE(d.next({vox(1, 3), vox(3, 1)}, false).voxels.empty());
  // A lost removal of a voxel that is back is not sent as a removal.
  auto f4 = d.next({vox(1, 3)}, false);
  d.lost(f4);
  auto f5 = d.next({vox(1, 3), vox(3, 2)}, false);
  ASSERT_EQ(f5.voxels.size(), 1u);
  EXPECT_EQ(f5.voxels[0].source, 2u);
  float x, y, z;
  voxel_centre(voxel_key(-1.234f, 5.5f, 0.05f), x, y, z);
  EXPECT_NEAR(x, -1.234f, 1e-6);
  EXPECT_NEAR(y, 5.5f, 1e-6);
  EXPECT_NEAR(z, 0.05f, 1e-6);
}

TEST(HeadsetMessages, APartialMessageIsCompletedWithTheTypesDefaults) {
  Json m = Json::parse(R"({"pose":{"position":{"x":1,"y":2}}})");
  std::vector<std::string> filled;
  complete_message(m, default_message("geometry_msgs/msg/PoseStamped"), filled);
  EXPECT_EQ(m["pose"]["position"]["z"], 0.0);
  EXPECT_EQ(m["pose"]["orientation"]["w"], 1.0);
  EXPECT_EQ(m["pose"]["position"]["x"], 1);  // what the message had stays
  EXPECT_EQ(filled, (std::vector<std::string>{"pose.orientation", "pose.position.z"}));  // the header is not reported
  // A ROS 1 stamp is left as it is, and a wrong field is left for decoding to refuse.
  Json r1 = Json::parse(R"({"header":{"stamp":{"secs":3,"nsecs":4}},"pose":{"position":{"x":"a","y":0,"z":0}}})");
  filled.clear();
  complete_message(r1, default_message("geometry_msgs/msg/PoseStamped"), filled);
  EXPECT_FALSE(r1["header"]["stamp"].contains("sec"));
  std::int64_t ns = 0;
  std::string err;
  ASSERT_TRUE(decode_stamp(r1, ns, err));
  EXPECT_EQ(ns, 3000000004);
  Eigen::Vector3d p;
  EXPECT_FALSE(decode_position(r1, p, err));
  Json pinch = Json::object();
  filled.clear();
  complete_message(pinch, default_message("std_msgs/msg/Bool"), filled);
  EXPECT_EQ(pinch["data"], false);
}

TEST(GatewayRejections, EveryCounterIsListedOnceByItsOwnNameAndTheMarkerVerdictsKeepTheirs) {
  std::set<std::string> names;
  for (const char* n : mri::gateway::rejected::all) {
    EXPECT_EQ(std::string(n).rfind("rejected.", 0), 0u) << n;
    EXPECT_TRUE(names.insert(n).second) << n;
  }
  EXPECT_EQ(names.size(), 29u);
  using mri::gateway::StampVerdict;
  EXPECT_EQ(std::string("rejected.marker_") + to_string(StampVerdict::stale), mri::gateway::rejected::marker_stale);
  EXPECT_EQ(std::string("rejected.marker_") + to_string(StampVerdict::ahead), mri::gateway::rejected::marker_ahead);
  EXPECT_EQ(std::string("rejected.marker_") + to_string(StampVerdict::out_of_order), mri::gateway::rejected::marker_out_of_order);
}

// ------------------------------------------------------------------------------------ rosapi

#include "rosapi.hpp"

TEST(Rosapi, TheTopicsAndTheirTypesAreWhatTheGatewayBridges) {
  const std::map<std::string, std::string> in{{"/mri/headset/goal", "geometry_msgs/msg/PoseStamped"}};
  const std::map<std::string, std::string> out{{"/mri/planning/path", "nav_msgs/msg/Path"},
                                               {"/mri/headset/force", "mri_msgs/msg/VirtualForce"}};
  RosapiView v;
  v.inputs = &in;
  v.outputs = &out;
  v.nodes = {"/mri/mapping", "/mri/planning"};
  v.now_ns = 12'000'000'345;
  const auto topics = rosapi_call("rosapi/topics", Json(), v);  // roslib asks without the slash
  ASSERT_TRUE(topics);
  EXPECT_EQ((*topics)["topics"], Json({"/mri/headset/goal", "/mri/headset/force", "/mri/planning/path"}));
  EXPECT_EQ((*topics)["types"], Json({"geometry_msgs/msg/PoseStamped", "mri_msgs/msg/VirtualForce", "nav_msgs/msg/Path"}));
  // ROS 1 style type names are taken as ROS 2's.
  EXPECT_EQ((*rosapi_call("/rosapi/topics_for_type", Json{{"type", "nav_msgs/Path"}}, v))["topics"], Json({"/mri/planning/path"}));
  EXPECT_EQ((*rosapi_call("/rosapi/topic_type", Json{{"topic", "/mri/headset/goal"}}, v))["type"], "geometry_msgs/msg/PoseStamped");
  EXPECT_EQ((*rosapi_call("/rosapi/topic_type", Json{{"topic", "/elsewhere"}}, v))["type"], "");
  EXPECT_EQ((*rosapi_call("/rosapi/topic_type", Json{{"topic", 7}}, v))["type"], "");  // a bad argument is no topic
  EXPECT_EQ((*rosapi_call("/rosapi/nodes", Json(), v))["nodes"], Json({"/mri/mapping", "/mri/planning"}));
  EXPECT_EQ((*rosapi_call("/rosapi/services", Json(), v))["services"].size(), kRosapiServices.size());
  const Json time = (*rosapi_call("/rosapi/get_time", Json(), v))["time"];
  EXPECT_EQ(time["sec"], 12);
  EXPECT_EQ(time["nanosec"], 345);
  EXPECT_FALSE(rosapi_call("/rosapi/params", Json(), v));
  EXPECT_FALSE(rosapi_call("", Json(), v));
}

TEST(Frames, AHeadsetPositionIsPlacedInWByItsFrameId) {
  // SR at (1, 2, 0) in W, turned 90 degrees about z: (x, y, z) in SR is (1 - y, 2 + x, z) in W.
  Frames f;
  f.sr_to_world = Eigen::Translation3d(1, 2, 0) * Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ());
  Vector3d w;
  ASSERT_TRUE(f.to_world("sr", Vector3d(1, 0, 0.5), w));
  EXPECT_TRUE(w.isApprox(Vector3d(1, 3, 0.5), 1e-12));
  ASSERT_TRUE(f.to_world("", Vector3d(1, 0, 0.5), w));  // no frame_id: SR
  EXPECT_TRUE(w.isApprox(Vector3d(1, 3, 0.5), 1e-12));
  ASSERT_TRUE(f.to_world("unity", Vector3d(0, 0.5, 1), w));  // Unity forward 1, up 0.5 = SR (1, 0, 0.5)
  EXPECT_TRUE(w.isApprox(Vector3d(1, 3, 0.5), 1e-12));
  ASSERT_TRUE(f.to_world("world", Vector3d(4, 5, 6), w));
  EXPECT_TRUE(w.isApprox(Vector3d(4, 5, 6)));
  EXPECT_FALSE(f.to_world("map", Vector3d(4, 5, 6), w));
}

// ------------------------------------------------------------------------------------ outgoing

#include "outgoing.hpp"

TEST(Outgoing, EachEncodingIsMadeOnceAndBinaryFieldsGoAsByteStringsInCbor) {
  Outgoing o;
  o.topic = "/mri/map/mesh";
  o.binary_fields = {"colors"};
  const std::vector<std::uint8_t> colors{0, 255, 7};
  o.message[0] = Json{{"op", "publish"}, {"topic", o.topic}, {"msg", {{"colors", base64_encode(colors.data(), colors.size())}}}};
  const auto text = o.encoded(false, Compression::none);
  ASSERT_TRUE(text);
  EXPECT_EQ(*text, o.message[0].dump());
  EXPECT_EQ(o.encoded(false, Compression::none), text);  // the same bytes, not made again
  const auto cbor = o.encoded(false, Compression::cbor);
  ASSERT_TRUE(cbor);
  const Json back = Json::from_cbor(std::vector<std::uint8_t>(cbor->begin(), cbor->end()));
  ASSERT_TRUE(back["msg"]["colors"].is_binary());
  EXPECT_EQ(std::vector<std::uint8_t>(back["msg"]["colors"].get_binary()), colors);
  EXPECT_EQ(o.encoded(true, Compression::none), nullptr);    // nobody asked for SR
  EXPECT_EQ(o.encoded(false, Compression::cbor_raw), nullptr);  // no CDR kept
}

TEST(Outgoing, CborRawCarriesTheCdrBytesWithTheReceptionTime) {
  Outgoing o;
  o.topic = "/mri/robot/odometry";
  o.raw = {0x00, 0x01, 0x00, 0x00, 0xAB};
  o.received_ns = 3'000'000'042;
  const auto raw = o.encoded(false, Compression::cbor_raw);
  ASSERT_TRUE(raw);
  const Json m = Json::from_cbor(std::vector<std::uint8_t>(raw->begin(), raw->end()));
  EXPECT_EQ(m["op"], "publish");
  EXPECT_EQ(m["topic"], "/mri/robot/odometry");
  EXPECT_EQ(m["msg"]["secs"], 3);
  EXPECT_EQ(m["msg"]["nsecs"], 42);
  EXPECT_EQ(std::vector<std::uint8_t>(m["msg"]["bytes"].get_binary()), o.raw);
}

// ------------------------------------------------------------------------------------ F_usr's source

#include "force_source.hpp"

namespace {
ForceSourceParams force_params() {
  ForceSourceParams p;
  p.user_force.stiffness_n_m = Vector3d(30, 30, 30);
  p.user_force.damping_n_s_m = Vector3d(8, 8, 8);
  p.user_force.max_force_n = 40;
  p.marker_timeout_s = 0.25;
  return p;
}
}  // namespace

TEST(ForceSource, PinchedItIsTheSpringDamperTowardTheFilteredMarker) {
  ForceSource src(force_params());
  EXPECT_FALSE(src.tick(0.0).sample);  // nothing yet
  src.marker(Vector3d(1.5, 0, 1), 0.0, 0.0);
  EXPECT_FALSE(src.tick(0.0).sample);  // no drone state yet
  src.drone(Vector3d(1.0, 0, 1), Vector3d::Zero());
  // Unpinched: the marker goes out, with no force.
  ForceTick t = src.tick(0.0);
  ASSERT_TRUE(t.sample);
  EXPECT_FALSE(t.sample->active);
  EXPECT_EQ(t.sample->force_n, Vector3d::Zero());
  EXPECT_TRUE(t.sample->marker_position_m.isApprox(Vector3d(1.5, 0, 1)));
  // Pinched: the first marker initialises the filter at rest, so F = K_p (p_u - p) = 30 * 0.5 = 15 N.
  src.pinch(true);
  t = src.tick(0.0);
  ASSERT_TRUE(t.sample);
  EXPECT_TRUE(t.sample->active);
  EXPECT_NEAR(t.sample->force_n.x(), 15.0, 1e-9);
  EXPECT_NEAR(t.sample->force_n.y(), 0.0, 1e-12);
  // The drone moving at 0.5 m/s toward the marker: 15 - 8 * 0.5 = 11 N.
  src.drone(Vector3d(1.0, 0, 1), Vector3d(0.5, 0, 0));
  EXPECT_NEAR(src.tick(0.0).sample->force_n.x(), 11.0, 1e-9);
}

TEST(ForceSource, AMarkerThatStopsComingStopsTheForceAndSaysSoOnce) {
  ForceSource src(force_params());
  src.drone(Vector3d::Zero(), Vector3d::Zero());
  src.pinch(true);
  src.marker(Vector3d(0.5, 0, 0), 0.0, 0.0);
  EXPECT_TRUE(src.tick(0.25).sample);  // exactly the timeout: still live
  ForceTick t = src.tick(0.26);
  EXPECT_FALSE(t.sample);
  EXPECT_TRUE(t.went_stale);
  t = src.tick(0.5);
  EXPECT_FALSE(t.sample);
  EXPECT_FALSE(t.went_stale);  // once per outage
  src.marker(Vector3d(0.5, 0, 0), 0.6, 0.6);
  EXPECT_TRUE(src.tick(0.6).sample);
  EXPECT_TRUE(src.tick(1.0).went_stale);  // a second outage is reported again
}

TEST(ForceSource, TheLastHeadsetGoingReleasesThePinchAndForgetsTheMarker) {
  ForceSource src(force_params());
  src.drone(Vector3d::Zero(), Vector3d::Zero());
  src.pinch(true);
  src.marker(Vector3d(0.5, 0, 0), 0.0, 0.0);
  src.reset();
  EXPECT_FALSE(src.pinched());
  EXPECT_FALSE(src.tick(0.0).sample);
  EXPECT_FALSE(src.tick(1.0).went_stale);  // no marker held: nothing went stale
  src.marker(Vector3d(0.5, 0, 0), 1.0, 1.0);
  const ForceTick t = src.tick(1.0);
  ASSERT_TRUE(t.sample);
  EXPECT_FALSE(t.sample->active);  // a new headset pinches anew
}

// ------------------------------------------------------------------------------------ one voxel stream

#include "voxel_stream.hpp"

namespace {
std::shared_ptr<const wire::VoxelSet> voxel_set(std::initializer_list<std::array<float, 3>> centres) {
  auto s = std::make_shared<wire::VoxelSet>();
  for (const auto& c : centres) {
    Voxel v;
    v.x = c[0], v.y = c[1], v.z = c[2], v.source = 1;
    v.key = voxel_key(v.x, v.y, v.z);
    s->voxels.push_back(v);
  }
  return s;
}
}  // namespace

TEST(VoxelStream, OneFrameIsWithTheEncoderAndOnlyTheNewestMapWaits) {
  VoxelStream vs;
  const auto a = voxel_set({{0, 0, 0}}), b = voxel_set({{1, 0, 0}}), c = voxel_set({{2, 0, 0}});
  EXPECT_TRUE(vs.offer(a));
  EXPECT_FALSE(vs.offer(b));
  EXPECT_FALSE(vs.offer(c));
  EXPECT_EQ(vs.encoded(), c);  // b was replaced
  EXPECT_TRUE(vs.offer(c));
  EXPECT_EQ(vs.encoded(), nullptr);
}

TEST(VoxelStream, ADeltaStreamSendsNothingUnchangedAndResendsWhatALostFrameCarried) {
  VoxelStream vs;
  const auto a = voxel_set({{0, 0, 0}, {0.1f, 0, 0}});
  const std::optional<VoxelFrame> first = vs.build(*a, false);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->voxels.size(), 2u);
  EXPECT_FALSE(vs.build(*a, false));  // nothing changed
  EXPECT_FALSE(vs.take_resync());
  vs.lost(*first);
  EXPECT_TRUE(vs.take_resync());
  EXPECT_FALSE(vs.take_resync());  // once
  const std::optional<VoxelFrame> again = vs.build(*a, false);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->voxels.size(), 2u);
  EXPECT_EQ(again->changed, 2u);
  // A whole stream sends everything every time.
  EXPECT_EQ(vs.build(*a, true)->voxels.size(), 2u);
}

TEST(VoxelStream, AFrameGoesOutAsAPublishOfItsRosName) {
  const auto a = voxel_set({{0, 0, 0}});
  VoxelFrame f;
  f.voxels = a->voxels;
  f.changed = 1;
  const auto out = voxel_outgoing("/mri/map/voxels", f, a->header, wire::OutFrame{}, true);
  EXPECT_TRUE(out->message[0].is_null());  // asked in SR only
  EXPECT_EQ(out->message[1].at("topic"), "/mri/map/voxels");
  EXPECT_EQ(out->message[1].at("msg").at("width"), 1);
  EXPECT_EQ(out->binary_fields, std::vector<std::string>{"data"});
}

// ------------------------------------------------------------------------------------ a stream's frames

TEST(StreamFrames, TextIsFragmentedBeyondTheSizeAndBinaryNever) {
  Outgoing out;
  out.topic = "/t";
  out.message[0] = Json{{"op", "publish"}, {"topic", "/t"}, {"msg", {{"data", std::string(100, 'x')}}}};
  const std::string text = out.message[0].dump();
  // Whole: one text frame.
  StreamFrames f = stream_frames(out, false, Compression::none, 0, "/t:1");
  ASSERT_EQ(f.frames.size(), 1u);
  EXPECT_FALSE(f.binary);
  EXPECT_EQ(*f.frames[0], text);
  // In fragments of 40 characters: ceil(len / 40) of them, which put back together are the message.
  f = stream_frames(out, false, Compression::none, 40, "/t:1");
  ASSERT_EQ(f.frames.size(), (text.size() + 39) / 40);
  std::string joined;
  for (std::size_t i = 0; i < f.frames.size(); ++i) {
    const Json frag = Json::parse(*f.frames[i]);
    EXPECT_EQ(frag.at("op"), "fragment");
    EXPECT_EQ(frag.at("id"), "/t:1");
    EXPECT_EQ(frag.at("num"), i);
    EXPECT_EQ(frag.at("total"), f.frames.size());
    joined += frag.at("data").get<std::string>();
  }
  EXPECT_EQ(joined, text);
  // CBOR is one binary frame whatever its size; cbor-raw without CDR bytes falls back to CBOR.
  f = stream_frames(out, false, Compression::cbor, 40, "/t:2");
  ASSERT_EQ(f.frames.size(), 1u);
  EXPECT_TRUE(f.binary);
  EXPECT_EQ(Json::from_cbor(*f.frames[0]), out.message[0]);
  const StreamFrames raw = stream_frames(out, false, Compression::cbor_raw, 0, "/t:3");
  ASSERT_EQ(raw.frames.size(), 1u);
  EXPECT_EQ(*raw.frames[0], *f.frames[0]);
  // Nothing in SR: nothing to send.
  EXPECT_TRUE(stream_frames(out, true, Compression::none, 0, "/t:4").frames.empty());
}

TEST(Frames, SpatialPointsGoIntoTheFrameOfTheSensorThatSawThem) {
  // SR at (1, 0, 0) in W; the headset at (1, 2, 0) in W turned 90 degrees about z. A point 1 m ahead
  // in SR (x) is (2, 0, 0) in W, (1, -2, 0) from the headset, which looks along +y with its y
  // along -x: (-2, -1, 0) in its frame. Unity's forward (z) is SR's x.
  const Eigen::Isometry3d sr_to_world(Eigen::Translation3d(1, 0, 0));
  const Eigen::Isometry3d sensor_to_world = Eigen::Translation3d(1, 2, 0) * Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ());
  const Eigen::Isometry3d sr_to_sensor = sensor_to_world.inverse() * sr_to_world;
  const std::vector<float> sr = points_in_sensor({Eigen::Vector3f(1, 0, 0)}, false, sr_to_sensor);
  ASSERT_EQ(sr.size(), 3u);
  EXPECT_NEAR(sr[0], -2.0f, 1e-6);
  EXPECT_NEAR(sr[1], -1.0f, 1e-6);
  EXPECT_NEAR(sr[2], 0.0f, 1e-6);
  const std::vector<float> unity = points_in_sensor({Eigen::Vector3f(0, 0, 1)}, true, sr_to_sensor);
  EXPECT_EQ(unity, sr);
}

TEST(GatewayRejections, AMarkerIsRefusedByItsStampOnlyWhenStaleAheadOrOutOfOrder) {
  namespace rejected = mri::gateway::rejected;
  using mri::gateway::StampVerdict;
  EXPECT_FALSE(rejected::marker_refusal(StampVerdict::accepted));
  EXPECT_FALSE(rejected::marker_refusal(StampVerdict::unstamped));
  EXPECT_STREQ(rejected::marker_refusal(StampVerdict::stale)->counter, mri::gateway::rejected::marker_stale);
  EXPECT_STREQ(rejected::marker_refusal(StampVerdict::ahead)->counter, mri::gateway::rejected::marker_ahead);
  EXPECT_STREQ(rejected::marker_refusal(StampVerdict::out_of_order)->counter, mri::gateway::rejected::marker_out_of_order);
  EXPECT_NE(std::string(rejected::marker_refusal(StampVerdict::stale)->message).find("too old"), std::string::npos);
}

TEST(ForcePacer, AForceGoesOutAtEachMarkerAtMostMaxRateAndAtTheKeepAliveRateBetween) {
  // 50 Hz keep-alive (20 ms), at most 250 Hz (4 ms apart).
  mri::gateway::ForcePacer p(50, 250);
  EXPECT_TRUE(p.due(0.0)) << "the first tick goes out at once";
  p.published(0.0);
  EXPECT_FALSE(p.due(0.001));
  EXPECT_DOUBLE_EQ(p.next_due_s(), 0.020);
  p.event();  // a marker at 2 ms: 2 ms after the last force, the rate cap holds it until 4 ms
  EXPECT_FALSE(p.due(0.002));
  EXPECT_DOUBLE_EQ(p.next_due_s(), 0.004);
  EXPECT_TRUE(p.due(0.004));
  p.published(0.004);
  p.event();  // a marker at 10 ms, 6 ms after the last force: at once
  EXPECT_TRUE(p.due(0.010));
  p.published(0.010);
  EXPECT_FALSE(p.due(0.029));  // no marker since: the keep-alive 20 ms after the last force
  EXPECT_TRUE(p.due(0.030));
}
