#include "transport.hpp"

#include <websocketpp/config/asio.hpp>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include <atomic>
#include <chrono>
#include <map>
#include <thread>
#include <type_traits>

#include "auth.hpp"

namespace flexstereo::bridge {

namespace {

using Hdl = websocketpp::connection_hdl;
namespace asio = boost::asio;

/// A client that does not answer the close handshake must not hold the process longer than this.
constexpr std::chrono::milliseconds kCloseGrace{1000};
constexpr std::chrono::milliseconds kClosePoll{10};
/// Floor of websocketpp's frame size cap: client requests are small JSON, but never refuse those.
constexpr std::size_t kMinMessageCap = 1u << 16;
/// A client message frame: opcode + u32 channel id before the payload.
constexpr std::size_t kClientFrameHeader = 5;

void set_nodelay(asio::ip::tcp::socket& s) {
  boost::system::error_code ec;
  s.set_option(asio::ip::tcp::no_delay(true), ec);
}
void set_nodelay(asio::ssl::stream<asio::ip::tcp::socket>& s) { set_nodelay(s.next_layer()); }

/// Bytes on their way to one client: posted to the io thread but not yet handed to websocketpp, plus
/// websocketpp's own queue as last read on the io thread (only read there: it is not synchronised).
struct Backlog {
  std::atomic<std::size_t> posted{0};
  std::atomic<std::size_t> queued{0};
  std::atomic<bool> refresh_pending{false};
};

template <class Config>
class WsLink : public Link {
  using ConPtr = typename websocketpp::server<Config>::connection_ptr;

 public:
  WsLink(ConPtr con, asio::io_service& io) : con_(std::move(con)), io_(io) {}
  void post(std::string frame, bool binary) override {
    const std::size_t n = frame.size();
    backlog_->posted += n;
    auto shared = std::make_shared<std::string>(std::move(frame));
    const auto op = binary ? websocketpp::frame::opcode::binary : websocketpp::frame::opcode::text;
    // The lambda owns what it touches: it may run after the client (and this link) are gone.
    io_.post([con = con_, backlog = backlog_, shared, op, n] {
      if (con->get_state() == websocketpp::session::state::open) con->send(*shared, op);  // error: closing
      backlog->posted -= n;
      backlog->queued = con->get_buffered_amount();
    });
  }
  void refresh() override {
    if (backlog_->refresh_pending.exchange(true)) return;
    io_.post([con = con_, backlog = backlog_] {
      backlog->queued = con->get_buffered_amount();
      backlog->refresh_pending = false;
    });
  }
  std::size_t backlog() const override { return backlog_->posted + backlog_->queued; }
  void close(const std::string& reason) override {  // io thread
    websocketpp::lib::error_code ec;
    con_->close(websocketpp::close::status::going_away, reason, ec);
  }

 private:
  ConPtr con_;
  asio::io_service& io_;
  std::shared_ptr<Backlog> backlog_ = std::make_shared<Backlog>();
};

template <class Config>
class WsTransport : public Transport {
  using WsServer = websocketpp::server<Config>;

