#include "flexstereo/bridge/server.hpp"

#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include <atomic>
#include <chrono>
#include <limits>
#include <map>
#include <mutex>
#include <regex>
#include <set>
#include <stdexcept>
#include <thread>

#include "protocol.hpp"

namespace flexstereo::bridge {

namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
using Opcode = websocketpp::frame::opcode::value;

/// Bytes on their way to one client: posted to the io thread but not yet handed to websocketpp, plus
/// websocketpp's own queue as last read on the io thread (only read there: it is not synchronised).
struct Backlog {
  std::atomic<std::size_t> posted{0};
  std::atomic<std::size_t> queued{0};
  std::atomic<bool> refresh_pending{false};
  std::size_t total() const { return posted + queued; }
};

struct Subscription {
  uint32_t id = 0;
  int64_t last_sent_ns = std::numeric_limits<int64_t>::min();
};

struct Client {
  WsServer::connection_ptr con;
  std::string remote, subprotocol;
  std::shared_ptr<Backlog> backlog = std::make_shared<Backlog>();
  std::map<uint32_t, uint32_t> channel_of;         // subscription id -> channel id
  std::map<uint32_t, Subscription> subscriptions;  // channel id -> subscription
  uint64_t sent = 0, dropped = 0, rate_limited = 0;
};

struct Channel {
  ChannelInfo info;
  int64_t min_interval_ns = 0;  // 0: no rate limit
  std::shared_ptr<const std::string> last;  // latched channels: last payload
  uint64_t last_timestamp_ns = 0;
};

int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

struct Server::Impl {
  ServerOptions opt;
  std::vector<std::regex> rate_patterns;
  WsServer ws;
  std::thread io;
  uint16_t bound_port = 0;
  std::string session_id = std::to_string(std::chrono::system_clock::now().time_since_epoch().count());

  mutable std::mutex mutex;  // channels, clients, next_channel
  std::map<uint32_t, Channel> channels;
  std::map<Hdl, Client, std::owner_less<Hdl>> clients;
  uint32_t next_channel = 1;

  void log(int level, const std::string& text) const {
    if (opt.log) opt.log(level, text);
  }
  void demand(uint32_t channel, bool has) const {
    if (opt.on_demand) opt.on_demand(channel, has);
  }

  // Every send runs on the io thread (websocketpp's connection state is only touched there).
  void post_send(const Client& c, std::string payload, Opcode op) {
    const std::size_t n = payload.size();
    c.backlog->posted += n;
    auto shared = std::make_shared<std::string>(std::move(payload));
    ws.get_io_service().post([con = c.con, backlog = c.backlog, shared, op, n] {
      if (con->get_state() == websocketpp::session::state::open) con->send(*shared, op);  // error: closing
      backlog->posted -= n;
      backlog->queued = con->get_buffered_amount();
    });
  }
  // Over budget, nothing is posted: re-read websocketpp's queue so a client that caught up resumes.
  void refresh_backlog(const Client& c) {
    if (c.backlog->refresh_pending.exchange(true)) return;
    ws.get_io_service().post([con = c.con, backlog = c.backlog] {
      backlog->queued = con->get_buffered_amount();
      backlog->refresh_pending = false;
    });
  }
  // Status replies are dropped over the limit too: a client spamming bad requests without reading
  // must not grow its queue without bound.
  void status(const Client& c, int level, const std::string& message) {
    if (c.backlog->total() > opt.send_limit_bytes) return;
    post_send(c, protocol::status(level, message), websocketpp::frame::opcode::text);
  }

  std::string advertise_all() const {
    std::vector<std::pair<uint32_t, const ChannelInfo*>> list;
    for (const auto& [id, ch] : channels) list.emplace_back(id, &ch.info);
    return protocol::advertise(list);
  }

  std::size_t subscribers_locked(uint32_t channel) const {
    std::size_t n = 0;
    for (const auto& [h, c] : clients) n += c.subscriptions.count(channel);
    return n;
  }

