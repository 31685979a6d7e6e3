// Headset gateway benchmarks against the real process.
//   mri_bench_gateway [--markers N] [--clients N]
// 1. Marker message in (WebSocket) -> headset/force on DDS: latency median and p99 over N messages.
//    The marker ramps 1 mm per message, so the first force whose marker has reached a message's
//    position marks its arrival; the force is published at the gateway's force_rate_hz (50 Hz here).
// 2. map/voxels (50,000 voxels, 800 kB) published at 5 Hz while N clients subscribe: what each receives.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <climits>
#include <cstdio>
#include <fstream>
#include <thread>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "msg/cloud.hpp"
#include "goal.hpp"

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Json = nlohmann::json;
namespace md = mri::dds;

namespace {
std::string self_dir() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  std::string path(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
  return path.substr(0, path.find_last_of('/'));
}

struct Ws {
  net::io_context io;
  websocket::stream<beast::tcp_stream> ws{io};
  explicit Ws(int port) {
    tcp::resolver r(io);
    ws.next_layer().connect(r.resolve("127.0.0.1", std::to_string(port)));
    ws.handshake("127.0.0.1", "/");
  }
  void send(const Json& j) { ws.write(net::buffer(j.dump())); }
};

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[std::min(v.size() - 1, static_cast<std::size_t>(p * double(v.size())))];
}
}  // namespace

