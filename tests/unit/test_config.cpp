#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <thread>

#include "config/config.hpp"
#include "config/vector3.hpp"
#include "dds/dds_config.hpp"
#include "log/log.hpp"

using mri::config::Error;
using mri::config::Node;

namespace {
struct Sample {
  double gain_n_m = 2.0;
  int rate_hz = 100;
  bool enabled = false;
  std::string mode = "linear";
  std::array<double, 3> offset_m{0, 0, 0};
  struct Inner {
    double lease_s = 0.3;
  } inner;

  void load(Node node) {
    node.read("gain_n_m", gain_n_m, 0.0, 100.0);
    node.read("rate_hz", rate_hz, 1, 1000);
    node.read("enabled", enabled);
    node.read_choice("mode", mode, {"linear", "squared", "exponential"});
    node.read("offset_m", offset_m);
    Node inner_node = node.child("inner");
    inner_node.read("lease_s", inner.lease_s, 0.01, 10.0);
  }
};

// Loads text into Sample, finishing the root; returns the error message or "" on success.
std::string load(const std::string& text, Sample& out) {
  try {
    Node root = Node::load_string(text, "test.yaml");
    Node section = root.child("sample");
    out.load(section);
    root.finish();
    return "";
  } catch (const Error& e) {
    return e.what();
  }
}
}  // namespace

TEST(Config, DefaultsStayWhenKeysAreAbsent) {
  Sample s;
  EXPECT_EQ(load("sample: {}\n", s), "");
  EXPECT_DOUBLE_EQ(s.gain_n_m, 2.0);
  EXPECT_EQ(s.rate_hz, 100);
  EXPECT_EQ(s.mode, "linear");
  EXPECT_DOUBLE_EQ(s.inner.lease_s, 0.3);
}

TEST(Config, ReadsEveryKind) {
  Sample s;
  EXPECT_EQ(load("sample:\n  gain_n_m: 4.5\n  rate_hz: 50\n  enabled: true\n  mode: squared\n"
                 "  offset_m: [1, 2.5, -3]\n  inner: {lease_s: 0.5}\n",
                 s),
            "");
  EXPECT_DOUBLE_EQ(s.gain_n_m, 4.5);
  EXPECT_EQ(s.rate_hz, 50);
  EXPECT_TRUE(s.enabled);
  EXPECT_EQ(s.mode, "squared");
  EXPECT_DOUBLE_EQ(s.offset_m[1], 2.5);
  EXPECT_DOUBLE_EQ(s.inner.lease_s, 0.5);
}

TEST(Config, UnknownKeyNamesFileAndPath) {
  Sample s;
  EXPECT_EQ(load("sample:\n  gain_nm: 4\n", s), "test.yaml: sample.gain_nm: unknown key");
  EXPECT_EQ(load("sample:\n  inner: {lease: 1}\n", s), "test.yaml: sample.inner.lease: unknown key");
  EXPECT_EQ(load("other: 1\n", s), "test.yaml: other: unknown key");
}

TEST(Config, WrongTypeNamesTheValue) {
  Sample s;
  EXPECT_EQ(load("sample: {gain_n_m: fast}\n", s), "test.yaml: sample.gain_n_m: must be a number, got 'fast'");
  EXPECT_EQ(load("sample: {rate_hz: 1.5}\n", s), "test.yaml: sample.rate_hz: must be an integer, got '1.5'");
  EXPECT_EQ(load("sample: {enabled: maybe}\n", s), "test.yaml: sample.enabled: must be true or false, got 'maybe'");
  EXPECT_EQ(load("sample: {gain_n_m: [1, 2]}\n", s), "test.yaml: sample.gain_n_m: must be a single value, got a sequence");
  EXPECT_EQ(load("sample: {inner: 3}\n", s), "test.yaml: sample.inner: must be a map, got '3'");
  EXPECT_EQ(load("sample: {offset_m: [1, 2]}\n", s), "test.yaml: sample.offset_m: must have 3 numbers, got 2");
  EXPECT_EQ(load("sample: {offset_m: [1, x, 2]}\n", s), "test.yaml: sample.offset_m[1]: must be a number, got 'x'");
}

TEST(Config, OutOfRangeAndNonFiniteAreRejected) {
  Sample s;
  EXPECT_EQ(load("sample: {gain_n_m: 101}\n", s), "test.yaml: sample.gain_n_m: must be in [0, 100], got 101");
  EXPECT_EQ(load("sample: {rate_hz: 0}\n", s), "test.yaml: sample.rate_hz: must be in [1, 1000], got 0");
  EXPECT_EQ(load("sample: {gain_n_m: .nan}\n", s), "test.yaml: sample.gain_n_m: must be a finite number, got '.nan'");
  EXPECT_EQ(load("sample: {inner: {lease_s: -.inf}}\n", s),
            "test.yaml: sample.inner.lease_s: must be a finite number, got '-.inf'");
  EXPECT_EQ(load("sample: {mode: cubic}\n", s),
            "test.yaml: sample.mode: must be one of linear, squared, exponential, got 'cubic'");
}

