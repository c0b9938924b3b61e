#include "flexstereo/bridge/server.hpp"

#include <websocketpp/config/asio.hpp>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <regex>
#include <set>
#include <stdexcept>
#include <thread>
#include <type_traits>

#include "protocol.hpp"

namespace flexstereo::bridge {

namespace {

using Hdl = websocketpp::connection_hdl;
using Opcode = websocketpp::frame::opcode::value;
namespace asio = boost::asio;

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

void set_nodelay(asio::ip::tcp::socket& s) {
  boost::system::error_code ec;
  s.set_option(asio::ip::tcp::no_delay(true), ec);
}
void set_nodelay(asio::ssl::stream<asio::ip::tcp::socket>& s) { set_nodelay(s.next_layer()); }

/// Equal-time comparison: a token check must not tell an attacker how many leading bytes were right.
bool same_secret(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i % std::max<std::size_t>(b.size(), 1)]);
  return diff == 0;
}

/// `token` from a request resource such as `/?token=abc&x=1` ("" if absent).
std::string query_token(const std::string& resource) {
  const auto q = resource.find('?');
  if (q == std::string::npos) return "";
  std::size_t i = q + 1;
  while (i < resource.size()) {
    const auto amp = resource.find('&', i);
    const std::string kv = resource.substr(i, amp == std::string::npos ? std::string::npos : amp - i);
    if (kv.rfind("token=", 0) == 0) return kv.substr(6);
    if (amp == std::string::npos) break;
    i = amp + 1;
  }
  return "";
}

/// What Server forwards to: one implementation per transport (ws:// or wss://).
class Backend {
 public:
  virtual ~Backend() = default;
  virtual uint16_t port() const = 0;
  virtual uint32_t add_channel(const ChannelInfo& info) = 0;
  virtual void remove_channel(uint32_t channel_id) = 0;
  virtual void publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, std::size_t size) = 0;
  virtual void broadcast_status(int level, const std::string& message) = 0;
  virtual void broadcast_time(uint64_t timestamp_ns) = 0;
  virtual std::size_t subscribers(uint32_t channel_id) const = 0;
  virtual std::vector<ClientStats> clients() const = 0;
  virtual uint32_t add_service(const ServiceInfo& info) = 0;
  virtual void remove_service(uint32_t service_id) = 0;
  virtual void answer(const ServiceCall& call, std::string frame, bool binary) = 0;
  virtual void set_connection_graph(const ConnectionGraph& graph) = 0;
  virtual void parameter_values(const ParameterRequest& request, const std::string& parameters_json) = 0;
};

template <class Config>
class WsBackend : public Backend {
  using WsServer = websocketpp::server<Config>;
  using ConPtr = typename WsServer::connection_ptr;

  struct Client {
    ConPtr con;
    uint64_t id = 0;
    std::string remote, subprotocol;
    std::shared_ptr<Backlog> backlog = std::make_shared<Backlog>();
    std::map<uint32_t, uint32_t> channel_of;         // subscription id -> channel id
    std::map<uint32_t, Subscription> subscriptions;  // channel id -> subscription
    std::map<uint32_t, ClientChannel> published;     // the client's advertised channel id -> channel
    double tokens = 0.0;                             // clientPublish / services token bucket
    int64_t tokens_at_ns = 0;
    bool graph = false;                              // subscribed to the connection graph
    uint64_t sent = 0, dropped = 0, rate_limited = 0, client_messages = 0, refused = 0, service_calls = 0;
  };

