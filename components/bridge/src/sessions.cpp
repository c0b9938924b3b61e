// Sessions: connecting and disconnecting clients, dispatching their frames, sending to them under the
// send limit, and the token bucket every client frame passes first.
#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "sessions.hpp"

namespace flexstereo::bridge {

std::vector<std::regex> compile_patterns(const std::vector<std::string>& patterns, const char* what) {
  std::vector<std::regex> out;
  for (const auto& p : patterns) {
    try {
      out.emplace_back(p, std::regex::ECMAScript);
    } catch (const std::regex_error& e) {
      throw std::invalid_argument(std::string(what) + " pattern '" + p + "' is not a valid regex: " + e.what());
    }
  }
  return out;
}

bool matches_any(const std::vector<std::regex>& patterns, const std::string& name) {
  return std::any_of(patterns.begin(), patterns.end(), [&](const std::regex& r) { return std::regex_match(name, r); });
}

int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

Sessions::Sessions(ServerOptions options)
    : opt_(std::move(options)),
      session_id_(std::to_string(std::chrono::system_clock::now().time_since_epoch().count())) {
  std::vector<std::string> rates;
  for (const auto& r : opt_.rate_limits) {
    if (!(r.max_rate_hz > 0.0)) throw std::invalid_argument("rate limit for '" + r.pattern + "' must be > 0 Hz");
    rates.push_back(r.pattern);
  }
  rate_patterns_ = compile_patterns(rates, "rate limit");
  publish_patterns_ = compile_patterns(opt_.client_publish.topics, "client publish topic");
  service_patterns_ = compile_patterns(opt_.services, "service");
  parameter_patterns_ = compile_patterns(opt_.parameters, "parameter");
}

std::vector<std::string> Sessions::capabilities() const {
  std::vector<std::string> caps;
  if (opt_.time_capability) caps.push_back("time");
  if (client_publish()) caps.push_back("clientPublish");
  if (services()) caps.push_back("services");
  if (parameters()) caps.push_back("parameters");
  if (parameters_subscribe()) caps.push_back("parametersSubscribe");
  if (opt_.connection_graph) caps.push_back("connectionGraph");
  return caps;
}

Sessions::Client* Sessions::find(uint64_t id) {
  const auto it = clients_.find(id);
  return it == clients_.end() ? nullptr : &it->second;
}

void Sessions::run(const Deferred& d) const {
  for (const auto& [ch, has] : d.demand)
    if (opt_.on_demand) opt_.on_demand(ch, has);
  for (const auto& ch : d.unadvertised)
    if (opt_.on_client_unadvertise) opt_.on_client_unadvertise(ch);
}

uint64_t Sessions::open(std::shared_ptr<Link> link, const std::string& remote, const std::string& subprotocol) {
  std::lock_guard<std::mutex> lock(mutex_);
  Client c;
  c.link = std::move(link);
  c.id = next_client_++;
  c.remote = remote;
  c.subprotocol = subprotocol;
  c.tokens = opt_.client_publish.burst;
  c.tokens_at_ns = steady_ns();
  send(c, protocol::server_info(opt_.name, opt_.metadata, session_id_, capabilities()), false);
  send(c, advertise_all(), false);
  if (services()) send(c, advertise_services_all(), false);
  log(0, "client " + c.remote + " connected (" + c.subprotocol + ")");
  const uint64_t id = c.id;
  clients_.emplace(id, std::move(c));
  return id;
}

void Sessions::close(uint64_t client) {
  Deferred d;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = clients_.find(client);
    if (it == clients_.end()) return;
    const Client& c = it->second;
    log(0, "client " + c.remote + " disconnected (" + std::to_string(c.sent) + " sent, " + std::to_string(c.dropped) +
               " dropped, " + std::to_string(c.client_messages) + " messages published, " + std::to_string(c.refused) +
               " refused)");
    std::vector<uint32_t> had;
    for (const auto& [ch, s] : c.subscriptions) had.push_back(ch);
    for (const auto& [id, ch] : c.published) d.unadvertised.push_back(ch);
    clients_.erase(it);
    for (uint32_t ch : had)
      if (subscribers_locked(ch) == 0) d.demand.emplace_back(ch, false);
  }
  run(d);
}

void Sessions::on_binary(uint64_t client, const std::string& frame) {
  std::lock_guard<std::mutex> lock(mutex_);
  Client* c = find(client);
  if (!c) return;
  if (!frame.empty() && uint8_t(frame[0]) == protocol::kOpServiceCallRequest) return service_call(*c, frame);
  client_message(*c, frame);
}

void Sessions::on_text(uint64_t client, const std::string& payload) {
  Deferred d;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Client* found = find(client);
    if (!found) return;
    Client& c = *found;
    // Requests go through the same bucket: a flood of JSON costs no more than a flood of data.
    if (!take_token(c)) return;
    const auto req = protocol::parse_request(payload);
    for (const auto& e : req.errors) status(c, protocol::kError, e);
    for (const auto& [sub_id, channel] : req.subscriptions) subscribe(c, sub_id, channel, d);
    for (uint32_t sub_id : req.subscription_ids) unsubscribe(c, sub_id, d);
    for (const auto& a : req.advertised) advertise(c, a);
    for (uint32_t id : req.channel_ids) unadvertise(c, id, d);
    switch (req.op) {
      case protocol::Request::kSubscribeGraph: subscribe_graph(c, true); break;
      case protocol::Request::kUnsubscribeGraph: subscribe_graph(c, false); break;
      case protocol::Request::kGetParameters:
      case protocol::Request::kSetParameters: parameter_request(c, req); break;
      case protocol::Request::kSubscribeParameters:
      case protocol::Request::kUnsubscribeParameters: subscribe_parameters(c, req); break;
      default: break;
    }
  }
  run(d);
}

std::vector<std::shared_ptr<Link>> Sessions::links() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::shared_ptr<Link>> out;
  for (const auto& [id, c] : clients_) out.push_back(c.link);
  return out;
}

void Sessions::drop_clients() {
  std::map<uint64_t, Client> gone;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    gone.swap(clients_);
  }
}

std::size_t Sessions::count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return clients_.size();
}

std::vector<ClientStats> Sessions::clients() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<ClientStats> out;
  for (const auto& [id, c] : clients_)
    out.push_back({c.remote, c.subprotocol, c.sent, c.dropped, c.rate_limited, c.subscriptions.size(),
                   c.client_messages, c.refused, c.service_calls, c.id, c.link->backlog()});
  return out;
}

void Sessions::broadcast_status(int level, const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [id, c] : clients_) status(c, level, message);
}

void Sessions::client_status(uint64_t client, int level, const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (const Client* c = find(client)) status(*c, level, message);
}

/// Token bucket per client: sustained max_rate_hz, bursts of `burst`. Over it, the frame is dropped and
/// counted, with no reply (a reply per dropped frame would feed the flood back).
bool Sessions::take_token(Client& c) {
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

// Nothing is queued for a client over send_limit_bytes, whatever the message: one that stopped reading
// (or sends requests without reading the replies) must not grow its queue, and our memory, without bound.
void Sessions::send(const Client& c, std::string frame, bool binary) {
  if (c.link->backlog() > opt_.send_limit_bytes) return c.link->refresh();
  c.link->post(std::move(frame), binary);
}

}  // namespace flexstereo::bridge