  bool validate(Hdl h) {
    auto con = ws.get_con_from_hdl(h);
    for (const auto& p : con->get_requested_subprotocols()) {
      if (p == protocol::kSubprotocolV1 || p == protocol::kSubprotocolSdk) {
        con->select_subprotocol(p);
        return true;
      }
    }
    log(1, "rejected " + con->get_remote_endpoint() + ": no supported subprotocol (" + protocol::kSubprotocolV1 +
               " or " + protocol::kSubprotocolSdk + ") requested");
    con->set_status(websocketpp::http::status_code::bad_request);
    return false;
  }

  void on_open(Hdl h) {
    std::lock_guard<std::mutex> lock(mutex);
    Client c;
    c.con = ws.get_con_from_hdl(h);
    c.remote = c.con->get_remote_endpoint();
    c.subprotocol = c.con->get_subprotocol();
    std::vector<std::string> capabilities;
    if (opt.time_capability) capabilities.push_back("time");
    post_send(c, protocol::server_info(opt.name, opt.metadata, session_id, capabilities), websocketpp::frame::opcode::text);
    post_send(c, advertise_all(), websocketpp::frame::opcode::text);
    log(0, "client " + c.remote + " connected (" + c.subprotocol + ")");
    clients.emplace(h, std::move(c));
  }

  void on_close(Hdl h) {
    std::vector<uint32_t> idle;
    {
      std::lock_guard<std::mutex> lock(mutex);
      const auto it = clients.find(h);
      if (it == clients.end()) return;
      log(0, "client " + it->second.remote + " disconnected (" + std::to_string(it->second.sent) + " sent, " +
                 std::to_string(it->second.dropped) + " dropped)");
      std::vector<uint32_t> had;
      for (const auto& [ch, s] : it->second.subscriptions) had.push_back(ch);
      clients.erase(it);
      for (uint32_t ch : had)
        if (subscribers_locked(ch) == 0) idle.push_back(ch);
    }
    for (uint32_t ch : idle) demand(ch, false);
  }

  void on_message(Hdl h, WsServer::message_ptr msg) {
    std::vector<std::pair<uint32_t, bool>> changes;
    {
      std::lock_guard<std::mutex> lock(mutex);
      const auto it = clients.find(h);
      if (it == clients.end()) return;
      Client& c = it->second;
      if (msg->get_opcode() != websocketpp::frame::opcode::text) {
        status(c, protocol::kError, "binary client messages are not supported (no clientPublish capability)");
        return;
      }
      const auto req = protocol::parse_request(msg->get_payload());
      for (const auto& e : req.errors) status(c, protocol::kError, e);
      for (const auto& [sub_id, channel] : req.subscriptions) subscribe(c, sub_id, channel, changes);
      for (uint32_t sub_id : req.subscription_ids) unsubscribe(c, sub_id, changes);
    }
    for (const auto& [ch, has] : changes) demand(ch, has);
  }

  void subscribe(Client& c, uint32_t sub_id, uint32_t channel, std::vector<std::pair<uint32_t, bool>>& changes) {
    const auto ch = channels.find(channel);
    if (ch == channels.end())
      return status(c, protocol::kError, "subscribe: unknown channel " + std::to_string(channel));
    if (c.channel_of.count(sub_id))
      return status(c, protocol::kError, "subscribe: subscription id " + std::to_string(sub_id) + " is in use");
    if (c.subscriptions.count(channel))
      return status(c, protocol::kError, "subscribe: already subscribed to channel " + std::to_string(channel));
    const bool first = subscribers_locked(channel) == 0;
    c.channel_of[sub_id] = channel;
    c.subscriptions[channel].id = sub_id;
    if (first) changes.emplace_back(channel, true);
    if (ch->second.last) {
      const auto& last = *ch->second.last;
      post_send(c, protocol::message_data(sub_id, ch->second.last_timestamp_ns,
                                          reinterpret_cast<const uint8_t*>(last.data()), last.size()),
                websocketpp::frame::opcode::binary);
      ++c.sent;
    }
  }