 public:
  WsTransport(Sessions& sessions, std::shared_ptr<asio::ssl::context> tls) : sessions_(sessions) {
    const ServerOptions& opt = sessions.options();
    ws_.clear_access_channels(websocketpp::log::alevel::all);
    ws_.clear_error_channels(websocketpp::log::elevel::all);
    ws_.init_asio();
    ws_.set_reuse_addr(true);
    // A frame over the cap closes that connection (1009), not the server.
    ws_.set_max_message_size(std::max(kMinMessageCap, opt.client_publish.max_message_bytes + kClientFrameHeader));
    ws_.set_socket_init_handler([](Hdl, auto& s) { set_nodelay(s); });
    if constexpr (std::is_same_v<Config, websocketpp::config::asio_tls>) {
      ws_.set_tls_init_handler([tls](Hdl) { return tls; });
    }
    ws_.set_validate_handler([this](Hdl h) { return validate(h); });
    ws_.set_open_handler([this](Hdl h) { on_open(h); });
    ws_.set_close_handler([this](Hdl h) { on_close(h); });
    ws_.set_fail_handler([this](Hdl h) {
      if (!ws_.is_listening()) return;  // the pending accept, cancelled at shutdown
      const auto con = ws_.get_con_from_hdl(h);
      sessions_.log(1, "connection from " + con->get_remote_endpoint() + " failed: " + con->get_ec().message());
    });
    ws_.set_message_handler([this](Hdl h, typename WsServer::message_ptr m) {
      try {
        const auto it = ids_.find(h);
        if (it == ids_.end()) return;
        if (m->get_opcode() == websocketpp::frame::opcode::text) sessions_.on_text(it->second, m->get_payload());
        else sessions_.on_binary(it->second, m->get_payload());
      } catch (const std::exception& e) {  // never let a client's request take the io thread down
        sessions_.log(2, std::string("request failed: ") + e.what());
      }
    });

    const std::string where = opt.address + ":" + std::to_string(opt.port);
    boost::system::error_code ec;
    const auto addr = asio::ip::make_address(opt.address, ec);
    if (ec) throw std::runtime_error("bridge: address '" + opt.address + "' is not an IP address");
    websocketpp::lib::error_code wec;
    ws_.listen(asio::ip::tcp::endpoint(addr, opt.port), wec);
    if (wec) throw std::runtime_error("bridge: cannot listen on " + where + ": " + wec.message());
    ws_.start_accept(wec);
    if (wec) throw std::runtime_error("bridge: cannot accept on " + where + ": " + wec.message());
    bound_port_ = ws_.get_local_endpoint(ec).port();
    io_ = std::thread([this] {
      try {
        ws_.run();
      } catch (const std::exception& e) {
        sessions_.log(2, std::string("io thread stopped: ") + e.what());
      }
    });
  }

  ~WsTransport() override {
    ws_.get_io_service().post([this] {
      websocketpp::lib::error_code ec;
      ws_.stop_listening(ec);
      for (auto& link : sessions_.links()) link->close("server shutting down");
    });
    const auto deadline = std::chrono::steady_clock::now() + kCloseGrace;
    while (std::chrono::steady_clock::now() < deadline && !ws_.stopped() && sessions_.count() > 0)
      std::this_thread::sleep_for(kClosePoll);
    ws_.stop();
    if (io_.joinable()) io_.join();
    sessions_.drop_clients();  // a connection must not outlive ws_'s io service
  }

  uint16_t port() const override { return bound_port_; }

 private:
  bool validate(Hdl h) {
    const auto con = ws_.get_con_from_hdl(h);
    const std::string remote = con->get_remote_endpoint();
    const ServerOptions& opt = sessions_.options();
    if (!opt.auth_token.empty()) {
      const std::string token = presented_token(con->get_resource(), con->get_request_header("Authorization"));
      if (!same_secret(token, opt.auth_token)) {
        sessions_.log(1, "rejected " + remote + ": " + (token.empty() ? "no token" : "wrong token"));
        con->set_status(websocketpp::http::status_code::unauthorized);
        return false;
      }
    }
    for (const auto& p : con->get_requested_subprotocols()) {
      if (p == protocol::kSubprotocolV1 || p == protocol::kSubprotocolSdk) {
        con->select_subprotocol(p);
        return true;
      }
    }
    sessions_.log(1, "rejected " + remote + ": no supported subprotocol (" + protocol::kSubprotocolV1 + " or " +
                         protocol::kSubprotocolSdk + ") requested");
    con->set_status(websocketpp::http::status_code::bad_request);
    return false;
  }

  void on_open(Hdl h) {
    const auto con = ws_.get_con_from_hdl(h);
    ids_[h] = sessions_.open(std::make_shared<WsLink<Config>>(con, ws_.get_io_service()), con->get_remote_endpoint(),
                             con->get_subprotocol());
  }

  void on_close(Hdl h) {
    const auto it = ids_.find(h);
    if (it == ids_.end()) return;
    const uint64_t id = it->second;
    ids_.erase(it);
    sessions_.close(id);
  }

  Sessions& sessions_;
  WsServer ws_;
  std::thread io_;
  uint16_t bound_port_ = 0;
  std::map<Hdl, uint64_t, std::owner_less<Hdl>> ids_;  // io thread only
};

}  // namespace

std::unique_ptr<Transport> make_transport(Sessions& sessions, std::shared_ptr<asio::ssl::context> tls) {
  if (tls) return std::make_unique<WsTransport<websocketpp::config::asio_tls>>(sessions, std::move(tls));
  return std::make_unique<WsTransport<websocketpp::config::asio>>(sessions, nullptr);
}

}  // namespace flexstereo::bridge
