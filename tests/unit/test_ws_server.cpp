// The gateway's WebSocket/HTTP server on loopback, with a handler that echoes: frames in order, the
// target reaching the handler, files from the web root (and nothing outside it), and a frame beyond
// the read limit counted and the connection closed.
#include <gtest/gtest.h>

#include <boost/beast/http.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

#include "rosbridge_client.hpp"
#include "ws_server.hpp"

using namespace mri::gateway;
using namespace std::chrono_literals;
namespace net = boost::asio;
namespace http = boost::beast::http;

namespace {

struct Echo {
  int frames = 0;
};

class EchoHandler : public WsHandler<Echo> {
 public:
  Echo new_session() override { return Echo{}; }
  void opened(const std::shared_ptr<Connection>& c, const std::string& target) override {
    std::lock_guard<std::mutex> l(mutex);
    targets.push_back(target);
    (void)c;
  }
  void closed(const std::shared_ptr<Connection>&) override {
    std::lock_guard<std::mutex> l(mutex);
    ++closes;
  }
  void frame(const std::shared_ptr<Connection>& c, const std::string& bytes, bool) override {
    ++c->frames;
    c->send(std::make_shared<const std::string>(std::to_string(c->frames) + ":" + bytes));
  }
  void count(const char* counter) override {
    std::lock_guard<std::mutex> l(mutex);
    ++counts[counter];
  }
  std::mutex mutex;
  std::vector<std::string> targets;
  int closes = 0;
  std::map<std::string, int> counts;
};

struct Rig {
  net::io_context io;
  EchoHandler handler;
  std::unique_ptr<WsServer<Echo>> server;
  std::thread thread;
  explicit Rig(WsServerParams p) {
    server = std::make_unique<WsServer<Echo>>(io, p, handler);
    server->start();
    thread = std::thread([this] { io.run(); });
  }
  ~Rig() {
    net::post(io, [this] { server->stop(); });
    io.stop();
    thread.join();
  }
};

std::pair<int, std::string> http_get(int port, const std::string& target) {
  net::io_context io;
  net::ip::tcp::socket socket(io);
  socket.connect({net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)});
  http::request<http::empty_body> req{http::verb::get, target, 11};
  req.set(http::field::host, "127.0.0.1");
  http::write(socket, req);
  boost::beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(socket, buffer, res);
  return {static_cast<int>(res.result_int()), res.body()};
}

}  // namespace

TEST(WsServer, EchoesFramesInOrderAndPassesTheTargetToTheHandler) {
  Rig rig(WsServerParams{});
  ASSERT_GT(rig.server->port(), 0);
  mri::sim::BlockingRosbridgeClient c;
  ASSERT_EQ(c.open("127.0.0.1", rig.server->port(), "secret"), "");
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(c.send("m" + std::to_string(i)));
  for (int i = 0; i < 20; ++i) {
    const auto reply = c.next(3s);
    ASSERT_TRUE(reply.has_value()) << i;
    EXPECT_EQ(*reply, std::to_string(i + 1) + ":m" + std::to_string(i));
  }
  std::lock_guard<std::mutex> l(rig.handler.mutex);
  ASSERT_EQ(rig.handler.targets.size(), 1u);
  EXPECT_EQ(rig.handler.targets[0], "/?token=secret");
}

TEST(WsServer, ServesTheWebRootAndNothingOutsideIt) {
  const std::filesystem::path root = std::filesystem::path(::testing::TempDir()) / ("ws_root_" + std::to_string(::getpid()));
  std::filesystem::create_directories(root);
  std::ofstream(root / "index.html") << "<p>hello</p>";
  std::ofstream(root.parent_path() / "secret.txt") << "no";
  WsServerParams p;
  p.web_root = root.string();
  Rig rig(p);
  auto [status, body] = http_get(rig.server->port(), "/");
  EXPECT_EQ(status, 200);
  EXPECT_EQ(body, "<p>hello</p>");
  EXPECT_EQ(http_get(rig.server->port(), "/index.html?x=1").first, 200);
  EXPECT_EQ(http_get(rig.server->port(), "/../secret.txt").first, 404);
  EXPECT_EQ(http_get(rig.server->port(), "/missing.js").first, 404);
  std::filesystem::remove_all(root);
}

TEST(WsServer, AFrameBeyondTheReadLimitIsCountedAndClosesTheConnection) {
  WsServerParams p;
  p.max_frame_bytes = 64;  // frames up to 1 KiB are read
  Rig rig(p);
  mri::sim::BlockingRosbridgeClient c;
  ASSERT_EQ(c.open("127.0.0.1", rig.server->port()), "");
  ASSERT_TRUE(c.send(std::string(1000, 'a')));  // within 16x: read, and echoed
  EXPECT_TRUE(c.next(3s).has_value());
  ASSERT_TRUE(c.send(std::string(5000, 'b')));
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (!c.ended() && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(10ms);
  EXPECT_TRUE(c.ended());
  std::lock_guard<std::mutex> l(rig.handler.mutex);
  EXPECT_EQ(rig.handler.counts["rejected.oversize"], 1);
  EXPECT_EQ(rig.handler.closes, 1);
}