int main(int argc, char** argv) {
  int markers = 10000, clients = 10;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::string(argv[i]) == "--markers") markers = std::stoi(argv[i + 1]);
    if (std::string(argv[i]) == "--clients") clients = std::stoi(argv[i + 1]);
  }
  setenv("MRI_DOMAIN_ID", "228", 1);
  setenv("MRI_NAMESPACE", "/bench_gateway", 1);
  const int port = 29090;
  const std::string cfg = "/tmp/mri_bench_gateway.yaml";
  std::ofstream(cfg) << "log:\n  level: warn\nheadset_gateway:\n  port: " << port
                     << "\n  max_messages_per_s: 5000\n  max_queue: 8\n  marker_filter:\n    measurement_sigma_m: 0.0001\n";
  const pid_t child = fork();
  if (child == 0) {
    const std::string bin = self_dir() + "/mri_headset_gateway";
    execl(bin.c_str(), bin.c_str(), "--config", cfg.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  md::DdsConfig dcfg;
  dcfg.apply_environment();
  md::Participant p(dcfg, "bench");
  md::Writer<nav_msgs::msg::Odometry> odom(p, md::topics::robot_odometry);
  md::Writer<sensor_msgs::msg::PointCloud2> voxels(p, md::topics::map_voxels);
  std::mutex mutex;
  std::vector<std::pair<double, std::chrono::steady_clock::time_point>> forces;  // marker x, arrival
  md::Reader<mri_msgs::msg::VirtualForce> fr(p, md::topics::headset_force, [&](const auto& m, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    forces.emplace_back(m.marker_position().x(), std::chrono::steady_clock::now());
  });
  std::this_thread::sleep_for(std::chrono::seconds(2));
  nav_msgs::msg::Odometry o;
  o.pose().pose().orientation().w(1);
  std::atomic<bool> stop{false};
  std::thread feeder([&] {
    while (!stop) {
      odom.write(o);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });

  // 1. Marker to force.
  std::vector<std::chrono::steady_clock::time_point> sent(static_cast<std::size_t>(markers));
  {
    Ws c(port);
    c.send({{"op", "publish"}, {"topic", "/bench_gateway/headset/pinch"}, {"msg", {{"data", true}}}});
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; i < markers; ++i) {
      sent[static_cast<std::size_t>(i)] = std::chrono::steady_clock::now();
      Json position{{"x", 0.001 * i}, {"y", 0.0}, {"z", 1.0}};
      Json msg{{"header", {{"frame_id", "world"}}}, {"pose", {{"position", position}}}};
      c.send(Json{{"op", "publish"}, {"topic", "/bench_gateway/headset/marker"}, {"msg", msg}});
      next += std::chrono::microseconds(1000);
      std::this_thread::sleep_until(next);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  std::vector<double> latency_ms;
  {
    std::lock_guard<std::mutex> lock(mutex);
    std::size_t k = 0;
    for (int i = 0; i < markers; ++i) {
      const double x = 0.001 * i - 0.0005;
      while (k < forces.size() && forces[k].first < x) ++k;
      if (k == forces.size()) break;
      latency_ms.push_back(std::chrono::duration<double, std::milli>(forces[k].second - sent[static_cast<std::size_t>(i)]).count());
    }
  }
  std::printf("marker in -> headset/force on DDS (%d markers at 1 kHz, force at 50 Hz): median %.2f ms, p99 %.2f ms "
              "(%zu matched; a 50 Hz force alone adds up to 20 ms)\n",
              markers, percentile(latency_ms, 0.5), percentile(latency_ms, 0.99), latency_ms.size());
  mri::bench::goal("gateway", "marker in -> headset/force on DDS, p99", mri::bench::fmt("%.2f ms", percentile(latency_ms, 0.99)),
                   "<= 3 ms", "the 50 Hz force tick: up to 20 ms", percentile(latency_ms, 0.99) <= 3.0);

  // 2. Voxels to many clients.
  sensor_msgs::msg::PointCloud2 v;
  const std::uint32_t n = 50000;
  mri::msg::set_xyz_layout(v, n, true);
  for (std::uint32_t i = 0; i < n; ++i) {
    const float xyz[3] = {0.05f * float(i % 100), 0.05f * float((i / 100) % 100), 0.05f * float(i / 10000)};
    std::memcpy(&v.data()[16 * i], xyz, 12);
  }
  std::vector<std::unique_ptr<Ws>> ws;
  std::vector<std::atomic<long>> counts(static_cast<std::size_t>(clients));
  std::vector<std::atomic<long>> bytes(static_cast<std::size_t>(clients));
  std::vector<std::thread> readers;
  for (int i = 0; i < clients; ++i) {
    ws.push_back(std::make_unique<Ws>(port));
    ws.back()->send({{"op", "subscribe"}, {"topic", "/bench_gateway/map/voxels"}, {"delta", false}});  // the whole set each time
  }
  for (int i = 0; i < clients; ++i) {
    readers.emplace_back([&, i] {
      beast::flat_buffer buf;
      beast::error_code ec;
      while (!stop) {
        beast::get_lowest_layer(ws[static_cast<std::size_t>(i)]->ws).expires_after(std::chrono::seconds(1));
        ws[static_cast<std::size_t>(i)]->ws.read(buf, ec);
        if (ec) break;
        bytes[static_cast<std::size_t>(i)] += static_cast<long>(buf.size());
        ++counts[static_cast<std::size_t>(i)];
        buf.clear();
      }
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  for (auto& c : counts) c = 0;
  for (auto& b : bytes) b = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5)) {
    voxels.write(v);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  long min_c = LONG_MAX, max_c = 0, total_b = 0;
  for (int i = 0; i < clients; ++i) {
    min_c = std::min(min_c, counts[static_cast<std::size_t>(i)].load());
    max_c = std::max(max_c, counts[static_cast<std::size_t>(i)].load());
    total_b += bytes[static_cast<std::size_t>(i)].load();
  }
  std::printf("map/voxels (%u voxels, %.0f kB as JSON) at 5 Hz to %d clients: each received %.1f-%.1f per s, %.1f MB/s in all\n",
              n, double(total_b) / std::max(1L, min_c * clients) / 1024.0, clients, min_c / secs, max_c / secs,
              double(total_b) / secs / 1e6);
  mri::bench::goal("gateway", "map/voxels at 5 Hz to each of the clients", mri::bench::fmt("%.1f per s", min_c / secs),
                   ">= 4.5 per s (the rate published)", "published at 5 Hz", min_c / secs >= 4.5);
  stop = true;
  feeder.join();
  kill(child, SIGTERM);
  for (auto& t : readers) t.join();
  waitpid(child, nullptr, 0);
  return 0;
}