 public:
  explicit WsBackend(ServerOptions options, std::shared_ptr<asio::ssl::context> tls) : opt_(std::move(options)) {
    for (const auto& r : opt_.rate_limits) {
      if (!(r.max_rate_hz > 0.0)) throw std::invalid_argument("rate limit for '" + r.pattern + "' must be > 0 Hz");
      rate_patterns_.push_back(regex(r.pattern, "rate limit"));
    }
    for (const auto& t : opt_.client_publish.topics) publish_patterns_.push_back(regex(t, "client publish topic"));
    for (const auto& t : opt_.services) service_patterns_.push_back(regex(t, "service"));
    for (const auto& t : opt_.parameters) parameter_patterns_.push_back(regex(t, "parameter"));
    ws_.clear_access_channels(websocketpp::log::alevel::all);
    ws_.clear_error_channels(websocketpp::log::elevel::all);
    ws_.init_asio();
    ws_.set_reuse_addr(true);
    // Client requests are small JSON; a bigger frame closes that connection (1009), not the server.
    ws_.set_max_message_size(std::max<std::size_t>(1u << 16, opt_.client_publish.max_message_bytes + 5));
    ws_.set_socket_init_handler([](Hdl, auto& s) { set_nodelay(s); });
    if constexpr (std::is_same_v<Config, websocketpp::config::asio_tls>) {
      ws_.set_tls_init_handler([tls](Hdl) { return tls; });
    }
    ws_.set_validate_handler([this](Hdl h) { return validate(h); });
    ws_.set_open_handler([this](Hdl h) { on_open(h); });
    ws_.set_close_handler([this](Hdl h) { on_close(h); });
    ws_.set_fail_handler([this](Hdl h) {
      if (!ws_.is_listening()) return;  // the pending accept, cancelled at shutdown
      log(1, "connection from " + ws_.get_con_from_hdl(h)->get_remote_endpoint() +
                 " failed: " + ws_.get_con_from_hdl(h)->get_ec().message());
    });
    ws_.set_message_handler([this](Hdl h, typename WsServer::message_ptr m) {
      try {
        on_message(h, m);
      } catch (const std::exception& e) {  // never let a client's request take the io thread down
        log(2, std::string("request failed: ") + e.what());
      }
    });

    const std::string where = opt_.address + ":" + std::to_string(opt_.port);
    boost::system::error_code ec;
    const auto addr = asio::ip::make_address(opt_.address, ec);
    if (ec) throw std::runtime_error("bridge: address '" + opt_.address + "' is not an IP address");
    websocketpp::lib::error_code wec;
    ws_.listen(asio::ip::tcp::endpoint(addr, opt_.port), wec);
    if (wec) throw std::runtime_error("bridge: cannot listen on " + where + ": " + wec.message());
    ws_.start_accept(wec);
    if (wec) throw std::runtime_error("bridge: cannot accept on " + where + ": " + wec.message());
    bound_port_ = ws_.get_local_endpoint(ec).port();
    io_ = std::thread([this] {
      try {
        ws_.run();
      } catch (const std::exception& e) {
        log(2, std::string("io thread stopped: ") + e.what());
      }
    });
  }

