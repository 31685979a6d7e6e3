// A WebSocket server with a small static HTTP side, for rosbridge-style services: it accepts on one
// port, serves files from a web root to plain HTTP requests, upgrades WebSocket requests, reads
// frames up to a limit and sends through a bounded queue per client (a slow client loses its own
// oldest frames, never anyone else's time). It knows nothing of rosbridge: a handler receives the
// connections and their frames. Sockets, no DDS.
//
// Session is the handler's state per client; a connection is a Session (it derives from it), so the
// handler keeps nothing beside it.
#pragma once

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cstring>
#include <deque>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>

namespace mri::gateway {

struct WsServerParams {
  std::string bind_address = "127.0.0.1";
  int port = 0;                               // 0: one the system picks (see WsServer::port)
  std::size_t max_frame_bytes = 1 << 20;      // frames up to 16x this are read (and may be refused);
                                              // beyond, the WebSocket closes with 1009
  std::size_t max_queue = 256;                // frames queued per client
  std::size_t max_queue_bytes = 64u << 20;    // bytes queued per client
  std::string web_root;                       // files for plain HTTP GETs; empty: 404 for all
  std::string subprotocol;                    // named in the handshake's answer when the client offers it
};

template <class Session>
class WsConnection;

template <class Session>
class WsHandler {
 public:
  using Connection = WsConnection<Session>;
  virtual ~WsHandler() = default;
  // The state of a client that has just connected (before its request is read).
  virtual Session new_session() = 0;
  // The WebSocket is open; target is the upgrade request's (path and query). On the io thread, as
  // every call here is.
  virtual void opened(const std::shared_ptr<Connection>& c, const std::string& target) = 0;
  virtual void closed(const std::shared_ptr<Connection>& c) = 0;
  virtual void frame(const std::shared_ptr<Connection>& c, const std::string& bytes, bool binary) = 0;
  // "clients.frames_dropped" (a full queue), "rejected.oversize" (a frame beyond the read limit).
  virtual void count(const char* counter) = 0;
};

template <class Session>
class WsConnection : public Session, public std::enable_shared_from_this<WsConnection<Session>> {
 public:
  WsConnection(Session session, boost::asio::ip::tcp::socket socket, const WsServerParams& params, WsHandler<Session>& handler, int id)
      : Session(std::move(session)), ws_(std::move(socket)), params_(params), handler_(handler), id_(id) {}

  void run() {
    namespace http = boost::beast::http;
    http::async_read(ws_.next_layer(), buffer_, request_,
                     [self = this->shared_from_this()](boost::beast::error_code ec, std::size_t) { self->on_request(ec); });
  }
  // Queues a frame (io thread). on_drop runs if the frame is dropped from a full queue unsent.
  void send(std::shared_ptr<const std::string> frame, bool binary = false, std::function<void()> on_drop = {}) {
    if (!open_) return;
    while (!queue_.empty() && (queue_.size() >= params_.max_queue || queued_bytes_ + frame->size() > params_.max_queue_bytes)) {
      Frame old = std::move(queue_.front());
      queue_.pop_front();
      queued_bytes_ -= old.data->size();
      handler_.count("clients.frames_dropped");
      if (old.on_drop) old.on_drop();
    }
    queued_bytes_ += frame->size();
    queue_.push_back(Frame{std::move(frame), binary, std::move(on_drop)});
    if (!writing_) write_next();
  }
  void close() {
    if (!open_) return;
    ws_.async_close(boost::beast::websocket::close_code::normal, [self = this->shared_from_this()](boost::beast::error_code) {});
  }
  int id() const { return id_; }
  std::size_t queued_frames() const { return queue_.size(); }
  std::function<void()> on_idle;  // the outgoing queue has drained

 private:
  struct Frame {
    std::shared_ptr<const std::string> data;
    bool binary = false;
    std::function<void()> on_drop;
  };

  void on_request(boost::beast::error_code ec) {
    namespace websocket = boost::beast::websocket;
    if (ec) return;
    if (!websocket::is_upgrade(request_)) return serve_http();
    target_ = std::string(request_.target());
    ws_.read_message_max(params_.max_frame_bytes * 16);
    if (!params_.subprotocol.empty()) {
      // Sec-WebSocket-Protocol: a comma-separated list of what the client speaks.
      const std::string offered(request_[boost::beast::http::field::sec_websocket_protocol]);
      bool offers = false;
      std::size_t at = 0;
      while (at <= offered.size()) {
        const std::size_t comma = std::min(offered.find(',', at), offered.size());
        std::string token = offered.substr(at, comma - at);
        token.erase(0, token.find_first_not_of(" \t"));
        token.erase(token.find_last_not_of(" \t") + 1);
        offers = offers || token == params_.subprotocol;
        at = comma + 1;
      }
      if (offers)
        ws_.set_option(websocket::stream_base::decorator([p = params_.subprotocol](websocket::response_type& res) {
          res.set(boost::beast::http::field::sec_websocket_protocol, p);
        }));
    }
    ws_.async_accept(request_, [self = this->shared_from_this()](boost::beast::error_code e) {
      if (e) return;
      self->open_ = true;
      self->handler_.opened(self, self->target_);
      self->read();
    });
  }

