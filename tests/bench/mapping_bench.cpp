// Mapping benchmarks.
//
//   mri_bench_mapping insert [--clouds N]
//     Simulated 320x240 stereo clouds (up to 76,800 points, 0.3-4 m) of a 10 x 6 x 3 m two-room world
//     at 0.05 m: ms per cloud and points/s of the service's insertion (PCL voxel grid + deduplicated
//     ray casting, with and without the TSDF mesh) against plain OcTree::insertPointCloud on the same
//     clouds in the same run, and how well the two maps' occupied voxels agree. Peak memory of the map.
//   mri_bench_mapping latency [--clouds N]
//     The real service: time from a cloud's stamp to the first map/local that contains it.
#include <octomap/OcTree.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <climits>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <string>
#include <thread>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "map_store.hpp"
#include "msg/cloud.hpp"
#include "msg/stamp.hpp"
#include "world.hpp"
#include "goal.hpp"

using namespace mri;
using Eigen::Vector3d;

namespace {

// The rooms are placed off the 5 cm voxel grid (real walls do not sit on voxel boundaries).
sim::World two_rooms() {
  sim::World w;
  const double ox = 0.013, oy = 0.021;
  const double h = 3.0, t = 0.1;
  w.add_wall({ox, oy}, {10 + ox, oy}, t, h);
  w.add_wall({10 + ox, oy}, {10 + ox, 6 + oy}, t, h);
  w.add_wall({10 + ox, 6 + oy}, {ox, 6 + oy}, t, h);
  w.add_wall({ox, 6 + oy}, {ox, oy}, t, h);
  w.add_wall({5 + ox, oy}, {5 + ox, 6 + oy}, t, h, {{3.0, 1.0}});  // the dividing wall, a 1 m door in the middle
  w.add(sim::Box{{2.0, 2.0, 0.5}, {1.0, 0.6, 1.0}, 0.3, "crate"});
  w.add(sim::Box{{7.5 + ox, 4.0 + oy, 0.4}, {0.8, 0.8, 0.8}, 0.0, "box"});
  w.add(sim::Cylinder{{3.5, 4.5}, 0.25, 0.0, 3.0, "pillar"});
  w.add(sim::Box{{5 + ox, 3 + oy, -0.0637}, {10, 6, 0.1}, 0, "floor"});
  return w;
}

std::vector<Eigen::Isometry3d> trajectory(int n) {
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < n; ++i) {
    const double s = static_cast<double>(i) / std::max(1, n - 1);
    const double x = 1.0 + 8.0 * s, y = 3.0 + 1.5 * std::sin(6.28 * s), yaw = 6.28 * 1.5 * s;
    poses.push_back(Eigen::Translation3d(x, y, 1.2) * Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(0.15, Vector3d::UnitY()));
  }
  return poses;
}

long peak_rss_kb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  return 0;
}

// The keys of the finest voxels whose leaves are occupied (or free, with occupied = false).
std::set<std::uint64_t> leaf_keys(const octomap::OcTree& tree, bool occupied) {
  std::set<std::uint64_t> out;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (tree.isNodeOccupied(*it) != occupied) continue;
    const int depth_diff = 16 - static_cast<int>(it.getDepth());
    const int n = 1 << depth_diff;
    const octomap::OcTreeKey k = it.getKey();
    const int base = (1 << depth_diff) / 2;
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        for (int c = 0; c < n; ++c)
          out.insert((std::uint64_t(k[0] - base + a) << 32) | (std::uint64_t(k[1] - base + b) << 16) | std::uint64_t(k[2] - base + c));
  }
  return out;
}