  ~WsBackend() override {
    ws_.get_io_service().post([this] {
      websocketpp::lib::error_code ec;
      ws_.stop_listening(ec);
      std::vector<ConPtr> open;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        for (auto& [h, c] : clients_) open.push_back(c.con);
      }
      for (auto& con : open) con->close(websocketpp::close::status::going_away, "server shutting down", ec);
    });
    // A client that does not answer the close handshake must not hold the process: stop after a grace.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (std::chrono::steady_clock::now() < deadline && !ws_.stopped()) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (clients_.empty()) break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ws_.stop();
    if (io_.joinable()) io_.join();
  }

  uint16_t port() const override { return bound_port_; }

  uint32_t add_channel(const ChannelInfo& info) override {
    std::lock_guard<std::mutex> lock(mutex_);
    const uint32_t id = next_channel_++;
    Channel& ch = channels_[id];
    ch.info = info;
    for (std::size_t i = 0; i < rate_patterns_.size(); ++i) {
      if (std::regex_match(info.topic, rate_patterns_[i])) {
        ch.min_interval_ns = int64_t(1e9 / opt_.rate_limits[i].max_rate_hz);
        break;
      }
    }
    const std::string msg = protocol::advertise({{id, &ch.info}});
    for (const auto& [h, c] : clients_) post_send(c, msg, websocketpp::frame::opcode::text);
    return id;
  }

  void remove_channel(uint32_t channel_id) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!channels_.erase(channel_id)) return;
    const std::string msg = protocol::unadvertise({channel_id});
    for (auto& [h, c] : clients_) {
      const auto s = c.subscriptions.find(channel_id);
      if (s != c.subscriptions.end()) {
        c.channel_of.erase(s->second.id);
        c.subscriptions.erase(s);
      }
      post_send(c, msg, websocketpp::frame::opcode::text);
    }
  }

  void publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, std::size_t size) override {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto ch = channels_.find(channel_id);
    if (ch == channels_.end()) return;
    if (ch->second.info.latched) {
      ch->second.last = std::make_shared<const std::string>(reinterpret_cast<const char*>(data), size);
      ch->second.last_timestamp_ns = timestamp_ns;
    }
    const int64_t now = steady_ns();
    const std::size_t frame_bytes = protocol::kMessageHeaderBytes + size;
    for (auto& [h, c] : clients_) {
      const auto s = c.subscriptions.find(channel_id);
      if (s == c.subscriptions.end()) continue;
      Subscription& sub = s->second;
      if (ch->second.min_interval_ns > 0 && sub.last_sent_ns != std::numeric_limits<int64_t>::min() &&
          now - sub.last_sent_ns < ch->second.min_interval_ns) {
        ++c.rate_limited;
        continue;
      }
      const std::size_t backlog = c.backlog->total();
      if (backlog > opt_.send_limit_bytes || (frame_bytes >= opt_.large_frame_bytes && backlog > opt_.send_budget_bytes)) {
        ++c.dropped;
        refresh_backlog(c);
        continue;
      }
      sub.last_sent_ns = now;
      ++c.sent;
      post_send(c, protocol::message_data(sub.id, timestamp_ns, data, size), websocketpp::frame::opcode::binary);
    }
  }

  void broadcast_status(int level, const std::string& message) override {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [h, c] : clients_) status(c, level, message);
  }

  void broadcast_time(uint64_t timestamp_ns) override {
    if (!opt_.time_capability) return;
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [h, c] : clients_) {
      post_send(c, protocol::time(timestamp_ns), websocketpp::frame::opcode::binary);
    }
  }

  std::size_t subscribers(uint32_t channel_id) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return subscribers_locked(channel_id);
  }

  std::vector<ClientStats> clients() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<ClientStats> out;
    for (const auto& [h, c] : clients_)
      out.push_back({c.remote, c.subprotocol, c.sent, c.dropped, c.rate_limited, c.subscriptions.size(),
                     c.client_messages, c.refused, c.service_calls, c.id, c.backlog->total()});
    return out;
  }

  uint32_t add_service(const ServiceInfo& info) override {
    if (!std::any_of(service_patterns_.begin(), service_patterns_.end(),
                     [&](const std::regex& r) { return std::regex_match(info.name, r); }))
      return 0;
    std::lock_guard<std::mutex> lock(mutex_);
    const uint32_t id = next_service_++;
    const ServiceInfo& s = services_[id] = info;
    const std::string msg = protocol::advertise_services({{id, &s}});
    for (const auto& [h, c] : clients_) post_send(c, msg, websocketpp::frame::opcode::text);
    return id;
  }

  void remove_service(uint32_t service_id) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!services_.erase(service_id)) return;
    const std::string msg = protocol::unadvertise_services({service_id});
    for (const auto& [h, c] : clients_) post_send(c, msg, websocketpp::frame::opcode::text);
  }

  void answer(const ServiceCall& call, std::string frame, bool binary) override {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [h, c] : clients_) {
      if (c.id != call.client) continue;
      post_send(c, std::move(frame), binary ? websocketpp::frame::opcode::binary : websocketpp::frame::opcode::text);
      return;
    }
  }

  void parameter_values(const ParameterRequest& request, const std::string& parameters_json) override {
    if (request.set && request.id.empty()) return;
    nlohmann::json in = nlohmann::json::parse(parameters_json, nullptr, false), out = nlohmann::json::array();
    if (in.is_array())
      for (auto& p : in)
        if (p.is_object() && p.contains("name") && p["name"].is_string() && parameter_allowed(p["name"])) out.push_back(p);
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [h, c] : clients_)
      if (c.id == request.client) return post_send(c, protocol::parameter_values(out, request.id), websocketpp::frame::opcode::text);
  }

  void set_connection_graph(const ConnectionGraph& graph) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (graph == graph_) return;
    const std::string msg = protocol::connection_graph_update(graph, &graph_);
    graph_ = graph;
    for (const auto& [h, c] : clients_)
      if (c.graph) post_send(c, msg, websocketpp::frame::opcode::text);
  }

 private:
  static std::regex regex(const std::string& pattern, const char* what) {
    try {
      return std::regex(pattern, std::regex::ECMAScript);
    } catch (const std::regex_error& e) {
      throw std::invalid_argument(std::string(what) + " pattern '" + pattern + "' is not a valid regex: " + e.what());
    }
  }
  bool client_publish() const { return !publish_patterns_.empty(); }
  bool services() const { return !service_patterns_.empty(); }
  bool parameters() const { return !parameter_patterns_.empty(); }
  bool parameter_allowed(const std::string& name) const {
    return std::any_of(parameter_patterns_.begin(), parameter_patterns_.end(),
                       [&](const std::regex& r) { return std::regex_match(name, r); });
  }

  void log(int level, const std::string& text) const {
    if (opt_.log) opt_.log(level, text);
  }
  void demand(uint32_t channel, bool has) const {
    if (opt_.on_demand) opt_.on_demand(channel, has);
  }

  // Every send runs on the io thread (websocketpp's connection state is only touched there). Nothing
  // is queued for a client over send_limit_bytes, whatever the message: one that stopped reading (or
  // sends requests without reading the replies) must not grow its queue, and our memory, without bound.
  void post_send(const Client& c, std::string payload, Opcode op) {
    if (c.backlog->total() > opt_.send_limit_bytes) {
      refresh_backlog(c);
      return;
    }
    const std::size_t n = payload.size();
    c.backlog->posted += n;
    auto shared = std::make_shared<std::string>(std::move(payload));
    ws_.get_io_service().post([con = c.con, backlog = c.backlog, shared, op, n] {
      if (con->get_state() == websocketpp::session::state::open) con->send(*shared, op);  // error: closing
      backlog->posted -= n;
      backlog->queued = con->get_buffered_amount();
    });
  }
  // Over budget, nothing is posted: re-read websocketpp's queue so a client that caught up resumes.
  void refresh_backlog(const Client& c) {
    if (c.backlog->refresh_pending.exchange(true)) return;
    ws_.get_io_service().post([con = c.con, backlog = c.backlog] {
      backlog->queued = con->get_buffered_amount();
      backlog->refresh_pending = false;
    });
  }
  void status(const Client& c, int level, const std::string& message) {
    post_send(c, protocol::status(level, message), websocketpp::frame::opcode::text);
  }

  std::string advertise_all() const {
    std::vector<std::pair<uint32_t, const ChannelInfo*>> list;
    for (const auto& [id, ch] : channels_) list.emplace_back(id, &ch.info);
    return protocol::advertise(list);
  }

  std::size_t subscribers_locked(uint32_t channel) const {
    std::size_t n = 0;
    for (const auto& [h, c] : clients_) n += c.subscriptions.count(channel);
    return n;
  }

  bool validate(Hdl h) {
    auto con = ws_.get_con_from_hdl(h);
    const std::string remote = con->get_remote_endpoint();
    if (!opt_.auth_token.empty()) {
      std::string token = query_token(con->get_resource());
      const std::string header = con->get_request_header("Authorization");
      if (token.empty() && header.rfind("Bearer ", 0) == 0) token = header.substr(7);
      if (!same_secret(token, opt_.auth_token)) {
        log(1, "rejected " + remote + ": " + (token.empty() ? "no token" : "wrong token"));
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
    log(1, "rejected " + remote + ": no supported subprotocol (" + protocol::kSubprotocolV1 + " or " +
               protocol::kSubprotocolSdk + ") requested");
    con->set_status(websocketpp::http::status_code::bad_request);
    return false;
  }

  void on_open(Hdl h) {
    std::lock_guard<std::mutex> lock(mutex_);
    Client c;
    c.con = ws_.get_con_from_hdl(h);
    c.id = next_client_++;
    c.remote = c.con->get_remote_endpoint();
    c.subprotocol = c.con->get_subprotocol();
    c.tokens = opt_.client_publish.burst;
    c.tokens_at_ns = steady_ns();
    std::vector<std::string> capabilities;
    if (opt_.time_capability) capabilities.push_back("time");
    if (client_publish()) capabilities.push_back("clientPublish");
    if (services()) capabilities.push_back("services");
    if (parameters()) capabilities.push_back("parameters");
    if (opt_.connection_graph) capabilities.push_back("connectionGraph");
    post_send(c, protocol::server_info(opt_.name, opt_.metadata, session_id_, capabilities), websocketpp::frame::opcode::text);
    post_send(c, advertise_all(), websocketpp::frame::opcode::text);
    if (services()) {
      std::vector<std::pair<uint32_t, const ServiceInfo*>> list;
      for (const auto& [id, info] : services_) list.emplace_back(id, &info);
      post_send(c, protocol::advertise_services(list), websocketpp::frame::opcode::text);
    }
    log(0, "client " + c.remote + " connected (" + c.subprotocol + ")");
    clients_.emplace(h, std::move(c));
  }

  void on_close(Hdl h) {
    std::vector<uint32_t> idle;
    std::vector<ClientChannel> gone;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const auto it = clients_.find(h);
      if (it == clients_.end()) return;
      const Client& c = it->second;
      log(0, "client " + c.remote + " disconnected (" + std::to_string(c.sent) + " sent, " + std::to_string(c.dropped) +
                 " dropped, " + std::to_string(c.client_messages) + " messages published, " + std::to_string(c.refused) +
                 " refused)");
      std::vector<uint32_t> had;
      for (const auto& [ch, s] : c.subscriptions) had.push_back(ch);
      for (const auto& [id, ch] : c.published) gone.push_back(ch);
      clients_.erase(it);
      for (uint32_t ch : had)
        if (subscribers_locked(ch) == 0) idle.push_back(ch);
    }
    for (uint32_t ch : idle) demand(ch, false);
    for (const auto& ch : gone)
      if (opt_.on_client_unadvertise) opt_.on_client_unadvertise(ch);
  }

  void on_message(Hdl h, typename WsServer::message_ptr msg) {
    std::vector<std::pair<uint32_t, bool>> changes;
    std::vector<ClientChannel> unadvertised;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const auto it = clients_.find(h);
      if (it == clients_.end()) return;
      Client& c = it->second;
      if (msg->get_opcode() != websocketpp::frame::opcode::text) {
        const std::string& frame = msg->get_payload();
        if (!frame.empty() && uint8_t(frame[0]) == protocol::kOpServiceCallRequest) return service_call(c, frame);
        return client_message(c, frame);
      }
      // Requests go through the same bucket: a flood of JSON costs no more than a flood of data.
      if (!take_token(c)) return;
      const auto req = protocol::parse_request(msg->get_payload());
      for (const auto& e : req.errors) status(c, protocol::kError, e);
      for (const auto& [sub_id, channel] : req.subscriptions) subscribe(c, sub_id, channel, changes);
      for (uint32_t sub_id : req.subscription_ids) unsubscribe(c, sub_id, changes);
      for (const auto& a : req.advertised) advertise(c, a);
      if (req.op == protocol::Request::kSubscribeGraph) {
        if (!opt_.connection_graph) {
          status(c, protocol::kError, "subscribeConnectionGraph: this server has no connectionGraph capability");
        } else {
          c.graph = true;
          post_send(c, protocol::connection_graph_update(graph_, nullptr), websocketpp::frame::opcode::text);
        }
      }
      if (req.op == protocol::Request::kUnsubscribeGraph) c.graph = false;
      if (req.op == protocol::Request::kGetParameters || req.op == protocol::Request::kSetParameters)
        parameter_request(c, req);
      for (uint32_t id : req.channel_ids) {
        const auto p = c.published.find(id);
        if (p == c.published.end()) {
          status(c, protocol::kWarning, "unadvertise: no client channel " + std::to_string(id));
          continue;
        }
        log(0, "client " + c.remote + " unadvertised " + p->second.topic);
        unadvertised.push_back(p->second);
        c.published.erase(p);
      }
    }
    for (const auto& [ch, has] : changes) demand(ch, has);
    for (const auto& ch : unadvertised)
      if (opt_.on_client_unadvertise) opt_.on_client_unadvertise(ch);
  }

  /// Token bucket per client: sustained max_rate_hz, bursts of `burst`. Over it, the frame is dropped
  /// and counted, with no reply (a reply per dropped frame would feed the flood back).
  bool take_token(Client& c) {
    const int64_t now = steady_ns();
    const ClientPublishOptions& o = opt_.client_publish;
    c.tokens = std::min(o.burst, c.tokens + double(now - c.tokens_at_ns) * 1e-9 * o.max_rate_hz);
    c.tokens_at_ns = now;
    if (c.tokens < 1.0) {
      ++c.refused;
      return false;
    }
    c.tokens -= 1.0;
    return true;
  }

  void advertise(Client& c, const protocol::ClientAdvertisement& a) {
    if (!client_publish()) return status(c, protocol::kError, "advertise: this server has no clientPublish capability");
    const bool allowed = std::any_of(publish_patterns_.begin(), publish_patterns_.end(),
                                     [&](const std::regex& r) { return std::regex_match(a.topic, r); });
    std::string why;
    if (!allowed) why = "topic " + a.topic + " is not in the client_topic_whitelist";
    else if (a.encoding != "cdr") why = "encoding '" + a.encoding + "' (only cdr)";
    else if (c.published.count(a.id)) why = "client channel " + std::to_string(a.id) + " is advertised already";
    ClientChannel ch{c.id, c.remote, a.id, a.topic, a.schema_name};
    if (why.empty() && opt_.on_client_advertise && !opt_.on_client_advertise(ch, why) && why.empty()) why = "refused";
    if (!why.empty()) {
      log(1, "client " + c.remote + " refused to advertise " + a.topic + ": " + why);
      return status(c, protocol::kError, "advertise refused: " + why);
    }
    log(0, "client " + c.remote + " advertised " + a.topic + " (" + a.schema_name + ")");
    c.published.emplace(a.id, std::move(ch));
  }

  void client_message(Client& c, const std::string& frame) {
    if (!take_token(c)) return;
    if (!client_publish()) {
      ++c.refused;  // never acted on
      return status(c, protocol::kError, "binary client messages are not supported (no clientPublish capability)");
    }
    uint32_t id = 0;
    const uint8_t* data = nullptr;
    std::size_t size = 0;
    const auto p = protocol::parse_client_message(frame, id, data, size) ? c.published.find(id) : c.published.end();
    if (p == c.published.end() || size > opt_.client_publish.max_message_bytes) {
      ++c.refused;
      return status(c, protocol::kError, "client message refused: malformed, too large or on an unadvertised channel");
    }
    ++c.client_messages;
    if (opt_.on_client_message) opt_.on_client_message(p->second, data, size);
  }

  void parameter_request(Client& c, const protocol::Request& req) {
    const bool set = req.op == protocol::Request::kSetParameters;
    if (!parameters()) return status(c, protocol::kError, "get/setParameters: this server has no parameters capability");
    ParameterRequest r{c.id, c.remote, req.request_id, set, {}, ""};
    nlohmann::json values = nlohmann::json::array();
    for (std::size_t i = 0; i < req.parameter_names.size(); ++i) {
      const std::string& name = req.parameter_names[i];
      if (!parameter_allowed(name)) {
        if (set) status(c, protocol::kError, "setParameters: " + name + " is not in the param_whitelist");
        continue;  // a get does not say which names exist outside the allowlist
      }
      r.names.push_back(name);
      if (set) values.push_back(req.parameters[i]);
    }
    if (set && r.names.empty()) {  // nothing to set: answer at once (a set with an id is always answered)
      if (!r.id.empty()) post_send(c, protocol::parameter_values(nlohmann::json::array(), r.id), websocketpp::frame::opcode::text);
      return;
    }
    r.values_json = values.dump();
    if (opt_.on_parameter_request) opt_.on_parameter_request(r);
  }

  void service_call(Client& c, const std::string& frame) {
    if (!take_token(c)) return;
    ServiceCall call;
    if (!services()) {
      ++c.refused;  // never acted on
      return status(c, protocol::kError, "service calls are not supported (no services capability)");
    }
    if (!protocol::parse_service_call(frame, call) || call.payload.size() > opt_.client_publish.max_message_bytes) {
      ++c.refused;
      return status(c, protocol::kError, "service call refused: malformed or too large");
    }
    const auto s = services_.find(call.service_id);
    std::string why;
    if (s == services_.end()) why = "unknown service id " + std::to_string(call.service_id);
    else if (call.encoding != "cdr") why = "encoding '" + call.encoding + "' (only cdr)";
    if (!why.empty()) {
      ++c.refused;
      return post_send(c, protocol::service_call_failure(call.service_id, call.call_id, why), websocketpp::frame::opcode::text);
    }
    call.client = c.id;
    call.remote = c.remote;
    call.service = s->second.name;
    ++c.service_calls;
    if (opt_.on_service_call) opt_.on_service_call(call);
  }

  void subscribe(Client& c, uint32_t sub_id, uint32_t channel, std::vector<std::pair<uint32_t, bool>>& changes) {
    const auto ch = channels_.find(channel);
    if (ch == channels_.end()) return status(c, protocol::kError, "subscribe: unknown channel " + std::to_string(channel));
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
      post_send(c,
                protocol::message_data(sub_id, ch->second.last_timestamp_ns,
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

  ServerOptions opt_;
  std::vector<std::regex> rate_patterns_, publish_patterns_, service_patterns_, parameter_patterns_;
  WsServer ws_;
  std::thread io_;
  uint16_t bound_port_ = 0;
  std::string session_id_ = std::to_string(std::chrono::system_clock::now().time_since_epoch().count());

  mutable std::mutex mutex_;  // channels, clients, next ids
  std::map<uint32_t, Channel> channels_;
  std::map<Hdl, Client, std::owner_less<Hdl>> clients_;
  std::map<uint32_t, ServiceInfo> services_;
  ConnectionGraph graph_;
  uint32_t next_channel_ = 1, next_service_ = 1;
  uint64_t next_client_ = 1;
};

/// The TLS context, loaded once at start so a missing or bad file fails there, not at the first client.
std::shared_ptr<asio::ssl::context> make_tls_context(const TlsOptions& t) {
  auto ctx = std::make_shared<asio::ssl::context>(asio::ssl::context::tls_server);
  ctx->set_options(asio::ssl::context::default_workarounds | asio::ssl::context::no_sslv2 |
                   asio::ssl::context::no_sslv3 | asio::ssl::context::no_tlsv1 | asio::ssl::context::no_tlsv1_1 |
                   asio::ssl::context::single_dh_use);
  auto load = [](const std::string& what, const std::string& file, auto&& f) {
    if (!std::ifstream(file).good()) throw std::invalid_argument("bridge TLS: cannot read " + what + " '" + file + "'");
    try {
      f();
    } catch (const std::exception& e) {
      throw std::invalid_argument("bridge TLS: " + what + " '" + file + "': " + e.what());
    }
  };
  load("certificate file", t.cert_file, [&] { ctx->use_certificate_chain_file(t.cert_file); });
  if (t.key_file.empty()) throw std::invalid_argument("bridge TLS: a certificate needs its key file (keyfile)");
  load("key file", t.key_file, [&] { ctx->use_private_key_file(t.key_file, asio::ssl::context::pem); });
  if (!t.client_ca_file.empty()) {
    load("client CA file", t.client_ca_file, [&] { ctx->load_verify_file(t.client_ca_file); });
    ctx->set_verify_mode(asio::ssl::verify_peer | asio::ssl::verify_fail_if_no_peer_cert);
  }
  return ctx;
}

}  // namespace

struct Server::Impl {
  std::unique_ptr<Backend> backend;
};

Server::Server(ServerOptions options) : impl_(std::make_unique<Impl>()) {
  if (!options.client_publish.topics.empty() || !options.services.empty() || !options.parameters.empty()) {
    // An acting capability is a door into the aircraft: never without TLS and an authenticated client.
    const std::string what = !options.client_publish.topics.empty() ? "clientPublish"
                             : !options.services.empty()            ? "services"
                                                                    : "parameters";
    if (!options.tls.enabled())
      throw std::invalid_argument("bridge: " + what + " needs TLS (tls: true, certfile, keyfile)");
    if (options.auth_token.empty() && options.tls.client_ca_file.empty())
      throw std::invalid_argument("bridge: " + what + " needs client authentication (auth_token_file or client_ca_file)");
    if (!(options.client_publish.max_rate_hz > 0.0) || !(options.client_publish.burst >= 1.0))
      throw std::invalid_argument("bridge: client publish rate must be > 0 Hz with a burst >= 1");
  }
  if (options.tls.enabled()) {
    auto tls = make_tls_context(options.tls);
    impl_->backend = std::make_unique<WsBackend<websocketpp::config::asio_tls>>(std::move(options), std::move(tls));
  } else {
    impl_->backend = std::make_unique<WsBackend<websocketpp::config::asio>>(std::move(options), nullptr);
  }
}

Server::~Server() = default;

uint16_t Server::port() const { return impl_->backend->port(); }
uint32_t Server::add_channel(const ChannelInfo& info) { return impl_->backend->add_channel(info); }
void Server::remove_channel(uint32_t channel_id) { impl_->backend->remove_channel(channel_id); }
void Server::publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, std::size_t size) {
  impl_->backend->publish(channel_id, timestamp_ns, data, size);
}
void Server::broadcast_status(int level, const std::string& message) { impl_->backend->broadcast_status(level, message); }
void Server::broadcast_time(uint64_t timestamp_ns) { impl_->backend->broadcast_time(timestamp_ns); }
std::size_t Server::subscribers(uint32_t channel_id) const { return impl_->backend->subscribers(channel_id); }
std::vector<ClientStats> Server::clients() const { return impl_->backend->clients(); }
uint32_t Server::add_service(const ServiceInfo& info) { return impl_->backend->add_service(info); }
void Server::remove_service(uint32_t service_id) { impl_->backend->remove_service(service_id); }
void Server::respond(const ServiceCall& call, const uint8_t* data, std::size_t size) {
  impl_->backend->answer(call, protocol::service_call_response(call, data, size), true);
}
void Server::fail(const ServiceCall& call, const std::string& message) {
  impl_->backend->answer(call, protocol::service_call_failure(call.service_id, call.call_id, message), false);
}
void Server::set_connection_graph(const ConnectionGraph& graph) { impl_->backend->set_connection_graph(graph); }
void Server::parameter_values(const ParameterRequest& request, const std::string& parameters_json) {
  impl_->backend->parameter_values(request, parameters_json);
}

}  // namespace flexstereo::bridge
