#pragma once
// A real WebSocket client (websocketpp) for the bridge tests: collects the server's JSON and binary
// frames; waits are bounded (a missing message fails the test instead of hanging it).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>
#include <websocketpp/client.hpp>
#include <websocketpp/config/asio_no_tls_client.hpp>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

namespace flexstereo::bridge::test {

class WsClient {
 public:
  using Ws = websocketpp::client<websocketpp::config::asio_client>;

  /// Connects to ws://127.0.0.1:port offering `subprotocol` (empty: none); check opened() / failed().
  explicit WsClient(uint16_t port, const std::string& subprotocol = "foxglove.websocket.v1") {
    ws_.clear_access_channels(websocketpp::log::alevel::all);
    ws_.clear_error_channels(websocketpp::log::elevel::all);
    ws_.init_asio();
    ws_.set_open_handler([this](websocketpp::connection_hdl) { set_state(1); });
    ws_.set_fail_handler([this](websocketpp::connection_hdl) { set_state(2); });
    ws_.set_close_handler([this](websocketpp::connection_hdl) { set_state(3); });
    ws_.set_message_handler([this](websocketpp::connection_hdl, Ws::message_ptr m) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (m->get_opcode() == websocketpp::frame::opcode::text)
        text_.push_back(nlohmann::json::parse(m->get_payload()));
      else
        binary_.push_back(m->get_payload());
      cv_.notify_all();
    });
    websocketpp::lib::error_code ec;
    con_ = ws_.get_connection("ws://127.0.0.1:" + std::to_string(port), ec);
    if (!subprotocol.empty()) con_->add_subprotocol(subprotocol);
    ws_.connect(con_);
    thread_ = std::thread([this] { ws_.run(); });
  }
  ~WsClient() {
    websocketpp::lib::error_code ec;
    if (wait_state(1, std::chrono::milliseconds(0))) {
      con_->close(websocketpp::close::status::normal, "", ec);
      wait_state(3, std::chrono::seconds(2));
    }
    ws_.stop();
    thread_.join();
  }

  /// 1 open, 2 failed, 3 closed; false on timeout.
  bool wait_state(int s, std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return state_ == s || (s == 1 && state_ > 1); }) && state_ == s;
  }
  /// The subprotocol the server selected (its handshake response header).
  std::string subprotocol() const { return con_->get_response_header("Sec-WebSocket-Protocol"); }
  void send(const std::string& text) { ws_.send(con_, text, websocketpp::frame::opcode::text); }
  void send(const nlohmann::json& j) { send(j.dump()); }
  void send_binary(const std::string& bytes) { ws_.send(con_, bytes, websocketpp::frame::opcode::binary); }

  /// The next JSON message with this op (others before it are skipped).
  std::optional<nlohmann::json> next_op(const std::string& op, std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
    std::unique_lock<std::mutex> lock(mutex_);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      while (!text_.empty()) {
        auto j = std::move(text_.front());
        text_.pop_front();
        if (j.value("op", "") == op) return j;
      }
      if (cv_.wait_until(lock, deadline) == std::cv_status::timeout && text_.empty()) return std::nullopt;
    }
  }
  std::optional<std::string> next_binary(std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, timeout, [&] { return !binary_.empty(); })) return std::nullopt;
    auto b = std::move(binary_.front());
    binary_.pop_front();
    return b;
  }
  std::size_t binary_count() {
    std::lock_guard<std::mutex> lock(mutex_);
    return binary_.size();
  }

 private:
  void set_state(int s) {
    std::lock_guard<std::mutex> lock(mutex_);
    state_ = s;
    cv_.notify_all();
  }
  Ws ws_;
  Ws::connection_ptr con_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable cv_;
  int state_ = 0;
  std::deque<nlohmann::json> text_;
  std::deque<std::string> binary_;
};

/// A client that completes the handshake, subscribes, and then never reads (tiny receive buffer).
class StalledClient {
 public:
  StalledClient(uint16_t port, uint32_t channel) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    int small = 4096;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(port);
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ok_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
    const std::string req = "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                            "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
                            "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n";
    ok_ = ok_ && ::send(fd_, req.data(), req.size(), 0) == ssize_t(req.size());
    std::string resp;
    char ch;
    while (ok_ && resp.find("\r\n\r\n") == std::string::npos && ::recv(fd_, &ch, 1, 0) == 1) resp += ch;
    ok_ = ok_ && resp.rfind("HTTP/1.1 101", 0) == 0;
    // A masked client text frame (RFC 6455 5.3), payload < 126 bytes.
    const std::string text = nlohmann::json{{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", channel}}}}}.dump();
    std::string frame = {char(0x81), char(0x80 | text.size()), 1, 2, 3, 4};
    for (std::size_t i = 0; i < text.size(); ++i) frame += char(text[i] ^ frame[2 + i % 4]);
    ok_ = ok_ && ::send(fd_, frame.data(), frame.size(), 0) == ssize_t(frame.size());
  }
  ~StalledClient() { ::close(fd_); }
  bool ok() const { return ok_; }

 private:
  int fd_ = -1;
  bool ok_ = false;
};

/// Little-endian fields of a message-data frame.
inline uint32_t frame_u32(const std::string& f, std::size_t at) {
  uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | uint8_t(f[at + i]);
  return v;
}
inline uint64_t frame_u64(const std::string& f, std::size_t at) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | uint8_t(f[at + i]);
  return v;
}

}  // namespace flexstereo::bridge::test