int bench_insert(int clouds) {
  const sim::World world = two_rooms();
  const auto poses = trajectory(clouds);
  sim::DepthCameraParams cam;
  std::vector<std::vector<Eigen::Vector3f>> sensor_clouds;
  std::size_t total_points = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    sensor_clouds.push_back(sim::render_depth(world, poses[i], cam, static_cast<unsigned>(i)));
    total_points += sensor_clouds.back().size();
  }
  std::printf("%d clouds of a 320x240 camera, %.0f points per cloud on average (0.3-4 m), 0.05 m map\n", clouds,
              double(total_points) / clouds);
  mapping::PreprocessParams pp;
  if (const char* c = std::getenv("MRI_BENCH_CLEAR_VOXEL_M")) pp.clear_voxel_m = std::atof(c);
  std::vector<double> prep_ms;
  auto run_ours = [&](bool mesh, mapping::MapStore& store) {
    std::vector<double> ms;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      const mapping::Prepared p = mapping::preprocess(sensor_clouds[i], poses[i], pp);
      const auto t1 = std::chrono::steady_clock::now();
      store.insert(p, poses[i].translation(), mapping::kRobot);
      prep_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(ms.begin(), ms.end());
    (void)mesh;
    return ms;
  };
  mapping::MapStore ours(mapping::MapParams{}, mapping::TsdfParams{}, false);
  const long rss_before = peak_rss_kb();
  const auto ours_ms = run_ours(false, ours);
  const long rss_after = peak_rss_kb();
  mapping::MapStore with_mesh(mapping::MapParams{}, mapping::TsdfParams{}, true);
  const auto mesh_ms = run_ours(true, with_mesh);
  // The shipped rule clears a voxel no sensor has hit only when a ray passes near its centre; at
  // OctoMap's rule (every voxel a ray passes through) the map must clear what insertPointCloud clears.
  mapping::MapParams octomap_rule;
  octomap_rule.robot.clear_core_m = 0.5 * std::sqrt(3.0) * octomap_rule.resolution_m;
  mapping::MapStore every_voxel(octomap_rule, mapping::TsdfParams{}, false);
  run_ours(false, every_voxel);

  octomap::OcTree plain(0.05);
  plain.setProbHit(0.7);
  plain.setProbMiss(0.4);
  plain.setClampingThresMin(0.12);
  plain.setClampingThresMax(0.97);
  std::vector<double> plain_ms;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    octomap::Pointcloud pc;
    for (const auto& s : sensor_clouds[i]) {
      const Eigen::Vector3f w = (poses[i] * s.cast<double>()).cast<float>();
      pc.push_back(w.x(), w.y(), w.z());
    }
    const Vector3d o = poses[i].translation();
    const auto t0 = std::chrono::steady_clock::now();
    plain.insertPointCloud(pc, octomap::point3d(float(o.x()), float(o.y()), float(o.z())), 4.0);
    plain_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(plain_ms.begin(), plain_ms.end());

  const double pts = double(total_points) / clouds;
  auto med = [](const std::vector<double>& v) { return v[v.size() / 2]; };
  std::printf("%-44s %8.2f ms/cloud median  %6.2f ms p90  %10.0f points/s\n", "mri (PCL voxel grid + ray dedup)", med(ours_ms),
              ours_ms[ours_ms.size() * 9 / 10], pts / med(ours_ms) * 1000);
  std::printf("%-44s %8.2f ms/cloud median  %6.2f ms p90  %10.0f points/s\n", "mri with the TSDF mesh", med(mesh_ms),
              mesh_ms[mesh_ms.size() * 9 / 10], pts / med(mesh_ms) * 1000);
  std::printf("%-44s %8.2f ms/cloud median  %6.2f ms p90  %10.0f points/s\n", "plain OcTree::insertPointCloud", med(plain_ms),
              plain_ms[plain_ms.size() * 9 / 10], pts / med(plain_ms) * 1000);
  std::sort(prep_ms.begin(), prep_ms.end());
  std::printf("  of which preprocessing (range limits, PCL voxel grid): %.2f ms median\n", med(prep_ms));
  std::printf("speed-up: %.1fx (goal >= 5x), per cloud %.1f ms (goal < 33 ms on one core)\n", med(plain_ms) / med(ours_ms),
              med(ours_ms));
  mri::bench::goal("mapping", "speed-up over insertPointCloud, same clouds", mri::bench::fmt("%.1fx", med(plain_ms) / med(ours_ms)),
                   ">= 5x", mri::bench::fmt("insertPointCloud %.1f ms/cloud", med(plain_ms)), med(plain_ms) / med(ours_ms) >= 5);
  mri::bench::goal("mapping", "insertion per cloud, one core", mri::bench::fmt("%.1f ms", med(ours_ms)), "< 33 ms (a 30 Hz camera)",
                   mri::bench::fmt("insertPointCloud %.1f ms/cloud", med(plain_ms)), med(ours_ms) < 33);

  const auto a = leaf_keys(ours.map.tree(), true);
  const auto b = leaf_keys(plain, true);
  std::size_t common = 0;
  for (auto k : a) common += b.count(k);
  std::printf("occupied voxels: mri %zu, plain %zu, common %zu: %.2f%% of plain's found, %.2f%% of mri's confirmed (goal >= 99%%)\n",
              a.size(), b.size(), common, 100.0 * common / std::max<std::size_t>(1, b.size()),
              100.0 * common / std::max<std::size_t>(1, a.size()));
  const auto fb = leaf_keys(plain, false);
  auto free_share = [&](const octomap::OcTree& t) {
    const auto f = leaf_keys(t, false);
    std::size_t n = 0;
    for (auto k : fb) n += f.count(k);
    return 100.0 * n / std::max<std::size_t>(1, fb.size());
  };
  const double freed = free_share(every_voxel.map.tree()), freed_shipped = free_share(ours.map.tree());
  std::printf("free voxels: plain %zu; of them free here: %.2f%% at OctoMap's rule, %.2f%% at the shipped clear_core_m "
              "(%.3f m; the rest stays unobserved on purpose)\n",
              fb.size(), freed, freed_shipped, mapping::MapParams{}.robot.clear_core_m);
  const double found = 100.0 * common / std::max<std::size_t>(1, b.size());
  mri::bench::goal("mapping", "occupied voxels of insertPointCloud's map found", mri::bench::fmt("%.2f %%", found), ">= 99 %",
                   "insertPointCloud on the same clouds", found >= 99);
  mri::bench::goal("mapping", "free voxels of insertPointCloud's map free, at OctoMap's clearing rule", mri::bench::fmt("%.2f %%", freed),
                   ">= 97 %", "insertPointCloud on the same clouds", freed >= 97);
  std::printf("peak memory of the process while building the map: %.1f MiB (from %.1f MiB)\n", rss_after / 1024.0,
              rss_before / 1024.0);
  const auto m0 = std::chrono::steady_clock::now();
  const std::size_t meshed = with_mesh.tsdf.update_mesh();
  const double remesh_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - m0).count();
  std::printf("mesh: %zu triangles over %zu blocks, %zu blocks meshed in %.1f ms\n\n", with_mesh.tsdf.triangle_count(),
              with_mesh.tsdf.block_count(), meshed, remesh_ms);
  return 0;
}

