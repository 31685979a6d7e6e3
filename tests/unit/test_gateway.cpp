// The headset gateway's algorithms: the marker's Kalman filter, the user force law, headset frames.
#include <gtest/gtest.h>

#include <random>

#include "frames.hpp"
#include "marker_filter.hpp"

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
