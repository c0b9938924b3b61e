#pragma once
// Server side of the Foxglove WebSocket protocol (docs/bridge.md): channels, per-client subscriptions,
// binary message frames. No DDS inside. publish() may be called from any thread and only enqueues: the
// one io thread owned by the Server does all socket work, and a client that stops reading only loses its
// own frames (counted), never blocks the caller or the other clients.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace flexstereo::bridge {

/// One advertised topic. `schema` is the ros2msg text (with dependencies) for encoding `cdr`.
struct ChannelInfo {
  std::string topic;                       // ROS name, /flexstereo/estimate
  std::string schema_name;                 // flexstereo_msgs/msg/BaselineEstimate
  std::string schema;                      // ros2msg text
  std::string encoding = "cdr";
  std::string schema_encoding = "ros2msg";
  bool latched = false;  // transient-local source: the last message is replayed to each new subscriber
};

/// Max frames per second to one client, for topics whose whole name matches `pattern` (ECMAScript regex).
struct RateLimit {
  std::string pattern;
  double max_rate_hz = 0.0;
};

/// wss:// instead of ws://: the server's certificate chain and key (PEM files). With `client_ca_file`,
/// clients must present a certificate signed by that CA (mutual TLS).
struct TlsOptions {
  std::string cert_file, key_file, client_ca_file;
  bool enabled() const { return !cert_file.empty(); }
};

/// A channel a client advertised for publishing (capability clientPublish), as the server accepted it.
struct ClientChannel {
  uint64_t client = 0;  // connection id, unique for the server's lifetime
  std::string remote;   // host:port
  uint32_t id = 0;      // the client's channel id
  std::string topic, schema_name;
};

/// Capability clientPublish: off unless `topics` (ECMAScript regexes, whole ROS name) allows some topic.
/// Every client message is rate-limited per client (token bucket) and size-capped before anything else
/// looks at it, so a flood costs the io thread a counter increment, never the DDS side.
struct ClientPublishOptions {
  std::vector<std::string> topics;
  double max_rate_hz = 50.0;      // sustained messages per second per client
  double burst = 20.0;            // messages a client may send at once
  std::size_t max_message_bytes = 1u << 20;
};

/// One service clients may call (capability services). Schemas are the ros2msg texts of the request
/// and the response (`pkg/srv/Name_Request` / `_Response`).
struct ServiceInfo {
  std::string name;  // /flexstereo/filter/reset
  std::string type;  // std_srvs/srv/Trigger
  std::string request_schema, response_schema;
};

/// A client's call, as the server accepted it (allowlisted service, within the rate and size limits).
/// Answer it with Server::respond() or Server::fail(), from any thread.
struct ServiceCall {
  uint64_t client = 0;  // connection id
  std::string remote;   // host:port
  uint32_t service_id = 0, call_id = 0;
  std::string service, encoding;
  std::vector<uint8_t> payload;  // CDR, with its encapsulation header
};

/// Capability parameters: a client's getParameters / setParameters, as the server accepted it. Names
/// are `/node/name.parameter` (foxglove_bridge's form). Answer with Server::parameter_values().
struct ParameterRequest {
  uint64_t client = 0;
  std::string remote, id;         // id: the client's request id ("" if none: a set is then not answered)
  bool set = false;
  std::vector<std::string> names;  // get: the names asked for (empty: all); set: the names in `values_json`
  std::string values_json;         // set: JSON array of {name, value}, only allowlisted names
};

/// Capability parametersSubscribe (with parameters): what the clients want updates of, allowlisted
/// names only; `all` when some client asked for every parameter.
struct ParameterSubscriptions {
  bool all = false;
  std::set<std::string> names;
  bool empty() const { return !all && names.empty(); }
};

/// Capability connectionGraph: who publishes, subscribes and serves what. Ids name the DDS participants
/// (a flexstereo process, a ROS 2 context).
struct ConnectionGraph {
  std::map<std::string, std::set<std::string>> published, subscribed, services;
  bool operator==(const ConnectionGraph& o) const {
    return published == o.published && subscribed == o.subscribed && services == o.services;
  }
};

