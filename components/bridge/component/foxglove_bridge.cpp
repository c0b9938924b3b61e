// foxglove_bridge: serves every ROS 2 topic on the domain to Foxglove over its WebSocket protocol
// (docs/bridge.md). Topics come from the participant's topic graph (remote and local writers); each
// (topic, type) with type support and a ros2msg schema is advertised with encoding cdr, and a DDS reader
// exists only while some client subscribes (lazy, as ROS's foxglove_bridge). CDR payloads are forwarded
// unchanged. All DDS work runs on this component's executor; the server's io thread only posts here.
// The acting capabilities' DDS sides: bridge_publish (clientPublish), bridge_services (services and the
// connection graph), bridge_parameters (parameters).
//   parameters: see bringup/params/bridge.yaml
#include <algorithm>
#include <atomic>
#include <fstream>
#include <mutex>
#include <map>
#include <regex>
#include <set>

#include "bridge_parameters.hpp"
#include "bridge_publish.hpp"
#include "bridge_services.hpp"
#include "flexstereo/bridge/server.hpp"
#include "flexstereo/bridge/components.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/diagnostics.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/core/raw_topic.hpp"
#include "flexstereo_msgs/ros2msg_schemas.hpp"

namespace flexstereo::bridge {
namespace {

/// foxglove_bridge's own parameter names are accepted beside ours (`topic_whitelist` for `topics`,
/// `send_buffer_limit` for `send_limit_bytes`); giving both is an error.
std::string key_of(const ConfigNode& p, const std::string& ours, const std::string& reference) {
  if (p.has(ours) && p.has(reference)) throw p.error(reference, "give `" + ours + "` or `" + reference + "`, not both");
  return p.has(reference) ? reference : ours;
}

/// The secret in `path`, without surrounding white space; refused when empty or unreadable.
std::string read_token(const ConfigNode& p, const std::string& key) {
  const std::string path = p.resolve_path(p.require<std::string>(key));
  std::ifstream f(path);
  if (!f) throw p.error(key, "cannot read '" + path + "'");
  std::string t((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto b = t.find_first_not_of(" \t\r\n"), e = t.find_last_not_of(" \t\r\n");
  if (b == std::string::npos) throw p.error(key, "'" + path + "' holds no token");
  t = t.substr(b, e - b + 1);
  constexpr std::size_t kMinTokenChars = 16;  // a guessable token is no lock
  if (t.size() < kMinTokenChars) throw p.error(key, "the token in '" + path + "' is shorter than 16 characters");
  return t;
}

ServerOptions server_options(const ConfigNode& p, bool use_sim_time, spdlog::logger& log) {
  ServerOptions o;
  o.time_capability = use_sim_time;
  // Locks (docs/bridge.md "Acting on the aircraft"): TLS, client authentication, the publish allowlist.
  if (p.get<bool>("tls", false)) {
    o.tls.cert_file = p.resolve_path(p.require<std::string>("certfile"));
    o.tls.key_file = p.resolve_path(p.require<std::string>("keyfile"));
    if (p.has("client_ca_file")) o.tls.client_ca_file = p.resolve_path(p.require<std::string>("client_ca_file"));
  } else if (p.has("certfile") || p.has("keyfile") || p.has("client_ca_file")) {
    throw p.error("tls", "certificate files are given but tls is false");
  }
  if (p.has("auth_token_file")) o.auth_token = read_token(p, "auth_token_file");
  for (const auto& cap : p.get<std::vector<std::string>>("capabilities", {})) {
    if (cap != "clientPublish" && cap != "time" && cap != "services" && cap != "connectionGraph" && cap != "parameters" &&
        cap != "parametersSubscribe")
      throw p.error("capabilities", "'" + cap +
                                        "' (supported: clientPublish, services, parameters, parametersSubscribe, "
                                        "connectionGraph; time follows use_sim_time)");
    if (cap == "parametersSubscribe") o.parameters_subscribe = true;
    if (cap == "clientPublish") {
      o.client_publish.topics = p.get<std::vector<std::string>>("client_topic_whitelist", {});
      if (o.client_publish.topics.empty())
        throw p.error("client_topic_whitelist", "clientPublish needs the topics clients may publish on");
    }
    if (cap == "services") {
      o.services = p.get<std::vector<std::string>>("service_whitelist", {});
      if (o.services.empty()) throw p.error("service_whitelist", "services needs the services clients may call");
    }
    if (cap == "connectionGraph") o.connection_graph = true;
    if (cap == "parameters") {
      o.parameters = p.get<std::vector<std::string>>("param_whitelist", {});
      if (o.parameters.empty()) throw p.error("param_whitelist", "parameters needs the parameters clients may see and set");
    }
  }
  if (o.parameters_subscribe && o.parameters.empty())
    throw p.error("capabilities", "parametersSubscribe needs parameters (and its param_whitelist)");
  o.client_publish.max_rate_hz = p.get_in_range("client_message_rate_hz", o.client_publish.max_rate_hz, 0.1, 1e4);
  o.client_publish.burst = p.get_in_range("client_message_burst", o.client_publish.burst, 1.0, 1e4);
  o.client_publish.max_message_bytes =
      std::size_t(p.get_in_range("max_client_message_bytes", double(o.client_publish.max_message_bytes), 16, 64e6));
  o.address = p.get<std::string>("address", o.address);
  o.port = static_cast<uint16_t>(p.get_int_in_range("port", o.port, 0, 65535));
  o.name = p.get<std::string>("server_name", o.name);
  o.metadata["ROS_DISTRO"] = p.get<std::string>("ros_distro", "jazzy");
  o.send_budget_bytes = std::size_t(p.get_in_range("send_budget_bytes", double(o.send_budget_bytes), 1024, 1e10));
  o.send_limit_bytes = std::size_t(p.get_in_range(key_of(p, "send_limit_bytes", "send_buffer_limit"), double(o.send_limit_bytes), 1024, 1e10));
  o.large_frame_bytes = std::size_t(p.get_in_range("large_frame_bytes", double(o.large_frame_bytes), 1, 1e10));
  if (o.send_limit_bytes < o.send_budget_bytes) throw p.error("send_limit_bytes", "must be >= send_budget_bytes");
  if (p.has("max_rate_hz")) {
    const ConfigNode rates = p.child("max_rate_hz");
    for (const std::string& pattern : rates.keys()) {
      o.rate_limits.push_back({pattern, rates.get_in_range(pattern, 0.0, 1e-3, 1e6)});
    }
  }
  o.log = [&log](int level, const std::string& text) {
    log.log(level == 0 ? spdlog::level::info : level == 1 ? spdlog::level::warn : spdlog::level::err, "{}", text);
  };
  return o;
}

class FoxgloveBridge : public core::Component {
 public:
  explicit FoxgloveBridge(core::Context& ctx) : Component(ctx) {
    const ConfigNode& p = ctx.params();
    const std::string topics_key = key_of(p, "topics", "topic_whitelist");
    for (const auto& pattern : p.get<std::vector<std::string>>(topics_key, {".*"})) {
      try {
        whitelist_.emplace_back(pattern, std::regex::ECMAScript);
      } catch (const std::regex_error& e) {
        throw p.error(topics_key, "'" + pattern + "' is not a valid regex: " + e.what());
      }
    }
    const auto& defaults = core::default_large_types();
    for (const auto& t : p.get<std::vector<std::string>>("large_types", {defaults.begin(), defaults.end()}))
      large_types_.insert(t);
    const ConfigNode r = p.child("roles");
    roles_.latched = r.get<std::string>("latched", roles_.latched);
    roles_.reliable = r.get<std::string>("reliable", roles_.reliable);
    roles_.reliable_large = r.get<std::string>("reliable_large", roles_.reliable_large);
    roles_.best_effort = r.get<std::string>("best_effort", roles_.best_effort);
    roles_.best_effort_large = r.get<std::string>("best_effort_large", roles_.best_effort_large);
    for (const auto* role : {&roles_.latched, &roles_.reliable, &roles_.reliable_large, &roles_.best_effort,
                             &roles_.best_effort_large})
      ctx.participant().qos().check_role(*role, false);
    const double poll = p.get_in_range("graph_poll_period_s", 0.5, 0.01, 60.0);
    const double parameter_poll = p.get_in_range("parameter_poll_period_s", 1.0, 0.05, 60.0);

    ServerOptions o = server_options(p, ctx.use_sim_time(), ctx.log());
    o.on_demand = [this](uint32_t, bool) { ctx_.executor().post([this] { sync_readers(); }); };
    const int max_pending = p.get_int_in_range("max_pending_client_messages", 64, 1, 100000);
    publish_ = std::make_unique<PublishBridge>(ctx, p.get<std::string>("client_publish_role", "state"), max_pending,
                                               [this](const std::string& what) { note_action(what); });
    o.on_client_advertise = [this](const ClientChannel& c, std::string& why) { return publish_->on_advertise(c, why); };
    o.on_client_unadvertise = [this](const ClientChannel& c) { publish_->on_unadvertise(c); };
    o.on_client_message = [this](const ClientChannel& c, const uint8_t* d, std::size_t n) { publish_->on_message(c, d, n); };
    o.on_service_call = [this](const ServiceCall& c) {
      note_action("client " + c.remote + " calls " + c.service + " (call " + std::to_string(c.call_id) + ")");
      services_->on_call(c);
    };
    o.on_parameter_request = [this](const ParameterRequest& r) {
      if (r.set) note_action("client " + r.remote + " sets " + std::to_string(r.names.size()) + " parameter(s)");
      parameters_->on_request(r);
    };
    const std::string url = (o.tls.enabled() ? "wss://" : "ws://") + o.address;
    const bool acting = !o.client_publish.topics.empty() || !o.services.empty() || !o.parameters.empty();
    connection_graph_ = o.connection_graph;
    const bool parameter_updates = o.parameters_subscribe;  // o is moved into the server below
    const auto timeout = std::chrono::milliseconds(int64_t(1e3 * p.get_in_range("service_call_timeout_s", 5.0, 0.01, 600.0)));
    server_ = std::make_unique<Server>(std::move(o));
    link_ = std::make_unique<ServerLink>(*server_);
    services_ = std::make_unique<ServiceBridge>(ctx, *link_, timeout, max_pending);
    parameters_ = std::make_unique<ParameterBridge>(ctx, *link_, timeout, max_pending);
    ctx.log().info("Foxglove WebSocket server on {}:{}{}", url, server_->port(),
                   acting ? " (acting capabilities on allowlisted names, authenticated clients only)" : " (read only)");
    ctx.create_timer(std::chrono::seconds(1), [this] { update_diagnostics(); });
    if (ctx.use_sim_time()) {
      // Capability `time`: clients follow the data's /clock (each sample, rclcpp's ClockQoS).
      clock_sub_ = ctx.create_subscription<msg::Clock>("/clock", "clock", [this](const msg::Clock& c, const core::MessageInfo&) {
        server_->broadcast_time(static_cast<uint64_t>(std::max<int64_t>(0, msg::to_ns(c.clock()))));
      });
    }
    ctx.create_timer(std::chrono::nanoseconds(int64_t(poll * 1e9)), [this] { refresh_graph(); });
    if (parameter_updates) {  // the nodes publish no parameter events, so subscribed ones are polled
      ctx.create_timer(std::chrono::nanoseconds(int64_t(parameter_poll * 1e9)),
                       [this] { parameters_->poll(server_->parameter_subscriptions()); });
    }
    ctx.executor().post([this] { refresh_graph(); });
  }
  ~FoxgloveBridge() override {
    clock_sub_.reset();
    link_->close();     // service and parameter answers still on their way are dropped
    ctx_.stop();        // queued work is dropped, not run against what is freed below
    channels_.clear();  // no DDS reader publishes into the server any more
    server_.reset();    // no more demand or client callbacks
    publish_.reset();
    services_.reset();
    parameters_.reset();
  }

 private:
  struct Entry {
    uint32_t id = 0;
    std::string role;
    std::unique_ptr<core::SubscriptionBase> reader;
  };
  using Key = std::pair<std::string, std::string>;  // (ros topic, ros type)

  bool wanted(const std::string& topic) const {
    for (const auto& re : whitelist_)
      if (std::regex_match(topic, re)) return true;
    return false;
  }

  std::string role_for(const std::string& type, bool reliable, bool transient_local) const {
    return roles_.for_offered(reliable, transient_local, large_types_.count(type) > 0);
  }

  void refresh_graph() {
    const auto version = ctx_.participant().topic_graph().version();
    if (version == graph_version_) return;
    graph_version_ = version;
    const auto endpoints = ctx_.participant().topic_graph().endpoints();
    const auto services = discover_services(endpoints);
    services_->update(services);
    parameters_->update(services);
    if (connection_graph_) {
      const auto& tg = ctx_.participant().topic_graph();
      server_->set_connection_graph(connection_graph_of(endpoints, [&](const core::EndpointInfo& e) {
        return e.local ? ctx_.participant().name() : tg.participant_name(e.guid.guidPrefix);
      }));
    }
    struct Offer {
      bool reliable = true, transient_local = true;
    };
    std::map<Key, Offer> offers;
    for (const auto& e : endpoints) {
      if (!e.writer || e.ros_topic.empty() || e.ros_type.empty() || !wanted(e.ros_topic)) continue;
      if (!core::has_raw_type_support(e.ros_type) || !flexstereo_msgs::ros2msg_schema(e.ros_type)) {
        if (unsupported_.insert(e.ros_type).second)
          ctx_.log().warn("not bridging {}: no type support for {}", e.ros_topic, e.ros_type);
        continue;
      }
      Offer& o = offers[{e.ros_topic, e.ros_type}];
      o.reliable = o.reliable && e.reliable;
      o.transient_local = o.transient_local && e.transient_local;
    }
    for (auto it = channels_.begin(); it != channels_.end();) {
      if (offers.count(it->first)) {
        ++it;
        continue;
      }
      ctx_.log().info("unadvertising {} (no writer left)", it->first.first);
      server_->remove_channel(it->second.id);
      it = channels_.erase(it);
    }
    for (const auto& [key, offer] : offers) {
      const std::string role = role_for(key.second, offer.reliable, offer.transient_local);
      auto it = channels_.find(key);
      if (it == channels_.end()) {
        ChannelInfo info;
        info.topic = key.first;
        info.schema_name = key.second;
        info.schema = flexstereo_msgs::ros2msg_schema(key.second);
        info.latched = offer.transient_local;
        Entry e;
        e.id = server_->add_channel(info);
        e.role = role;
        ctx_.log().info("advertising {} [{}] as channel {} (reader role {})", key.first, key.second, e.id, role);
        channels_.emplace(key, std::move(e));
      } else if (it->second.role != role) {
        it->second.role = role;  // the writers' QoS changed: a new reader with the matching role
        it->second.reader.reset();
      }
    }
    sync_readers();
  }

  // A DDS reader exactly for the channels some client subscribes to.
  void sync_readers() {
    for (auto& [key, e] : channels_) {
      const bool want = server_->subscribers(e.id) > 0;
      if (want && !e.reader) {
        try {
          const uint32_t id = e.id;
          e.reader = core::create_raw_subscription(
              ctx_, key.second, key.first, e.role, [this, id](const uint8_t* d, std::size_t n, const core::MessageInfo& i) {
                // With use_sim_time, frames carry the data's time (receipt on /clock, as foxglove_bridge
                // stamps with its ROS clock), so they line up with the `time` the clients follow.
                const int64_t t = ctx_.use_sim_time()        ? ctx_.ros_now_ns()
                                  : i.source_timestamp_ns > 0 ? i.source_timestamp_ns
                                                              : i.reception_timestamp_ns;
                server_->publish(id, uint64_t(t), d, n);
              });
          ctx_.log().debug("reading {} [{}]", key.first, e.role);
        } catch (const std::exception& ex) {
          ctx_.log().error("cannot subscribe {}: {}", key.first, ex.what());
          server_->broadcast_status(2, "cannot subscribe " + key.first + ": " + ex.what());
        }
      } else if (!want && e.reader) {
        e.reader.reset();
        ctx_.log().debug("stopped reading {}", key.first);
      }
    }
  }

  /// Every action a client takes: logged with its address and kept for /diagnostics.
  void note_action(const std::string& what) {
    ctx_.log().info("{}", what);
    std::lock_guard<std::mutex> lock(action_mutex_);
    last_action_ = what;
    ++actions_;
  }

  void update_diagnostics() {
    uint64_t refused = 0, accepted = 0;
    const auto clients = server_->clients();
    for (const auto& c : clients) {
      refused += c.client_messages_refused;
      accepted += c.client_messages;
    }
    diag_.count("clients", clients.size());
    diag_.count("client_messages_accepted", accepted);  // of the clients connected now
    diag_.count("client_messages_refused", refused);
    diag_.count("client_messages_published", publish_->published());
    diag_.count("client_messages_dropped_queue_full", publish_->dropped_queue_full());
    diag_.count("client_messages_invalid", publish_->invalid());
    diag_.count("service_calls", services_->calls());
    diag_.count("service_calls_answered", services_->answered());
    diag_.count("service_calls_failed", services_->failed());
    diag_.count("parameter_requests", parameters_->requests());
    diag_.count("parameter_requests_refused", parameters_->refused());
    std::lock_guard<std::mutex> lock(action_mutex_);
    diag_.count("client_actions", actions_);
    if (!last_action_.empty()) diag_.value("last_client_action", last_action_);
  }

  core::Diagnostics diag_{ctx_};
  std::mutex action_mutex_;
  std::string last_action_;
  uint64_t actions_ = 0;

  std::vector<std::regex> whitelist_;
  std::set<std::string> large_types_, unsupported_;
  core::ReaderRoles roles_;
  std::unique_ptr<Server> server_;
  std::unique_ptr<ServerLink> link_;
  std::unique_ptr<PublishBridge> publish_;
  std::unique_ptr<ServiceBridge> services_;
  std::unique_ptr<ParameterBridge> parameters_;
  bool connection_graph_ = false;
  std::unique_ptr<core::Subscription<msg::Clock>> clock_sub_;
  std::map<Key, Entry> channels_;
  uint64_t graph_version_ = ~uint64_t(0);
};

}  // namespace

void register_bridge_components() {
  core::register_component<FoxgloveBridge>("foxglove_bridge",
                                           "serves DDS topics to Foxglove over its WebSocket protocol (cdr)");
}

}  // namespace flexstereo::bridge