  void unsubscribe(Client& c, uint32_t sub_id, std::vector<std::pair<uint32_t, bool>>& changes) {
    const auto it = c.channel_of.find(sub_id);
    if (it == c.channel_of.end())
      return status(c, protocol::kWarning, "unsubscribe: no subscription " + std::to_string(sub_id));
    const uint32_t channel = it->second;
    c.subscriptions.erase(channel);
    c.channel_of.erase(it);
    if (subscribers_locked(channel) == 0) changes.emplace_back(channel, false);
  }
};

Server::Server(ServerOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.opt = std::move(options);
  for (const auto& r : d.opt.rate_limits) {
    if (!(r.max_rate_hz > 0.0)) throw std::invalid_argument("rate limit for '" + r.pattern + "' must be > 0 Hz");
    try {
      d.rate_patterns.emplace_back(r.pattern, std::regex::ECMAScript);
    } catch (const std::regex_error& e) {
      throw std::invalid_argument("rate limit pattern '" + r.pattern + "' is not a valid regex: " + e.what());
    }
  }
  d.ws.clear_access_channels(websocketpp::log::alevel::all);
  d.ws.clear_error_channels(websocketpp::log::elevel::all);
  d.ws.init_asio();
  d.ws.set_reuse_addr(true);
  // Client requests are small JSON; a bigger frame closes that connection (1009), not the server.
  d.ws.set_max_message_size(1u << 20);
  d.ws.set_socket_init_handler([](Hdl, boost::asio::ip::tcp::socket& s) {
    boost::system::error_code ec;
    s.set_option(boost::asio::ip::tcp::no_delay(true), ec);
  });
  d.ws.set_validate_handler([&d](Hdl h) { return d.validate(h); });
  d.ws.set_open_handler([&d](Hdl h) { d.on_open(h); });
  d.ws.set_close_handler([&d](Hdl h) { d.on_close(h); });
  d.ws.set_fail_handler([&d](Hdl h) {
    if (!d.ws.is_listening()) return;  // the pending accept, cancelled at shutdown
    d.log(1, "connection failed: " + d.ws.get_con_from_hdl(h)->get_ec().message());
  });
  d.ws.set_message_handler([&d](Hdl h, WsServer::message_ptr m) {
    try {
      d.on_message(h, m);
    } catch (const std::exception& e) {  // never let a client's request take the io thread down
      d.log(2, std::string("request failed: ") + e.what());
    }
  });

  const std::string where = d.opt.address + ":" + std::to_string(d.opt.port);
  boost::system::error_code ec;
  const auto addr = boost::asio::ip::make_address(d.opt.address, ec);
  if (ec) throw std::runtime_error("bridge: address '" + d.opt.address + "' is not an IP address");
  websocketpp::lib::error_code wec;
  d.ws.listen(boost::asio::ip::tcp::endpoint(addr, d.opt.port), wec);
  if (wec) throw std::runtime_error("bridge: cannot listen on " + where + ": " + wec.message());
  d.ws.start_accept(wec);
  if (wec) throw std::runtime_error("bridge: cannot accept on " + where + ": " + wec.message());
  d.bound_port = d.ws.get_local_endpoint(ec).port();
  d.io = std::thread([&d] {
    try {
      d.ws.run();
    } catch (const std::exception& e) {
      d.log(2, std::string("io thread stopped: ") + e.what());
    }
  });
}

Server::~Server() {
  Impl& d = *impl_;
  d.ws.get_io_service().post([&d] {
    websocketpp::lib::error_code ec;
    d.ws.stop_listening(ec);
    std::vector<WsServer::connection_ptr> open;
    {
      std::lock_guard<std::mutex> lock(d.mutex);
      for (auto& [h, c] : d.clients) open.push_back(c.con);
    }
    for (auto& con : open) con->close(websocketpp::close::status::going_away, "server shutting down", ec);
  });
  // A client that does not answer the close handshake must not hold the process: stop after a grace.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (std::chrono::steady_clock::now() < deadline && !d.ws.stopped()) {
    {
      std::lock_guard<std::mutex> lock(d.mutex);
      if (d.clients.empty()) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  d.ws.stop();
  if (d.io.joinable()) d.io.join();
}

uint16_t Server::port() const { return impl_->bound_port; }

uint32_t Server::add_channel(const ChannelInfo& info) {
  Impl& d = *impl_;
  std::lock_guard<std::mutex> lock(d.mutex);
  const uint32_t id = d.next_channel++;
  Channel& ch = d.channels[id];
  ch.info = info;
  for (std::size_t i = 0; i < d.rate_patterns.size(); ++i) {
    if (std::regex_match(info.topic, d.rate_patterns[i])) {
      ch.min_interval_ns = int64_t(1e9 / d.opt.rate_limits[i].max_rate_hz);
      break;
    }
  }
  const std::string msg = protocol::advertise({{id, &ch.info}});
  for (const auto& [h, c] : d.clients) d.post_send(c, msg, websocketpp::frame::opcode::text);
  return id;
}

void Server::remove_channel(uint32_t channel_id) {
  Impl& d = *impl_;
  std::lock_guard<std::mutex> lock(d.mutex);
  if (!d.channels.erase(channel_id)) return;
  const std::string msg = protocol::unadvertise({channel_id});
  for (auto& [h, c] : d.clients) {
    const auto s = c.subscriptions.find(channel_id);
    if (s != c.subscriptions.end()) {
      c.channel_of.erase(s->second.id);
      c.subscriptions.erase(s);
    }
    d.post_send(c, msg, websocketpp::frame::opcode::text);
  }
}

void Server::publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, std::size_t size) {
  Impl& d = *impl_;
  std::lock_guard<std::mutex> lock(d.mutex);
  const auto ch = d.channels.find(channel_id);
  if (ch == d.channels.end()) return;
  if (ch->second.info.latched) {
    ch->second.last = std::make_shared<const std::string>(reinterpret_cast<const char*>(data), size);
    ch->second.last_timestamp_ns = timestamp_ns;
  }
  const int64_t now = steady_ns();
  const std::size_t frame_bytes = protocol::kMessageHeaderBytes + size;
  for (auto& [h, c] : d.clients) {
    const auto s = c.subscriptions.find(channel_id);
    if (s == c.subscriptions.end()) continue;
    Subscription& sub = s->second;
    if (ch->second.min_interval_ns > 0 && sub.last_sent_ns != std::numeric_limits<int64_t>::min() &&
        now - sub.last_sent_ns < ch->second.min_interval_ns) {
      ++c.rate_limited;
      continue;
    }
    const std::size_t backlog = c.backlog->total();
    if (backlog > d.opt.send_limit_bytes || (frame_bytes >= d.opt.large_frame_bytes && backlog > d.opt.send_budget_bytes)) {
      ++c.dropped;
      d.refresh_backlog(c);
      continue;
    }
    sub.last_sent_ns = now;
    ++c.sent;
    d.post_send(c, protocol::message_data(sub.id, timestamp_ns, data, size), websocketpp::frame::opcode::binary);
  }
}

void Server::broadcast_status(int level, const std::string& message) {
  Impl& d = *impl_;
  std::lock_guard<std::mutex> lock(d.mutex);
  for (const auto& [h, c] : d.clients) d.status(c, level, message);
}

void Server::broadcast_time(uint64_t timestamp_ns) {
  Impl& d = *impl_;
  if (!d.opt.time_capability) return;
  std::lock_guard<std::mutex> lock(d.mutex);
  for (const auto& [h, c] : d.clients) {
    if (c.backlog->total() > d.opt.send_limit_bytes) continue;  // a client that stopped reading
    d.post_send(c, protocol::time(timestamp_ns), websocketpp::frame::opcode::binary);
  }
}

std::size_t Server::subscribers(uint32_t channel_id) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->subscribers_locked(channel_id);
}

std::vector<ClientStats> Server::clients() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::vector<ClientStats> out;
  for (const auto& [h, c] : impl_->clients)
    out.push_back({c.remote, c.subprotocol, c.sent, c.dropped, c.rate_limited, c.subscriptions.size()});
  return out;
}

}  // namespace flexstereo::bridge