  // A file under the web root ("/" is index.html); 404 for anything else or a path with "..".
  void serve_http() {
    namespace http = boost::beast::http;
    auto res = std::make_shared<http::response<http::string_body>>();
    res->version(request_.version());
    res->keep_alive(false);
    std::string path(request_.target());
    path = path.substr(0, path.find('?'));
    if (path == "/") path = "/index.html";
    const std::string& root = params_.web_root;
    std::ifstream in(root + path, std::ios::binary);
    if (root.empty() || path.find("..") != std::string::npos || !in) {
      res->result(http::status::not_found);
      res->set(http::field::content_type, "text/plain");
      res->body() = "not found\n";
    } else {
      std::stringstream body;
      body << in.rdbuf();
      res->result(http::status::ok);
      const auto ends = [&](const char* ext) {
        return path.size() >= std::strlen(ext) && path.compare(path.size() - std::strlen(ext), std::string::npos, ext) == 0;
      };
      res->set(http::field::content_type, ends(".html") ? "text/html"
                                          : ends(".js") ? "text/javascript"
                                          : ends(".css") ? "text/css"
                                                         : "application/octet-stream");
      res->body() = body.str();
    }
    res->prepare_payload();
    http::async_write(ws_.next_layer(), *res, [self = this->shared_from_this(), res](boost::beast::error_code, std::size_t) {
      boost::beast::error_code ignored;
      self->ws_.next_layer().socket().shutdown(boost::asio::ip::tcp::socket::shutdown_send, ignored);
    });
  }

  void read() {
    buffer_.clear();
    ws_.async_read(buffer_, [self = this->shared_from_this()](boost::beast::error_code ec, std::size_t) {
      if (ec) {
        if (ec == boost::beast::websocket::error::message_too_big) self->handler_.count("rejected.oversize");
        if (self->open_) {
          self->open_ = false;
          self->handler_.closed(self);
        }
        return;
      }
      self->handler_.frame(self, boost::beast::buffers_to_string(self->buffer_.data()), !self->ws_.got_text());
      if (self->open_) self->read();
    });
  }

  void write_next() {
    if (queue_.empty() || !open_) {
      writing_ = false;
      if (open_ && on_idle) on_idle();  // may queue more
      return;
    }
    writing_ = true;
    Frame f = std::move(queue_.front());
    queue_.pop_front();
    queued_bytes_ -= f.data->size();
    ws_.text(!f.binary);
    auto data = f.data;
    ws_.async_write(boost::asio::buffer(*data), [self = this->shared_from_this(), data](boost::beast::error_code ec, std::size_t) {
      if (ec) {
        self->writing_ = false;
        return;
      }
      self->write_next();
    });
  }

  boost::beast::websocket::stream<boost::beast::tcp_stream> ws_;
  const WsServerParams& params_;
  WsHandler<Session>& handler_;
  int id_;
  std::string target_;
  boost::beast::flat_buffer buffer_;
  boost::beast::http::request<boost::beast::http::string_body> request_;
  std::deque<Frame> queue_;
  std::size_t queued_bytes_ = 0;
  bool writing_ = false;
  bool open_ = false;
};

// The listening side: binds at construction (throws boost::system::system_error when it cannot),
// accepts once start() is called, on the io_context's thread.
template <class Session>
class WsServer {
 public:
  WsServer(boost::asio::io_context& io, WsServerParams params, WsHandler<Session>& handler)
      : params_(std::move(params)), handler_(handler), acceptor_(io) {
    const boost::asio::ip::tcp::endpoint ep(boost::asio::ip::make_address(params_.bind_address),
                                            static_cast<unsigned short>(params_.port));
    acceptor_.open(ep.protocol());
    acceptor_.set_option(boost::asio::socket_base::reuse_address(true));
    acceptor_.bind(ep);
    acceptor_.listen();
    port_ = acceptor_.local_endpoint().port();
  }
  std::uint16_t port() const { return port_; }
  const WsServerParams& params() const { return params_; }
  void start() {
    acceptor_.async_accept([this](boost::beast::error_code ec, boost::asio::ip::tcp::socket socket) {
      if (ec) return;
      std::make_shared<WsConnection<Session>>(handler_.new_session(), std::move(socket), params_, handler_, ++next_id_)->run();
      start();
    });
  }
  // Stops accepting (io thread). Open connections stay: the handler closes the ones it holds.
  void stop() {
    boost::beast::error_code ec;
    acceptor_.close(ec);
  }

 private:
  WsServerParams params_;
  WsHandler<Session>& handler_;
  boost::asio::ip::tcp::acceptor acceptor_;
  std::uint16_t port_ = 0;
  int next_id_ = 0;
};

}  // namespace mri::gateway
