// The Foxglove bridge beside the headset gateway's rosbridge JSON, on the same topics in the same
// run, both real processes:
//   mri_bench_foxglove [--seconds S]
// robot/odometry at 100 Hz, stamped on the system clock when written, and map/voxels (50,000
// voxels, 800 kB) at 5 Hz go to one client of each: a rosbridge client that subscribes in JSON and
// a Foxglove client (foxglove.websocket.v1) that gets the CDR. Each measures, per odometry message,
// the time from its stamp to its arrival, and counts the voxel messages and bytes it received.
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
#include <cstring>
#include <fstream>
#include <mutex>
#include <thread>

#include "dds/writer.hpp"
#include "goal.hpp"
#include "msg/stamp.hpp"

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
pid_t spawn(const std::string& bin, const std::string& cfg) {
  const pid_t child = fork();
  if (child == 0) {
    execl(bin.c_str(), bin.c_str(), "--config", cfg.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return child;
}
std::int64_t now_ns() { return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count(); }
double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[std::min(v.size() - 1, static_cast<std::size_t>(p * double(v.size())))];
}

// What one client measured.
struct Received {
  std::vector<double> odometry_latency_ms;
  long voxel_messages = 0;
  double bytes = 0;
};

// Reads frames until stop, handing each to on_frame (text or binary).
template <class F>
void read_loop(websocket::stream<beast::tcp_stream>& ws, const std::atomic<bool>& stop, F on_frame) {
  beast::flat_buffer buf;
  ws.next_layer().expires_never();
  while (!stop.load()) {
    beast::error_code ec;
    ws.read(buf, ec);
    if (ec) return;
    on_frame(beast::buffers_to_string(buf.data()), ws.got_binary());
    buf.consume(buf.size());
  }
}
}  // namespace