std::string self_dir() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  std::string path(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
  return path.substr(0, path.find_last_of('/'));
}

int bench_latency(int clouds) {
  setenv("MRI_DOMAIN_ID", "229", 1);
  setenv("MRI_NAMESPACE", "/bench_mapping", 1);
  const pid_t child = fork();
  if (child == 0) {
    const std::string bin = self_dir() + "/mri_mapping";
    execl(bin.c_str(), bin.c_str(), "--log-level", "warn", static_cast<char*>(nullptr));
    _exit(127);
  }
  mri::dds::DdsConfig cfg;
  cfg.apply_environment();
  mri::dds::Participant p(cfg, "bench");
  mri::dds::Writer<mri_msgs::msg::SensorCloud> w(p, mri::dds::topics::robot_points);
  mri::dds::Writer<nav_msgs::msg::Odometry> odom(p, mri::dds::topics::robot_odometry);
  std::mutex mutex;
  std::vector<std::pair<Nanoseconds, Nanoseconds>> seen;  // (local map stamp, arrival)
  SystemClock clock;
  mri::dds::Reader<mri_msgs::msg::LocalMap> r(p, mri::dds::topics::map_local, [&](const auto& m, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    seen.emplace_back(msg::to_ns(m.header().stamp()), clock.now_ns());
  });
  w.wait_for_matched(1, std::chrono::seconds(20));
  const sim::World world = two_rooms();
  const auto poses = trajectory(clouds);
  std::vector<double> latency_ms;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const auto pts = sim::render_depth(world, poses[i], sim::DepthCameraParams{}, static_cast<unsigned>(i));
    mri_msgs::msg::SensorCloud m;
    m.source(1);
    const Eigen::Quaterniond q(poses[i].linear());
    m.sensor_pose().position().x(poses[i].translation().x());
    m.sensor_pose().position().y(poses[i].translation().y());
    m.sensor_pose().position().z(poses[i].translation().z());
    m.sensor_pose().orientation().x(q.x());
    m.sensor_pose().orientation().y(q.y());
    m.sensor_pose().orientation().z(q.z());
    m.sensor_pose().orientation().w(q.w());
    msg::fill_xyz(m.cloud(), reinterpret_cast<const float*>(pts.data()), static_cast<uint32_t>(pts.size()));
    nav_msgs::msg::Odometry o;
    o.pose().pose().position().x(poses[i].translation().x());
    o.pose().pose().position().y(poses[i].translation().y());
    o.pose().pose().position().z(poses[i].translation().z());
    o.pose().pose().orientation().w(1);
    odom.write(o);
    const Nanoseconds stamp = clock.now_ns();
    m.header().stamp(msg::to_time(stamp));
    w.write(m);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (std::chrono::steady_clock::now() < deadline) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        auto it = std::find_if(seen.begin(), seen.end(), [&](const auto& s) { return s.first >= stamp; });
        if (it != seen.end()) {
          latency_ms.push_back(static_cast<double>(it->second - stamp) * 1e-6);
          seen.clear();
          break;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  kill(child, SIGTERM);
  waitpid(child, nullptr, 0);
  std::sort(latency_ms.begin(), latency_ms.end());
  if (latency_ms.empty()) {
    std::printf("no map/local contained a cloud\n");
    return 1;
  }
  std::printf("cloud stamp -> first map/local containing it (map/local as soon as a cloud went in, at most 10 Hz): median %.1f ms, p90 %.1f ms, "
              "max %.1f ms over %zu clouds\n",
              latency_ms[latency_ms.size() / 2], latency_ms[latency_ms.size() * 9 / 10], latency_ms.back(), latency_ms.size());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "all";
  int clouds = 40;
  for (int i = 2; i + 1 < argc; i += 2)
    if (std::string(argv[i]) == "--clouds") clouds = std::stoi(argv[i + 1]);
  int rc = 0;
  if (what == "insert" || what == "all") rc |= bench_insert(clouds);
  if (what == "latency" || what == "all") rc |= bench_latency(std::min(clouds, 30));
  return rc;
}
