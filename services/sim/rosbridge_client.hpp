// A rosbridge v2 client's connection: a WebSocket to the gateway (or any rosbridge server) on an
// io_context the caller runs, with frames sent in order through a queue. It knows nothing of topics:
// the caller builds the JSON ops. The scripted person and the tests that speak to the gateway use it.
// No DDS.
#pragma once

#include <boost/asio/io_context.hpp>
#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace mri::sim {

class RosbridgeClient {
 public:
  explicit RosbridgeClient(boost::asio::io_context& io);
  ~RosbridgeClient();
  RosbridgeClient(const RosbridgeClient&) = delete;
  RosbridgeClient& operator=(const RosbridgeClient&) = delete;

  // Resolves host, connects and does the WebSocket handshake at "/" (with "?token=..." when token is
  // not empty). done("") when open, done(what failed) otherwise; on the io thread. A connection that
  // was open is dropped first.
  void open(const std::string& host, int port, const std::string& token, std::function<void(const std::string& error)> done);
  // Reads frames until the connection ends: on_message(text) for each, then on_end(why) once.
  void read(std::function<void(const std::string& text)> on_message, std::function<void(const std::string& why)> on_end);
  // Queues a frame (text); frames go out in order. false, and nothing queued, when not open.
  bool send(std::string text);
  // The link goes away as a radio link does: the socket closes without a close handshake, and what
  // was queued is lost.
  void drop();
  // A close handshake, then the socket closes.
  void close();
  bool is_open() const { return open_; }
  std::size_t queued() const { return queue_.size(); }

 private:
  struct Socket;
  void write_next();
  boost::asio::io_context& io_;
  std::shared_ptr<Socket> socket_;  // shared with its pending operations
  std::deque<std::string> queue_;
  bool open_ = false;
};

// The same connection for a test or a tool that waits: its own io thread, and a queue of what came.
class BlockingRosbridgeClient {
 public:
  BlockingRosbridgeClient();
  ~BlockingRosbridgeClient();
  // The error, or "" once open (reading starts at once).
  std::string open(const std::string& host, int port, const std::string& token = "",
                   std::chrono::milliseconds timeout = std::chrono::seconds(10));
  bool send(const std::string& text);
  // The next frame that came, or nullopt after timeout (or once the connection ended and none is left).
  std::optional<std::string> next(std::chrono::milliseconds timeout);
  bool ended() const;
  void close();

 private:
  struct State;
  std::shared_ptr<State> state_;
};

}  // namespace mri::sim
