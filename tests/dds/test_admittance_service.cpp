// The admittance service as a real process over real DDS.
#include <gtest/gtest.h>
#include <signal.h>

#include <thread>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "msg/stamp.hpp"
#include "process.hpp"

namespace md = mri::dds;
namespace topics = mri::dds::topics;
using mri::test::bin_dir;
using mri::test::eventually;
using mri::test::Process;
using mri::test::test_env;
using namespace std::chrono_literals;

namespace {
// The drone side of the test: publishes odometry at 100 Hz (at a fixed point, or following the
// setpoints like a perfect flight stack) and remembers the latest setpoint and controller state.
class Harness {
 public:
  Harness()
      : participant_(mri::test::dds_config(), "test"),
        odometry_(participant_, topics::robot_odometry),
        force_(participant_, topics::headset_force),
        map_(participant_, topics::map_local),
        path_(participant_, topics::planning_path),
        mode_(participant_, topics::control_mode),
        setpoints_(participant_, topics::control_setpoint,
                   [this](const mri_msgs::msg::Setpoint& s, const auto&) {
                     std::lock_guard<std::mutex> lock(mutex_);
                     setpoint_ = s;
                     ++setpoints_received_;
                   }),
        states_(participant_, topics::control_state, [this](const mri_msgs::msg::AdmittanceState& s, const auto&) {
          std::lock_guard<std::mutex> lock(mutex_);
          state_ = s;
        }) {
    state_.hold_reason(255);  // nothing received yet
    service_ = std::make_unique<Process>(
        std::vector<std::string>{bin_dir() + "/mri_admittance", "--config", std::string(MRI_SOURCE_DIR) + "/config/admittance.yaml"},
        test_env());
    odometry_thread_ = std::thread([this] { publish_odometry(); });
  }
  ~Harness() {
    stop_ = true;
    odometry_thread_.join();
  }

  void set_drone(double x, double y, double z) {
    std::lock_guard<std::mutex> lock(mutex_);
    drone_ = {x, y, z};
  }
  void follow_setpoints(bool on) { follow_ = on; }
  void stop_odometry() { odometry_on_ = false; }

  void send_force(double fx, double fy, double fz, double mx, double my, double mz, bool active = true) {
    mri_msgs::msg::VirtualForce f;
    f.header().frame_id("world");
    f.force().x(fx);
    f.force().y(fy);
    f.force().z(fz);
    f.marker_position().x(mx);
    f.marker_position().y(my);
    f.marker_position().z(mz);
    f.active(active);
    force_.write(f);
  }

  mri_msgs::msg::AdmittanceState state() {
    std::lock_guard<std::mutex> lock(mutex_);
    return state_;
  }
  mri_msgs::msg::Setpoint setpoint() {
    std::lock_guard<std::mutex> lock(mutex_);
    return setpoint_;
  }
  long setpoints_received() {
    std::lock_guard<std::mutex> lock(mutex_);
    return setpoints_received_;
  }
  bool wait_ready() { return force_.wait_for_matched(1, 20s) && setpoints_.wait_for_matched(1, 20s); }

  md::Writer<mri_msgs::msg::LocalMap>& map() { return map_; }
  // An observed, empty world, as the mapping service publishes it at 10 Hz: written until the
  // admittance reports that it has a map (map/local is best effort).
  bool send_empty_map() {
    mri_msgs::msg::LocalMap m;
    m.header().frame_id("world");
    m.resolution_m(0.05);
    m.radius_m(3.0);
    // First the admittance says it has none (SAFETY_UNMAPPED), then that it has one.
    if (!eventually([&] { return (state().safety() & 4) != 0; }, 10s)) return false;
    return eventually([&] {
      map_.write(m);
      return (state().safety() & 4) == 0;
    }, 10s);
  }
  md::Writer<nav_msgs::msg::Path>& path() { return path_; }
  md::Writer<mri_msgs::msg::InteractionMode>& mode() { return mode_; }
  Process& service() { return *service_; }

 private:
  void publish_odometry() {
    while (!stop_) {
      if (odometry_on_) {
        nav_msgs::msg::Odometry o;
        o.header().frame_id("world");
        o.pose().pose().orientation().w(1.0);
        {
          std::lock_guard<std::mutex> lock(mutex_);
          if (follow_ && setpoints_received_ > 0)
            drone_ = {setpoint_.position().x(), setpoint_.position().y(), setpoint_.position().z()};
          o.pose().pose().position().x(drone_[0]);
          o.pose().pose().position().y(drone_[1]);
          o.pose().pose().position().z(drone_[2]);
        }
        odometry_.write(o);
      }
      std::this_thread::sleep_for(10ms);
    }
  }