int main(int argc, char** argv) {
  double seconds = 10;
  for (int i = 1; i + 1 < argc; i += 2)
    if (std::string(argv[i]) == "--seconds") seconds = std::stod(argv[i + 1]);
  setenv("MRI_DOMAIN_ID", "229", 1);
  setenv("MRI_NAMESPACE", "/bench_foxglove", 1);
  const int rosbridge_port = 29190, foxglove_port = 29191;
  std::ofstream("/tmp/mri_bench_fg_gateway.yaml") << "log:\n  level: warn\nheadset_gateway:\n  port: " << rosbridge_port << "\n";
  std::ofstream("/tmp/mri_bench_fg_bridge.yaml") << "log:\n  level: warn\nfoxglove_bridge:\n  port: " << foxglove_port << "\n";
  const pid_t gateway = spawn(self_dir() + "/mri_headset_gateway", "/tmp/mri_bench_fg_gateway.yaml");
  const pid_t bridge = spawn(self_dir() + "/mri_foxglove", "/tmp/mri_bench_fg_bridge.yaml");
  md::DdsConfig dcfg;
  dcfg.apply_environment();
  md::Participant p(dcfg, "bench");
  md::Writer<nav_msgs::msg::Odometry> odom(p, md::topics::robot_odometry);
  md::Writer<sensor_msgs::msg::PointCloud2> voxels(p, md::topics::map_voxels);
  std::this_thread::sleep_for(std::chrono::seconds(2));

  std::atomic<bool> stop{false};
  std::mutex mutex;
  Received json_rx, cdr_rx;
  // The rosbridge client: JSON, in W.
  net::io_context io1, io2;
  websocket::stream<beast::tcp_stream> rb(io1), fg(io2);
  tcp::resolver r1(io1), r2(io2);
  rb.next_layer().connect(r1.resolve("127.0.0.1", std::to_string(rosbridge_port)));
  rb.handshake("127.0.0.1", "/");
  rb.write(net::buffer(Json{{"op", "subscribe"}, {"topic", "/bench_foxglove/robot/odometry"}}.dump()));
  rb.write(net::buffer(Json{{"op", "subscribe"}, {"topic", "/bench_foxglove/map/voxels"}, {"delta", false}}.dump()));
  // The Foxglove client: CDR; subscribes to odometry and voxels by the channel ids advertised.
  fg.set_option(websocket::stream_base::decorator([](websocket::request_type& req) { req.set(beast::http::field::sec_websocket_protocol, "foxglove.websocket.v1"); }));
  fg.next_layer().connect(r2.resolve("127.0.0.1", std::to_string(foxglove_port)));
  fg.handshake("127.0.0.1", "/");
  std::uint32_t odom_sub = 1, voxel_sub = 2;
  std::thread t1([&] {
    read_loop(rb, stop, [&](const std::string& frame, bool) {
      const std::int64_t t = now_ns();
      const Json j = Json::parse(frame, nullptr, false);
      if (!j.is_object() || j.value("op", "") != "publish") return;
      std::lock_guard<std::mutex> lock(mutex);
      json_rx.bytes += static_cast<double>(frame.size());
      if (j["topic"] == "/bench_foxglove/robot/odometry") {
        const auto& s = j["msg"]["header"]["stamp"];
        const std::int64_t stamp = s["sec"].get<std::int64_t>() * 1000000000 + s["nanosec"].get<std::int64_t>();
        json_rx.odometry_latency_ms.push_back((t - stamp) * 1e-6);
      } else {
        ++json_rx.voxel_messages;
      }
    });
  });
  std::thread t2([&] {
    read_loop(fg, stop, [&](const std::string& frame, bool binary) {
      const std::int64_t t = now_ns();
      if (!binary) {
        const Json j = Json::parse(frame, nullptr, false);
        if (j.is_object() && j.value("op", "") == "advertise") {
          Json subs = Json::array();
          for (const auto& c : j["channels"]) {
            if (c["topic"] == "/bench_foxglove/robot/odometry") subs.push_back({{"id", odom_sub}, {"channelId", c["id"]}});
            if (c["topic"] == "/bench_foxglove/map/voxels") subs.push_back({{"id", voxel_sub}, {"channelId", c["id"]}});
          }
          fg.write(net::buffer(Json{{"op", "subscribe"}, {"subscriptions", subs}}.dump()));
          fg.binary(true);
        }
        return;
      }
      if (frame.size() < 13 || frame[0] != 1) return;  // time frames and the like
      std::uint32_t sub = 0;
      std::memcpy(&sub, frame.data() + 1, 4);
      std::lock_guard<std::mutex> lock(mutex);
      cdr_rx.bytes += static_cast<double>(frame.size());
      if (sub == odom_sub && frame.size() >= 13 + 12) {
        // CDR: 4 bytes of encapsulation, then Header.stamp: int32 sec, uint32 nanosec.
        std::int32_t sec = 0;
        std::uint32_t nsec = 0;
        std::memcpy(&sec, frame.data() + 13 + 4, 4);
        std::memcpy(&nsec, frame.data() + 13 + 8, 4);
        cdr_rx.odometry_latency_ms.push_back((t - (std::int64_t(sec) * 1000000000 + nsec)) * 1e-6);
      } else if (sub == voxel_sub) {
        ++cdr_rx.voxel_messages;
      }
    });
  });
  std::this_thread::sleep_for(std::chrono::seconds(1));
  {
    std::lock_guard<std::mutex> lock(mutex);
    json_rx = Received{};
    cdr_rx = Received{};
  }
  // The flight's traffic for `seconds`.
  sensor_msgs::msg::PointCloud2 vx;
  vx.header().frame_id("world");
  vx.height(1);
  vx.width(50000);
  vx.point_step(16);
  const char* names[4] = {"x", "y", "z", "source"};
  for (std::uint32_t i = 0; i < 4; ++i) {
    sensor_msgs::msg::PointField f;
    f.name(names[i]);
    f.offset(4 * i);
    f.datatype(i < 3 ? 7 : 6);
    f.count(1);
    vx.fields().push_back(f);
  }
  vx.data().resize(50000 * 16);
  for (std::size_t i = 0; i < 50000; ++i) {
    const float xyz[3] = {float(i % 100) * 0.05f, float((i / 100) % 100) * 0.05f, float(i / 10000) * 0.05f};
    const std::uint32_t src = 1;
    std::memcpy(&vx.data()[i * 16], xyz, 12);
    std::memcpy(&vx.data()[i * 16 + 12], &src, 4);
  }
  nav_msgs::msg::Odometry o;
  o.header().frame_id("world");
  o.pose().pose().orientation().w(1);
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  int tick = 0;
  while (std::chrono::steady_clock::now() - start < std::chrono::duration<double>(seconds)) {
    o.header(mri::msg::header(now_ns(), "world"));
    odom.write(o);
    if (tick++ % 20 == 0) voxels.write(vx);
    next += std::chrono::milliseconds(10);
    std::this_thread::sleep_until(next);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  stop.store(true);
  beast::error_code ec;
  rb.next_layer().socket().shutdown(tcp::socket::shutdown_both, ec);
  fg.next_layer().socket().shutdown(tcp::socket::shutdown_both, ec);
  t1.join();
  t2.join();
  kill(gateway, SIGTERM);
  kill(bridge, SIGTERM);
  waitpid(gateway, nullptr, 0);
  waitpid(bridge, nullptr, 0);

  const double sent_odometry = seconds * 100, sent_voxels = seconds * 5;
  std::printf("odometry, 100 Hz, stamp to arrival (ms): rosbridge JSON median %.2f p99 %.2f (%zu of %.0f); Foxglove CDR median %.2f p99 %.2f (%zu)\n",
              percentile(json_rx.odometry_latency_ms, 0.5), percentile(json_rx.odometry_latency_ms, 0.99), json_rx.odometry_latency_ms.size(),
              sent_odometry, percentile(cdr_rx.odometry_latency_ms, 0.5), percentile(cdr_rx.odometry_latency_ms, 0.99),
              cdr_rx.odometry_latency_ms.size());
  std::printf("map/voxels, 800 kB at 5 Hz: rosbridge JSON %ld of %.0f (%.1f MB/s on the wire); Foxglove CDR %ld (%.1f MB/s)\n", json_rx.voxel_messages,
              sent_voxels, json_rx.bytes / seconds / 1e6, cdr_rx.voxel_messages, cdr_rx.bytes / seconds / 1e6);
  const double fg_p99 = percentile(cdr_rx.odometry_latency_ms, 0.99), rb_p99 = percentile(json_rx.odometry_latency_ms, 0.99);
  mri::bench::goal("foxglove", "odometry stamp -> Foxglove client, p99", mri::bench::fmt("%.2f ms", fg_p99), "<= rosbridge JSON's",
                   mri::bench::fmt("%.2f ms (rosbridge JSON)", rb_p99), !cdr_rx.odometry_latency_ms.empty() && fg_p99 <= rb_p99);
  mri::bench::goal("foxglove", "map/voxels at 5 Hz to a Foxglove client", mri::bench::fmt("%.1f per s", cdr_rx.voxel_messages / seconds),
                   ">= rosbridge JSON's", mri::bench::fmt("%.1f per s (rosbridge JSON)", json_rx.voxel_messages / seconds),
                   cdr_rx.voxel_messages >= json_rx.voxel_messages);
  return 0;
}