TEST(Config, VectorsAreReadWithTheirRangeAndTheBadElementNamed) {
  auto read = [](const std::string& text, Eigen::Vector3d& v, bool ranged) -> std::string {
    try {
      Node root = Node::load_string(text, "test.yaml");
      if (ranged) mri::config::read_vector(root, "gain", v, 0.0, 10.0);
      else mri::config::read_vector(root, "gain", v);
      root.finish();
      return "";
    } catch (const Error& e) {
      return e.what();
    }
  };
  Eigen::Vector3d v(1, 2, 3);
  EXPECT_EQ(read("{}\n", v, true), "");
  EXPECT_EQ(v, Eigen::Vector3d(1, 2, 3));  // the default stays
  EXPECT_EQ(read("gain: [4, 5.5, 6]\n", v, true), "");
  EXPECT_EQ(v, Eigen::Vector3d(4, 5.5, 6));
  EXPECT_EQ(read("gain: [4, 11, 6]\n", v, true), "test.yaml: gain: each element must be in [0, 10], got 11 at index 1");
  EXPECT_EQ(v, Eigen::Vector3d(4, 5.5, 6));  // unchanged by a rejected value
  EXPECT_EQ(read("gain: [-40, 11, 6]\n", v, false), "");
  EXPECT_EQ(v, Eigen::Vector3d(-40, 11, 6));
  EXPECT_EQ(read("gain: [1, .nan, 6]\n", v, false), "test.yaml: gain[1]: must be finite, got '.nan'");
}

TEST(Config, SyntaxErrorsAndBadRootAreOneLine) {
  Sample s;
  const std::string syntax = load("sample: [1, 2\n", s);
  EXPECT_EQ(syntax.rfind("test.yaml:", 0), 0u) << syntax;
  EXPECT_NE(syntax.find("YAML syntax error"), std::string::npos);
  EXPECT_EQ(syntax.find('\n'), std::string::npos);
  EXPECT_EQ(load("- 1\n- 2\n", s), "test.yaml: the top level must be a map of keys, got a sequence");
}

TEST(Config, MissingFileIsNamed) {
  try {
    Node::load_file("/nonexistent/mri.yaml");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/mri.yaml: cannot open config file");
  }
}

TEST(Config, EmptyFileGivesDefaults) {
  Sample s;
  EXPECT_EQ(load("", s), "");
  EXPECT_EQ(s.rate_hz, 100);
}

TEST(DdsConfig, NamespaceAndDomainAreChecked) {
  auto load_dds = [](const std::string& text) -> std::string {
    try {
      Node root = Node::load_string(text, "svc.yaml");
      mri::dds::DdsConfig c;
      c.load(root.child("dds"));
      root.finish();
      return "";
    } catch (const Error& e) {
      return e.what();
    }
  };
  EXPECT_EQ(load_dds("dds: {domain_id: 3, namespace: /drone1}\n"), "");
  EXPECT_EQ(load_dds("dds: {domain_id: 300}\n"), "svc.yaml: dds.domain_id: must be in [0, 232], got 300");
  EXPECT_NE(load_dds("dds: {namespace: mri}\n").find("svc.yaml: dds.namespace: must be a ROS namespace"),
            std::string::npos);
  EXPECT_NE(load_dds("dds: {namespace: /a//b}\n").find("dds.namespace"), std::string::npos);
}

TEST(DdsConfig, EnvironmentOverridesAndIsChecked) {
  mri::dds::DdsConfig c;
  ::setenv("MRI_DOMAIN_ID", "42", 1);
  ::setenv("MRI_NAMESPACE", "/drone2", 1);
  c.apply_environment();
  EXPECT_EQ(c.domain_id, 42);
  EXPECT_EQ(c.ns, "/drone2");
  ::setenv("MRI_DOMAIN_ID", "4x", 1);
  EXPECT_THROW(c.apply_environment(), Error);
  ::unsetenv("MRI_DOMAIN_ID");
  ::unsetenv("MRI_NAMESPACE");
}

TEST(DdsConfig, WireNamesFollowRos2) {
  EXPECT_EQ(mri::dds::wire_topic_name("/mri", "control/setpoint"), "rt/mri/control/setpoint");
  EXPECT_EQ(mri::dds::wire_topic_name("/", "diagnostics"), "rt/diagnostics");
  EXPECT_EQ(mri::dds::wire_topic_name("/mri", "/tf"), "rt/tf");
}

TEST(LogThrottle, LetsOneThroughPerPeriodAndCountsTheRest) {
  mri::log::Throttle hour(3600);
  unsigned long long held = 99;
  EXPECT_TRUE(hour.allow(&held));
  EXPECT_EQ(held, 0u);
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(hour.allow(&held));
  mri::log::Throttle short_period(0.02);
  EXPECT_TRUE(short_period.allow());
  EXPECT_FALSE(short_period.allow());
  EXPECT_FALSE(short_period.allow());
  std::this_thread::sleep_for(std::chrono::milliseconds(40));
  EXPECT_TRUE(short_period.allow(&held));
  EXPECT_EQ(held, 2u);  // the two held back since the last one out
}