  md::Participant participant_;
  md::Writer<nav_msgs::msg::Odometry> odometry_;
  md::Writer<mri_msgs::msg::VirtualForce> force_;
  md::Writer<mri_msgs::msg::LocalMap> map_;
  md::Writer<nav_msgs::msg::Path> path_;
  md::Writer<mri_msgs::msg::InteractionMode> mode_;
  std::mutex mutex_;
  mri_msgs::msg::Setpoint setpoint_;
  mri_msgs::msg::AdmittanceState state_;
  long setpoints_received_ = 0;
  md::Reader<mri_msgs::msg::Setpoint> setpoints_;
  md::Reader<mri_msgs::msg::AdmittanceState> states_;
  std::unique_ptr<Process> service_;
  std::array<double, 3> drone_{0, 0, 1};
  std::atomic<bool> stop_{false}, follow_{false}, odometry_on_{true};
  std::thread odometry_thread_;
};

// Sends a force at 50 Hz for the given time.
void push(Harness& h, double seconds, double fx, double fy, double fz, double mx, double my, double mz) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    h.send_force(fx, fy, fz, mx, my, mz);
    std::this_thread::sleep_for(20ms);
  }
}
}  // namespace

TEST(AdmittanceService, SetpointsFollowTheAdmittanceLaw) {
  Harness h;
  ASSERT_TRUE(h.wait_ready()) << h.service().output();
  // Without a user force the drone holds where it is.
  // (The state and the setpoints are two topics with two readers: wait for both.)
  ASSERT_TRUE(eventually([&] { return h.state().hold_reason() == 5 && h.setpoints_received() > 0; }, 10s))
      << h.service().output();  // HOLD_NO_FORCE
  EXPECT_NEAR(h.setpoint().position().z(), 1.0, 1e-6);
  // Before any map nothing is known: pushed, the vehicle is held where it is (SAFETY_UNMAPPED).
  push(h, 1.0, 5, 0, 0, 0, 0, 1);
  EXPECT_EQ(h.state().hold_reason(), 0);
  EXPECT_NE(h.state().safety() & 4, 0);
  EXPECT_NEAR(h.setpoint().position().x(), 0.0, 1e-9);
  ASSERT_TRUE(h.send_empty_map());
  // A constant 5 N along x with the marker at the drone: p_c - p_r settles at F/K = 0.25 m.
  push(h, 4.0, 5, 0, 0, 0, 0, 1);
  const auto s = h.state();
  EXPECT_EQ(s.hold_reason(), 0);
  EXPECT_EQ(s.mode(), 0);  // FPVI
  EXPECT_NEAR(s.commanded_position().x() - s.reference_position().x(), 0.25, 0.01);
  EXPECT_NEAR(s.user_force().x(), 5.0, 1e-9);
  EXPECT_NEAR(s.damping().x(), 20.0, 1e-9);
  EXPECT_NEAR(h.setpoint().position().x(), 0.25, 0.01);
}

TEST(AdmittanceService, KilledForcePublisherLeadsToHold) {
  Harness h;
  ASSERT_TRUE(h.wait_ready()) << h.service().output();
  Process force({bin_dir() + "/mri_dds_peer", "force", "--rate", "50", "--count", "0"}, test_env());
  ASSERT_TRUE(eventually([&] { return h.state().hold_reason() == 0; }, 10s)) << h.service().output() << force.output();
  force.signal(SIGKILL);
  // Liveliness (lease 0.3 s) or the force deadline (0.3 s) puts the controller in HOLD.
  ASSERT_TRUE(eventually([&] { return h.state().hold_reason() == 2 || h.state().hold_reason() == 3; }, 5s));
  // HOLD is a smooth stop: the setpoint velocity decays to zero.
  ASSERT_TRUE(eventually([&] {
    const auto v = h.setpoint().velocity();
    return std::abs(v.x()) + std::abs(v.y()) + std::abs(v.z()) < 1e-9;
  }, 5s));
}

TEST(AdmittanceService, StaleOdometryLeadsToHold) {
  Harness h;
  ASSERT_TRUE(h.wait_ready()) << h.service().output();
  push(h, 1.0, 0, 0, 0, 0, 0, 1);
  EXPECT_EQ(h.state().hold_reason(), 0);
  h.stop_odometry();
  std::atomic<bool> done{false};
  std::thread keep_forcing([&] {
    while (!done) {
      h.send_force(0, 0, 0, 0, 0, 1);
      std::this_thread::sleep_for(20ms);
    }
  });
  const bool held = eventually([&] { return h.state().hold_reason() == 1; }, 5s);  // HOLD_ODOMETRY_STALE
  done = true;
  keep_forcing.join();
  EXPECT_TRUE(held);
}

