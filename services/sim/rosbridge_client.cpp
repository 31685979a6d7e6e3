#include "rosbridge_client.hpp"

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <condition_variable>
#include <future>
#include <mutex>
#include <thread>

namespace mri::sim {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

struct RosbridgeClient::Socket {
  explicit Socket(net::io_context& io) : ws(io), resolver(io) {}
  websocket::stream<beast::tcp_stream> ws;
  tcp::resolver resolver;
  beast::flat_buffer buffer;
};

RosbridgeClient::RosbridgeClient(net::io_context& io) : io_(io) {}

RosbridgeClient::~RosbridgeClient() {
  if (socket_) {
    beast::error_code ec;
    beast::get_lowest_layer(socket_->ws).socket().close(ec);
  }
}

void RosbridgeClient::open(const std::string& host, int port, const std::string& token, std::function<void(const std::string&)> done) {
  drop();
  auto s = std::make_shared<Socket>(io_);
  socket_ = s;
  const std::string service = std::to_string(port), target = token.empty() ? "/" : "/?token=" + token;
  s->resolver.async_resolve(host, service, [this, s, host, service, target, done](beast::error_code ec, tcp::resolver::results_type r) {
    if (ec) return done("resolve: " + ec.message());
    beast::get_lowest_layer(s->ws).async_connect(r, [this, s, host, service, target, done](beast::error_code ec2, const tcp::endpoint&) {
      if (ec2) return done("connect: " + ec2.message());
      s->ws.async_handshake(host + ":" + service, target, [this, s, done](beast::error_code ec3) {
        if (ec3) return done("handshake: " + ec3.message());
        if (s != socket_) return done("replaced by a newer connection");
        open_ = true;
        done("");
      });
    });
  });
}

void RosbridgeClient::read(std::function<void(const std::string&)> on_message, std::function<void(const std::string&)> on_end) {
  auto s = socket_;
  if (!s) return on_end("not connected");
  s->ws.async_read(s->buffer, [this, s, on_message, on_end](beast::error_code ec, std::size_t) {
    if (s != socket_) return;  // a connection since replaced: its end is no news
    if (ec) {
      open_ = false;
      queue_.clear();
      return on_end(ec.message());
    }
    const std::string text = beast::buffers_to_string(s->buffer.data());
    s->buffer.consume(s->buffer.size());
    on_message(text);
    if (s == socket_ && open_) read(on_message, on_end);
  });
}

bool RosbridgeClient::send(std::string text) {
  if (!open_) return false;
  queue_.push_back(std::move(text));
  if (queue_.size() == 1) write_next();
  return true;
}

void RosbridgeClient::write_next() {
  auto s = socket_;
  s->ws.async_write(net::buffer(queue_.front()), [this, s](beast::error_code ec, std::size_t) {
    if (s != socket_) return;
    if (ec) {
      queue_.clear();
      return;
    }
    queue_.pop_front();
    if (!queue_.empty()) write_next();
  });
}

void RosbridgeClient::drop() {
  open_ = false;
  queue_.clear();
  if (!socket_) return;
  beast::error_code ec;
  auto& sock = beast::get_lowest_layer(socket_->ws).socket();
  sock.shutdown(tcp::socket::shutdown_both, ec);
  sock.close(ec);
}

void RosbridgeClient::close() {
  if (!socket_) return;
  beast::error_code ec;
  if (open_ && socket_->ws.is_open()) socket_->ws.close(websocket::close_code::normal, ec);
  open_ = false;
  queue_.clear();
  beast::get_lowest_layer(socket_->ws).socket().close(ec);
}

// ------------------------------------------------------------------------------------ blocking

struct BlockingRosbridgeClient::State {
  net::io_context io;
  RosbridgeClient client{io};
  net::executor_work_guard<net::io_context::executor_type> work = net::make_work_guard(io);
  std::thread thread;
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<std::string> received;
  bool ended = false;
};

BlockingRosbridgeClient::BlockingRosbridgeClient() : state_(std::make_shared<State>()) {
  state_->thread = std::thread([s = state_.get()] { s->io.run(); });
}

BlockingRosbridgeClient::~BlockingRosbridgeClient() {
  close();
  state_->work.reset();
  state_->io.stop();
  state_->thread.join();
}

std::string BlockingRosbridgeClient::open(const std::string& host, int port, const std::string& token, std::chrono::milliseconds timeout) {
  State* s = state_.get();
  auto result = std::make_shared<std::optional<std::string>>();  // guarded by s->mutex
  net::post(s->io, [s, host, port, token, result] {
    s->client.open(host, port, token, [s, result](const std::string& error) {
      if (error.empty())
        s->client.read(
            [s](const std::string& text) {
              std::lock_guard<std::mutex> lock(s->mutex);
              s->received.push_back(text);
              s->changed.notify_all();
            },
            [s](const std::string&) {
              std::lock_guard<std::mutex> lock(s->mutex);
              s->ended = true;
              s->changed.notify_all();
            });
      std::lock_guard<std::mutex> lock(s->mutex);
      if (!*result) *result = error;
      s->changed.notify_all();
    });
  });
  std::unique_lock<std::mutex> lock(s->mutex);
  if (s->changed.wait_for(lock, timeout, [&] { return result->has_value(); })) return **result;
  *result = "timed out";  // a late handshake changes nothing now
  lock.unlock();
  std::promise<void> dropped;
  net::post(s->io, [s, &dropped] {
    s->client.drop();
    dropped.set_value();
  });
  dropped.get_future().wait();
  return "timed out";
}

bool BlockingRosbridgeClient::send(const std::string& text) {
  State* s = state_.get();
  std::promise<bool> sent;
  net::post(s->io, [s, &sent, text] { sent.set_value(s->client.send(text)); });
  return sent.get_future().get();
}

std::optional<std::string> BlockingRosbridgeClient::next(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(state_->mutex);
  state_->changed.wait_for(lock, timeout, [&] { return !state_->received.empty() || state_->ended; });
  if (state_->received.empty()) return std::nullopt;
  std::string text = std::move(state_->received.front());
  state_->received.pop_front();
  return text;
}

bool BlockingRosbridgeClient::ended() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  return state_->ended;
}

void BlockingRosbridgeClient::close() {
  State* s = state_.get();
  std::promise<void> closed;
  net::post(s->io, [s, &closed] {
    s->client.close();
    closed.set_value();
  });
  closed.get_future().wait();
}

}  // namespace mri::sim
