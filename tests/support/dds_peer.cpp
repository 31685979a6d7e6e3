// A DDS peer for tests: publishes one pipeline topic under its real QoS profile.
//   mri_dds_peer <setpoint|force|odometry|cloud|goal> [--rate HZ] [--count N] [--bytes B]
//                [--wait-match N] [--stay S]
// Each sample carries its sequence number (from 0) in header.frame_id. Domain and namespace come from
// MRI_DOMAIN_ID / MRI_NAMESPACE. Prints "matched", then "done <n>" when it has published n samples.
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>

#include "dds/writer.hpp"
#include "msg/stamp.hpp"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

template <class Msg, class Fill>
int publish(mri::dds::Participant& p, const mri::dds::TopicDef<Msg>& topic, double rate, long count, int wait_match,
            double stay_s, Fill fill) {
  mri::dds::Writer<Msg> writer(p, topic);
  if (wait_match > 0 && !writer.wait_for_matched(wait_match, std::chrono::seconds(20))) {
    std::printf("no reader matched\n");
    return 3;
  }
  std::printf("matched\n");
  std::fflush(stdout);
  mri::SystemClock clock;
  Msg msg;
  const auto period = std::chrono::duration<double>(1.0 / rate);
  auto next = std::chrono::steady_clock::now();
  long sent = 0;
  for (; (count == 0 || sent < count) && !g_stop; ++sent) {
    fill(msg, sent);
    msg.header().frame_id(std::to_string(sent));
    msg.header().stamp(mri::msg::to_time(clock.now_ns()));
    writer.write(msg);
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
  }
  // Reliable samples still in flight reach their readers before this process goes.
  writer.wait_for_acknowledgments(std::chrono::seconds(2));
  std::printf("done %ld\n", sent);
  std::fflush(stdout);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(stay_s);
  while (!g_stop && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  return 0;
}
}  // namespace

static int run(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: mri_dds_peer <setpoint|force|odometry|cloud|goal> [options]\n");
    return 64;
  }
  const std::string kind = argv[1];
  double rate = 100, stay = 0;
  long count = 100;
  long bytes = 1000;
  int wait_match = 1;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--rate") rate = std::stod(argv[i + 1]);
    else if (a == "--count") count = std::stol(argv[i + 1]);
    else if (a == "--bytes") bytes = std::stol(argv[i + 1]);
    else if (a == "--wait-match") wait_match = std::stoi(argv[i + 1]);
    else if (a == "--stay") stay = std::stod(argv[i + 1]);
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 64;
    }
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  mri::dds::DdsConfig config;
  config.apply_environment();
  mri::dds::Participant participant(config, "mri_dds_peer");
  namespace t = mri::dds::topics;
  if (kind == "setpoint")
    return publish(participant, t::control_setpoint, rate, count, wait_match, stay,
                   [](mri_msgs::msg::Setpoint& m, long i) { m.position().x(0.01 * static_cast<double>(i)); });
  if (kind == "force")
    return publish(participant, t::headset_force, rate, count, wait_match, stay, [](mri_msgs::msg::VirtualForce& m, long) {
      m.force().x(1.0);
      m.active(true);
    });
  if (kind == "odometry")
    return publish(participant, t::robot_odometry, rate, count, wait_match, stay,
                   [](nav_msgs::msg::Odometry& m, long i) { m.pose().pose().position().x(0.01 * static_cast<double>(i)); });
  if (kind == "goal")
    return publish(participant, t::planning_goal, rate, count, wait_match, stay, [](mri_msgs::msg::Goal& m, long i) {
      m.goal_id(static_cast<uint32_t>(i + 1));
      m.action(1);
      m.position().x(2.0);
    });
  if (kind == "cloud") {
    const uint32_t points = static_cast<uint32_t>(std::max(1L, bytes / 12));
    return publish(participant, t::robot_points, rate, count, wait_match, stay,
                   [points](mri_msgs::msg::SensorCloud& m, long) {
                     auto& c = m.cloud();
                     if (c.data().size() != points * 12u) {
                       c.height(1);
                       c.width(points);
                       c.point_step(12);
                       c.row_step(points * 12);
                       c.fields().resize(3);
                       const char* names[3] = {"x", "y", "z"};
                       for (uint32_t f = 0; f < 3; ++f) {
                         c.fields()[f].name(names[f]);
                         c.fields()[f].offset(4 * f);
                         c.fields()[f].datatype(7);
                         c.fields()[f].count(1);
                       }
                       c.data().assign(points * 12u, 0x3f);
                     }
                     m.source(1);
                     m.sensor_pose().orientation().w(1.0);
                   });
  }
  std::fprintf(stderr, "unknown kind %s\n", kind.c_str());
  return 64;
}

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mri_dds_peer: %s\n", e.what());
    return 2;
  }
}