TEST(AdmittanceService, WallInTheLocalMapKeepsTheCommandOut) {
  Harness h;
  h.follow_setpoints(true);
  ASSERT_TRUE(h.wait_ready()) << h.service().output();
  mri_msgs::msg::LocalMap map;
  map.header().frame_id("world");
  map.resolution_m(0.05);
  map.radius_m(3);
  for (int iy = -20; iy <= 20; ++iy)
    for (int iz = 0; iz <= 40; ++iz)
      for (float v : {1.0f, 0.05f * iy, 0.05f * iz}) map.occupied_xyz().push_back(v);
  std::atomic<bool> done{false};
  std::thread map_thread([&] {
    while (!done) {
      h.map().write(map);
      std::this_thread::sleep_for(100ms);
    }
  });
  // The person drags the marker into the wall and pulls hard.
  double max_x = -1, max_rep = 0;
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < end) {
    h.send_force(20, 0, 0, 1.5, 0, 1);
    std::this_thread::sleep_for(20ms);
    max_x = std::max(max_x, h.setpoint().position().x());
    max_rep = std::max(max_rep, std::abs(h.state().repulsive_force().x()));
  }
  done = true;
  map_thread.join();
  EXPECT_GT(max_x, 0.5);    // it did move toward the wall
  EXPECT_LT(max_x, 0.755);  // but stays robot radius + margin (0.25 m) away, within the tolerance
  EXPECT_GT(max_rep, 2.0);  // and the field pushed back
}

TEST(AdmittanceService, ApviFollowsThePathWithVariableDamping) {
  Harness h;
  h.follow_setpoints(true);
  ASSERT_TRUE(h.wait_ready()) << h.service().output();
  nav_msgs::msg::Path path;
  path.header().frame_id("world");
  path.header().stamp(mri::msg::to_time(1));
  for (double x : {0.0, 1.0, 2.0}) {
    geometry_msgs::msg::PoseStamped p;
    p.pose().position().x(x);
    p.pose().position().z(1.0);
    path.poses().push_back(p);
  }
  ASSERT_TRUE(h.send_empty_map());
  h.path().write(path);
  mri_msgs::msg::InteractionMode mode;
  mode.mode(1);
  mode.damping_function(0);
  h.mode().write(mode);
  // The marker pulled ahead along the path and 0.5 m to the side: p_r is its projection onto the path.
  push(h, 4.0, 2, 0, 0, 1.5, 0.5, 1);
  const auto s = h.state();
  EXPECT_EQ(s.mode(), 1);
  EXPECT_NEAR(s.reference_position().y(), 0.0, 1e-6);
  EXPECT_NEAR(s.damping().x(), 1.0, 1e-6);  // force along the segment: D_min
  EXPECT_GT(h.setpoint().position().x(), 1.0);
  EXPECT_NEAR(h.setpoint().position().y(), 0.0, 0.02);
}

TEST(AdmittanceService, HostileInputsAreRejectedAndCounted) {
  Harness h;
  ASSERT_TRUE(h.wait_ready()) << h.service().output();
  md::Participant p(mri::test::dds_config(), "hostile");
  std::mutex mutex;
  std::map<std::string, uint64_t> counters;
  md::Reader<mri_msgs::msg::ServiceStatus> diag(p, topics::diagnostics, [&](const auto& s, const auto&) {
    if (s.service() != "admittance") return;
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& c : s.counters()) counters[c.name()] = c.value();
  });
  push(h, 0.5, 0, 0, 0, 0, 0, 1);
  h.send_force(NAN, 0, 0, 0, 0, 1);
  h.send_force(1e9, 0, 0, 0, 0, 1);
  nav_msgs::msg::Path bad;
  bad.poses().resize(2);
  bad.poses()[1].pose().position().x(INFINITY);
  h.path().write(bad);
  mri_msgs::msg::InteractionMode m;
  m.mode(7);
  h.mode().write(m);
  auto counted = [&](const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex);
    return counters.count(name) && counters[name] > 0;
  };
  EXPECT_TRUE(eventually([&] {
    return counted("rejected.force_nonfinite") && counted("saturated.force") && counted("rejected.path") &&
           counted("rejected.mode_unknown");
  }, 10s));
  push(h, 0.5, 0, 0, 0, 0, 0, 1);
  const auto s = h.setpoint();
  EXPECT_TRUE(std::isfinite(s.position().x()) && std::isfinite(s.velocity().x()));
  EXPECT_TRUE(h.service().running());
}
