// Admittance benchmarks.
//
//   mri_bench_admittance step [--iterations N]
//     Time of one control step including the force field with 1k, 10k and 100k occupied voxels in the
//     horizon, against a plain loop over an OctoMap bounding box (the way the force field is usually
//     written) on the same map, in the same run.
//   mri_bench_admittance jitter [--seconds S] [--config admittance.yaml]
//     Period jitter of control/setpoint from the real service at 100 Hz, first unloaded, then while
//     another process floods the perception path with 2 MB clouds at 30 Hz (read by a third process).
#include <octomap/OcTree.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdio>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "controller.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "goal.hpp"

using namespace mri::admittance;
using Eigen::Vector3d;

namespace {

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

// n distinct voxel centres on a 5 cm grid, all within the 1.5 m horizon of the origin, none closer than 0.3 m.
std::vector<float> voxels_in_horizon(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> cell(-29, 29);
  std::set<std::tuple<int, int, int>> used;
  std::vector<float> xyz;
  while (used.size() < n) {
    const int i = cell(rng), j = cell(rng), k = cell(rng);
    const double d = 0.05 * std::sqrt(double(i * i + j * j + k * k));
    if (d < 0.3 || d >= 1.49) continue;
    if (!used.insert({i, j, k}).second) continue;
    xyz.insert(xyz.end(), {0.05f * i, 0.05f * j, 0.05f * k});
  }
  return xyz;
}

// The force field computed by walking the OctoMap leaves in the horizon's bounding box.
Vector3d octomap_force(octomap::OcTree& tree, const Vector3d& p, const RepulsionParams& rp) {
  const double h = rp.horizon_m;
  Vector3d sum = Vector3d::Zero();
  double nearest = h;
  const octomap::point3d lo(float(p.x() - h), float(p.y() - h), float(p.z() - h));
  const octomap::point3d hi(float(p.x() + h), float(p.y() + h), float(p.z() + h));
  for (auto it = tree.begin_leafs_bbx(lo, hi), end = tree.end_leafs_bbx(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const Vector3d delta = p - Vector3d(it.getX(), it.getY(), it.getZ());
    const double d = delta.norm();
    if (d >= h || d < 1e-9) continue;
    nearest = std::min(nearest, d);
    sum += delta / d * voxel_force_magnitude(d, rp);
  }
  return sum.norm() > 1e-9 ? Vector3d(sum.normalized() * voxel_force_magnitude(nearest, rp)) : Vector3d::Zero();
}

int bench_step(int iterations) {
  double at_10k = 0, octo_10k = 0, at_100k = 0, octo_100k = 0;
  std::printf("control step with the force field (median of %d steps)\n", iterations);
  std::printf("%10s %22s %26s %8s\n", "voxels", "mri step (us)", "octomap bbx loop (us)", "ratio");
  for (std::size_t n : {1000u, 10000u, 100000u}) {
    auto voxels = std::make_shared<std::vector<float>>(voxels_in_horizon(n, 7));
    ControllerParams params;
    Controller c(params);
    c.on_local_map(voxels);
    const mri::Nanoseconds ms = 1000000;
    mri::Nanoseconds now = 1000 * ms;
    c.on_odometry({Vector3d::Zero(), Vector3d::Zero(), 0, now});
    c.on_force({Vector3d(1, 0, 0), Vector3d(0.1, 0, 0), Vector3d::Zero(), true, now});
    std::vector<double> mri_us, octo_us;
    for (int i = 0; i < iterations; ++i) {
      now += 10 * ms;
      c.on_odometry({Vector3d::Zero(), Vector3d::Zero(), 0, now});
      c.on_force({Vector3d(1, 0, 0), Vector3d(0.1, 0, 0), Vector3d::Zero(), true, now});
      const auto t0 = std::chrono::steady_clock::now();
      const auto out = c.step(now, 0.01);
      const auto t1 = std::chrono::steady_clock::now();
      if (!out.position.allFinite()) return 1;
      mri_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    octomap::OcTree tree(0.05);
    for (std::size_t i = 0; i < voxels->size() / 3; ++i)
      tree.updateNode(octomap::point3d((*voxels)[3 * i], (*voxels)[3 * i + 1], (*voxels)[3 * i + 2]), true);
    Vector3d sink = Vector3d::Zero();
    for (int i = 0; i < std::max(20, iterations / 20); ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      sink += octomap_force(tree, Vector3d::Zero(), params.repulsion);
      const auto t1 = std::chrono::steady_clock::now();
      octo_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    const double a = percentile(mri_us, 0.5), b = percentile(octo_us, 0.5);
    std::printf("%10zu %22.1f %26.1f %8.2f%s\n", n, a, b, b / a, sink.allFinite() ? "" : " (!)");
    if (n == 10000) at_10k = a, octo_10k = b;
    if (n == 100000) at_100k = a, octo_100k = b;
  }
  mri::bench::goal("admittance", "control step with the force field, 10k voxels", mri::bench::fmt("%.1f us", at_10k), "<= 20 us",
                   mri::bench::fmt("OctoMap bbx field loop %.1f us", octo_10k), at_10k <= 20);
  mri::bench::goal("admittance", "control step with the force field, 100k voxels", mri::bench::fmt("%.1f us", at_100k), "<= 50 us",
                   mri::bench::fmt("OctoMap bbx field loop %.1f us", octo_100k), at_100k <= 50);
  std::printf("\n");
  return 0;
}

struct Child {
  pid_t pid = -1;
  Child(const std::vector<std::string>& argv) {
    pid = fork();
    if (pid == 0) {
      std::vector<char*> a;
      for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
      a.push_back(nullptr);
      int devnull = ::open("/dev/null", O_WRONLY);
      dup2(devnull, 1);
      dup2(devnull, 2);
      execv(a[0], a.data());
      _exit(127);
    }
  }
  ~Child() {
    if (pid > 0) {
      kill(pid, SIGTERM);
      waitpid(pid, nullptr, 0);
    }
  }
};

std::string self_dir() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  std::string path(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
  return path.substr(0, path.find_last_of('/'));
}

struct Periods {
  std::vector<double> loop_ms;     // from the setpoints' stamps: the service's own loop
  std::vector<double> arrival_ms;  // from their arrival here: loop plus delivery
};

// Setpoint periods over `seconds`.
Periods measure_periods(mri::dds::Participant& p, double seconds) {
  std::mutex mutex;
  Periods out;
  std::chrono::steady_clock::time_point last{};
  long long last_stamp = 0;
  mri::dds::Reader<mri_msgs::msg::Setpoint> r(p, mri::dds::topics::control_setpoint, [&](const auto& s, const auto&) {
    const auto now = std::chrono::steady_clock::now();
    const long long stamp = static_cast<long long>(s.header().stamp().sec()) * 1000000000LL + s.header().stamp().nanosec();
    std::lock_guard<std::mutex> lock(mutex);
    if (last_stamp) {
      out.arrival_ms.push_back(std::chrono::duration<double, std::milli>(now - last).count());
      out.loop_ms.push_back(static_cast<double>(stamp - last_stamp) * 1e-6);
    }
    last = now;
    last_stamp = stamp;
  });
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  std::lock_guard<std::mutex> lock(mutex);
  return out;
}

int bench_jitter(double seconds, const std::string& config) {
  const std::string bin = self_dir();
  setenv("MRI_DOMAIN_ID", "230", 1);
  setenv("MRI_NAMESPACE", "/bench_jitter", 1);
  mri::dds::DdsConfig cfg;
  cfg.apply_environment();
  mri::dds::Participant p(cfg, "bench");
  mri::dds::Writer<nav_msgs::msg::Odometry> odom(p, mri::dds::topics::robot_odometry);
  mri::dds::Writer<mri_msgs::msg::VirtualForce> force(p, mri::dds::topics::headset_force);
  std::atomic<bool> stop{false};
  std::thread feeder([&] {
    nav_msgs::msg::Odometry o;
    o.pose().pose().orientation().w(1);
    o.pose().pose().position().z(1);
    mri_msgs::msg::VirtualForce f;
    f.active(true);
    f.marker_position().z(1);
    while (!stop) {
      odom.write(o);
      force.write(f);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });
  std::vector<std::string> service_argv{bin + "/mri_admittance"};
  if (!config.empty()) service_argv.insert(service_argv.end(), {"--config", config});
  Child service(service_argv);
  force.wait_for_matched(1, std::chrono::seconds(20));
  std::this_thread::sleep_for(std::chrono::seconds(1));
  std::printf("control/setpoint period at 100 Hz over %.0f s each (deviation from 10 ms)\n", seconds);
  auto report = [](const char* label, const std::vector<double>& periods) {
    std::vector<double> dev;
    for (double v : periods) dev.push_back(std::abs(v - 10.0));
    std::printf("%-40s samples %6zu  jitter p50 %6.3f ms  p99 %6.3f ms  max %7.3f ms\n", label, periods.size(),
                percentile(dev, 0.5), percentile(dev, 0.99), percentile(dev, 1.0));
    return percentile(dev, 0.99);
  };
  const Periods quiet = measure_periods(p, seconds);
  const double base_loop = report("unloaded, loop (setpoint stamps)", quiet.loop_ms);
  const double base_arrival = report("unloaded, arrival at a subscriber", quiet.arrival_ms);
  double loaded_loop, loaded_arrival;
  {
    Child flood({bin + "/mri_dds_peer", "cloud", "--rate", "30", "--count", "0", "--bytes", "2000000"});
    Child sink({bin + "/mri", "topic", "hz", "robot/points", "--wait", "20"});
    std::this_thread::sleep_for(std::chrono::seconds(2));
    const Periods loud = measure_periods(p, seconds);
    loaded_loop = report("2 MB clouds at 30 Hz, loop", loud.loop_ms);
    loaded_arrival = report("2 MB clouds at 30 Hz, arrival", loud.arrival_ms);
  }
  std::printf("loop p99 loaded / unloaded: %.2f, arrival p99 loaded / unloaded: %.2f\n",
              base_loop > 0 ? loaded_loop / base_loop : 0, base_arrival > 0 ? loaded_arrival / base_arrival : 0);
  mri::bench::goal("admittance", "setpoint loop p99 jitter, 2 MB clouds at 30 Hz", mri::bench::fmt("%.3f ms", loaded_loop), "<= 1 ms",
                   mri::bench::fmt("unloaded %.3f ms", base_loop), loaded_loop <= 1.0);
  stop = true;
  feeder.join();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "all";
  int iterations = 2000;
  double seconds = 60;
  std::string config;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--iterations") iterations = std::stoi(argv[i + 1]);
    else if (a == "--seconds") seconds = std::stod(argv[i + 1]);
    else if (a == "--config") config = argv[i + 1];
  }
  int rc = 0;
  if (what == "step" || what == "all") rc |= bench_step(iterations);
  if (what == "jitter" || what == "all") rc |= bench_jitter(seconds, config);
  return rc;
}