struct ServerOptions {
  /// Bind address: this host only by default; an interface's address, or 0.0.0.0, serves Foxglove on
  /// other hosts of the ground network.
  std::string address = "127.0.0.1";
  uint16_t port = 8765;  // Foxglove's default; 0 picks a free port (see Server::port())
  std::string name = "flexstereo";
  /// serverInfo metadata (the component sets ROS_DISTRO, which Foxglove shows and uses for ROS 2 types).
  std::map<std::string, std::string> metadata;
  /// First match wins; topics matching none are forwarded at their publish rate.
  std::vector<RateLimit> rate_limits;
  /// A client's outgoing backlog above which frames of at least `large_frame_bytes` are dropped for it.
  std::size_t send_budget_bytes = 8u << 20;
  /// Frames this big or bigger count as "large" (images, point clouds).
  std::size_t large_frame_bytes = 64u << 10;
  /// Backlog above which every frame (also small ones) is dropped: bounds memory per client.
  std::size_t send_limit_bytes = 32u << 20;
  /// Advertise the `time` capability: clients follow broadcast_time() (the data's /clock) instead of
  /// their wall clock, so a replay's time-windowed plots show it.
  bool time_capability = false;
  TlsOptions tls;
  /// Non-empty: every client must present it, as `?token=...` in the URL or `Authorization: Bearer ...`.
  std::string auth_token;
  /// Acting capabilities need TLS and client authentication (a token or a client CA): the constructor
  /// refuses otherwise.
  ClientPublishOptions client_publish;
  /// clientPublish: a client advertised a channel on an allowed topic; return false (with `why`) to
  /// refuse it (e.g. a type without type support). Called on the io thread.
  std::function<bool(const ClientChannel&, std::string& why)> on_client_advertise;
  std::function<void(const ClientChannel&)> on_client_unadvertise;  // also when the client disconnects
  /// One accepted client message (after rate limit and size cap). Called on the io thread: only enqueue.
  std::function<void(const ClientChannel&, const uint8_t* data, std::size_t size)> on_client_message;
  /// Capability services: off unless `services` (ECMAScript regexes, whole service name) allows some
  /// service; acting, so locked like clientPublish (TLS and client authentication). Calls share the
  /// clientPublish token bucket and size cap. Called on the io thread: only enqueue.
  std::vector<std::string> services;
  std::function<void(const ServiceCall&)> on_service_call;
  /// Capability parameters: off unless `parameters` (ECMAScript regexes, whole `/node/name.parameter`)
  /// allows some; setting acts, so it is locked like clientPublish. Parameters outside the allowlist are
  /// neither shown nor set. Called on the io thread: only enqueue.
  std::vector<std::string> parameters;
  std::function<void(const ParameterRequest&)> on_parameter_request;
  /// Capability parametersSubscribe (with parameters): clients may subscribe to parameter updates,
  /// which the owner sends with parameter_updates().
  bool parameters_subscribe = false;
  /// Capability connectionGraph (read only): clients may subscribe to set_connection_graph()'s graph.
  bool connection_graph = false;
  /// Diagnostics sink (level 0 info, 1 warning, 2 error); default: silent.
  std::function<void(int level, const std::string& text)> log;
  /// Called on the io thread when a channel's subscriber count changes between zero and non-zero.
  std::function<void(uint32_t channel_id, bool has_subscribers)> on_demand;
};

struct ClientStats {
  std::string remote;       // host:port
  std::string subprotocol;  // foxglove.websocket.v1 or foxglove.sdk.v1
  uint64_t sent = 0;        // message frames queued for sending
  uint64_t dropped = 0;     // frames dropped because the client's backlog was over budget
  uint64_t rate_limited = 0;
  std::size_t subscriptions = 0;
  uint64_t client_messages = 0;          // clientPublish frames accepted
  uint64_t client_messages_refused = 0;  // over the rate or size limit, unknown channel, malformed
  uint64_t service_calls = 0;            // service calls accepted
  uint64_t id = 0;                       // as in ServiceCall::client and ParameterRequest::client
  std::size_t backlog_bytes = 0;         // queued towards the client, not yet on its socket
};

class Server {
 public:
  /// Binds and starts the io thread; throws std::runtime_error naming address:port if it cannot listen.
  /// Throws std::invalid_argument on options that would open an unlocked door (clientPublish, services
  /// or parameters without TLS or authentication) or unreadable TLS files.
  explicit Server(ServerOptions options);
  /// Closes every connection and joins the io thread.
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// The bound port (the actual one when options.port was 0).
  uint16_t port() const;

  /// Advertises a channel to every client; returns its id (never reused).
  uint32_t add_channel(const ChannelInfo& info);
  /// Unadvertises it; clients' subscriptions to it end.
  void remove_channel(uint32_t channel_id);
  /// Forwards one payload to every client subscribed to the channel (rate limits and budgets applied).
  /// Thread-safe, non-blocking. Unknown channel ids are ignored.
  void publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, std::size_t size);
  /// Sends the server time to every client (only with options.time_capability). Thread-safe.
  void broadcast_time(uint64_t timestamp_ns);
  /// Sends a status message (0 info, 1 warning, 2 error) to every client.
  void broadcast_status(int level, const std::string& message);

  /// Advertises a service to every client; returns its id, or 0 when `services` does not allow its name.
  uint32_t add_service(const ServiceInfo& info);
  void remove_service(uint32_t service_id);
  /// The answer to `call` (CDR with its encapsulation), or its failure; ignored if the client is gone.
  void respond(const ServiceCall& call, const uint8_t* data, std::size_t size);
  void fail(const ServiceCall& call, const std::string& message);
  /// parameterValues for `request` (a JSON array of {name, value[, type]}); entries outside the allowlist
  /// are dropped here. Ignored if the client is gone, or for a set without a request id.
  void parameter_values(const ParameterRequest& request, const std::string& parameters_json);
  /// What clients subscribed to with subscribeParameterUpdates (polled by the component).
  ParameterSubscriptions parameter_subscriptions() const;
  /// parameterValues (no id) of changed parameters, to each client subscribed to them.
  void parameter_updates(const std::string& parameters_json);
  /// A status message to one client (e.g. why a node refused a value); ignored if the client is gone.
  void client_status(uint64_t client, int level, const std::string& message);
  /// The graph clients of connectionGraph see; each gets what changed since it last saw it.
  void set_connection_graph(const ConnectionGraph& graph);

  /// Number of clients subscribed to the channel.
  std::size_t subscribers(uint32_t channel_id) const;
  std::vector<ClientStats> clients() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flexstereo::bridge
