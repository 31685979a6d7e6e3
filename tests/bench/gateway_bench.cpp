// Headset gateway benchmarks against the real process.
//   mri_bench_gateway [--markers N] [--clients N]
// 1. Marker message in (WebSocket) -> headset/force on DDS: latency median and p99 over N messages at
//    60 Hz (a headset's hand tracking). The marker ramps 1 mm per message, so the first force whose
//    marker has reached a message's position marks its arrival. The gateway sends F_usr at each
//    marker; the baseline, in the same run, is the same gateway capped at 50 Hz (force_max_rate_hz =
//    force_rate_hz = 50), the rate of the fixed force tick it had before.
// 2. map/voxels (50,000 voxels, 800 kB) published at 5 Hz while N clients subscribe: what each receives.
// 3. Marker to force as in 1, while the map flows as in a flight: a latched
//    map/mesh (150,000 vertices, 6 MB) at 2 Hz that nobody subscribed to, and map/voxels (50,000) at
//    1 Hz to a viewing client. The gateway's io thread, which reads the markers, must not wait
//    on the maps: the goal is the p99 of 1 plus 5 ms.
#include <signal.h>
#include <sys/socket.h>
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
  auto start_gateway = [&](const std::string& extra) {
    std::ofstream(cfg) << "log:\n  level: warn\nheadset_gateway:\n  port: " << port
                       << "\n  max_messages_per_s: 5000\n  max_queue: 8\n  marker_filter:\n    measurement_sigma_m: 0.0001\n" << extra;
    const pid_t pid = fork();
    if (pid == 0) {
      const std::string bin = self_dir() + "/mri_headset_gateway";
      execl(bin.c_str(), bin.c_str(), "--config", cfg.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    return pid;
  };
  pid_t child = start_gateway("");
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

  // Sends `count` markers every period_us on a ramp from x0 (1 mm a message) and returns, for each,
  // the time until the first force whose marker had reached it. during(): run beside the markers.
  auto marker_to_force = [&](int count, int period_us, double x0, Ws& c) {
    std::vector<std::chrono::steady_clock::time_point> sent(static_cast<std::size_t>(count));
    c.send({{"op", "publish"}, {"topic", "/bench_gateway/headset/pinch"}, {"msg", {{"data", true}}}});
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; i < count; ++i) {
      sent[static_cast<std::size_t>(i)] = std::chrono::steady_clock::now();
      Json position{{"x", x0 + 0.001 * i}, {"y", 0.0}, {"z", 1.0}};
      Json msg{{"header", {{"frame_id", "world"}}}, {"pose", {{"position", position}}}};
      c.send(Json{{"op", "publish"}, {"topic", "/bench_gateway/headset/marker"}, {"msg", msg}});
      next += std::chrono::microseconds(period_us);
      std::this_thread::sleep_until(next);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    std::vector<double> latency_ms;
    std::lock_guard<std::mutex> lock(mutex);
    std::size_t k = 0;
    for (int i = 0; i < count; ++i) {
      const double x = x0 + 0.001 * i - 0.0005;
      while (k < forces.size() && forces[k].first < x) ++k;
      if (k == forces.size()) break;
      latency_ms.push_back(std::chrono::duration<double, std::milli>(forces[k].second - sent[static_cast<std::size_t>(i)]).count());
    }
    return latency_ms;
  };

  // 1. Marker to force, markers at 60 Hz.
  const int stream_markers = std::max(60, markers / 16);
  std::vector<double> latency_ms;
  {
    Ws c(port);
    latency_ms = marker_to_force(stream_markers, 16667, 0.0, c);
  }
  std::printf("marker in -> headset/force on DDS (%d markers at 60 Hz, F_usr at each marker): median %.2f ms, p99 %.2f ms (%zu matched)\n",
              stream_markers, percentile(latency_ms, 0.5), percentile(latency_ms, 0.99), latency_ms.size());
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
  std::atomic<bool> readers_stop{false};
  for (int i = 0; i < clients; ++i) {
    ws.push_back(std::make_unique<Ws>(port));
    ws.back()->send({{"op", "subscribe"}, {"topic", "/bench_gateway/map/voxels"}, {"delta", false}});  // the whole set each time
  }
  for (int i = 0; i < clients; ++i) {
    readers.emplace_back([&, i] {
      beast::flat_buffer buf;
      beast::error_code ec;
      while (!readers_stop) {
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
  // A blocking read ends when its socket is shut down.
  readers_stop = true;
  for (auto& w : ws) ::shutdown(beast::get_lowest_layer(w->ws).socket().native_handle(), SHUT_RDWR);
  for (auto& t : readers) t.join();
  ws.clear();

  // 3. Markers while the map flows.
  {
    md::Writer<mri_msgs::msg::Mesh> mesh_writer(p, md::topics::map_mesh);
    mri_msgs::msg::Mesh mesh;
    const std::size_t nv = 150000;
    std::vector<float> xyz(3 * nv);
    for (std::size_t i = 0; i < xyz.size(); ++i) xyz[i] = 0.01f * float(i % 1000);
    mesh.vertices(xyz);
    mesh.normals(xyz);
    mesh.colors(std::vector<std::uint8_t>(3 * nv, 128));
    std::vector<std::uint32_t> tri(3 * nv);
    for (std::size_t i = 0; i < tri.size(); ++i) tri[i] = static_cast<std::uint32_t>(i % nv);
    mesh.triangles(tri);
    Ws c(port), viewer(port);  // the viewer's reads and the markers' writes each on a socket of its own
    viewer.send({{"op", "subscribe"}, {"topic", "/bench_gateway/map/voxels"}});
    std::atomic<bool> quiet{false};
    std::thread maps([&] {
      std::uint32_t revision = 0;
      for (int tick = 0; !quiet; ++tick) {
        mesh.revision(++revision);
        mesh_writer.write(mesh);
        if (tick % 2 == 0) {
          // A growing map: each second 1,000 more voxels, so every frame to the client has news.
          for (std::uint32_t i = 0; i < 1000; ++i) {
            const std::uint32_t k = (revision * 1000 + i) % n;
            float x;
            std::memcpy(&x, &v.data()[16 * k], 4);
            x += 10.0f;
            std::memcpy(&v.data()[16 * k], &x, 4);
          }
          voxels.write(v);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
      }
    });
    // The viewer reads what it gets (the voxels), as a headset does.
    std::thread reader([&] {
      beast::flat_buffer buf;
      beast::error_code ec;
      while (!quiet) {
        viewer.ws.read(buf, ec);
        if (ec) break;
        buf.clear();
      }
    });
    std::this_thread::sleep_for(std::chrono::seconds(1));
    const std::vector<double> busy = marker_to_force(stream_markers, 16667, 100.0, c);
    quiet = true;
    maps.join();
    ::shutdown(beast::get_lowest_layer(viewer.ws).socket().native_handle(), SHUT_RDWR);
    reader.join();
    const double quiet_p99 = percentile(latency_ms, 0.99), busy_p99 = percentile(busy, 0.99);
    std::printf("marker in -> headset/force on DDS (markers at 60 Hz) while map/mesh (150,000 vertices, 2 Hz) and map/voxels (1 Hz) flow: "
                "median %.2f ms, p99 %.2f ms, max %.2f ms (%zu matched)\n",
                percentile(busy, 0.5), busy_p99, busy.empty() ? 0.0 : *std::max_element(busy.begin(), busy.end()), busy.size());
    mri::bench::goal("gateway", "marker in -> headset/force, p99, while the map flows", mri::bench::fmt("%.2f ms", busy_p99),
                     "<= quiet p99 + 5 ms", mri::bench::fmt("quiet p99 %.2f ms", quiet_p99), busy_p99 <= quiet_p99 + 5.0);
  }
  // The baseline of 1: the same gateway capped at 50 Hz.
  kill(child, SIGTERM);
  waitpid(child, nullptr, 0);
  child = start_gateway("  force_rate_hz: 50\n  force_max_rate_hz: 50\n");
  std::this_thread::sleep_for(std::chrono::seconds(2));
  std::vector<double> tick_ms;
  {
    Ws c(port);
    tick_ms = marker_to_force(stream_markers, 16667, 200.0, c);
  }
  std::printf("the same gateway capped at 50 Hz: median %.2f ms, p99 %.2f ms (%zu matched)\n", percentile(tick_ms, 0.5),
              percentile(tick_ms, 0.99), tick_ms.size());
  mri::bench::goal("gateway", "marker in -> headset/force on DDS, p99 (markers at 60 Hz)", mri::bench::fmt("%.2f ms", percentile(latency_ms, 0.99)),
                   "<= 3 ms", mri::bench::fmt("capped at 50 Hz: p99 %.2f ms", percentile(tick_ms, 0.99)), percentile(latency_ms, 0.99) <= 3.0);
  stop = true;
  feeder.join();
  kill(child, SIGTERM);
  waitpid(child, nullptr, 0);
  return 0;
}
