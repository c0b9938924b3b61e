#pragma once
// The protocol state behind Server: channels, services, the connection graph and every connected
// client with its subscriptions, independent of the transport (ws:// or wss://, transport.hpp). One
// mutex guards it all; nothing here blocks on a socket or on DDS. The definitions live by concern:
// sessions.cpp (connect, dispatch, sending, rate limit), channels.cpp (data path), client_publish.cpp,
// service_calls.cpp, parameters.cpp, connection_graph.cpp.
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <regex>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "flexstereo/bridge/server.hpp"
#include "protocol.hpp"

namespace flexstereo::bridge {

/// How the sessions reach one connection; the transport implements it. post() hands the frame to the
/// io thread (counted in backlog() until websocketpp has it); refresh() re-reads websocketpp's own
/// queue there, so a client that caught up resumes.
class Link {
 public:
  virtual ~Link() = default;
  virtual void post(std::string frame, bool binary) = 0;
  virtual void refresh() = 0;
  virtual std::size_t backlog() const = 0;
  virtual void close(const std::string& reason) = 0;
};

/// A pattern list (ECMAScript, whole name must match); throws std::invalid_argument naming `what`.
std::vector<std::regex> compile_patterns(const std::vector<std::string>& patterns, const char* what);
bool matches_any(const std::vector<std::regex>& patterns, const std::string& name);
int64_t steady_ns();

class Sessions {
 public:
  explicit Sessions(ServerOptions options);

  // Transport side (io thread).
  uint64_t open(std::shared_ptr<Link> link, const std::string& remote, const std::string& subprotocol);
  void close(uint64_t client);
  void on_text(uint64_t client, const std::string& payload);
  void on_binary(uint64_t client, const std::string& payload);
  /// The open links, for closing them at shutdown; `count()` how many remain.
  std::vector<std::shared_ptr<Link>> links() const;
  std::size_t count() const;
  /// At shutdown, once the io thread has stopped: forgets the clients still connected, so their
  /// connections go while the transport's io service still exists.
  void drop_clients();
  const ServerOptions& options() const { return opt_; }
  void log(int level, const std::string& text) const {
    if (opt_.log) opt_.log(level, text);
  }

  // Server side (any thread): see flexstereo/bridge/server.hpp.
  uint32_t add_channel(const ChannelInfo& info);
  void remove_channel(uint32_t channel_id);
  void publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, std::size_t size);
  void broadcast_status(int level, const std::string& message);
  void broadcast_time(uint64_t timestamp_ns);
  void client_status(uint64_t client, int level, const std::string& message);
  std::size_t subscribers(uint32_t channel_id) const;
  std::vector<ClientStats> clients() const;
  uint32_t add_service(const ServiceInfo& info);
  void remove_service(uint32_t service_id);
  void answer(const ServiceCall& call, std::string frame, bool binary);
  void parameter_values(const ParameterRequest& request, const std::string& parameters_json);
  ParameterSubscriptions parameter_subscriptions() const;
  void parameter_updates(const std::string& parameters_json);
  void set_connection_graph(const ConnectionGraph& graph);

 private:
  struct Subscription {
    uint32_t id = 0;
    int64_t last_sent_ns = std::numeric_limits<int64_t>::min();
  };
  struct Channel {
    ChannelInfo info;
    int64_t min_interval_ns = 0;               // 0: no rate limit
    std::shared_ptr<const std::string> last;  // latched channels: last payload
    uint64_t last_timestamp_ns = 0;
  };
  struct Client {
    std::shared_ptr<Link> link;
    uint64_t id = 0;
    std::string remote, subprotocol;
    std::map<uint32_t, uint32_t> channel_of;         // subscription id -> channel id
    std::map<uint32_t, Subscription> subscriptions;  // channel id -> subscription
    std::map<uint32_t, ClientChannel> published;     // the client's advertised channel id -> channel
    std::set<std::string> parameters;                // subscribed parameter updates
    bool all_parameters = false;                     // ... or every allowlisted one
    double tokens = 0.0;                             // token bucket of every client frame
    int64_t tokens_at_ns = 0;
    bool graph = false;  // subscribed to the connection graph
    uint64_t sent = 0, dropped = 0, rate_limited = 0, client_messages = 0, refused = 0, service_calls = 0;
  };
  /// Callbacks into the component run after the lock is released (they may call back into Server).
  struct Deferred {
    std::vector<std::pair<uint32_t, bool>> demand;  // (channel, has subscribers)
    std::vector<ClientChannel> unadvertised;
  };

  bool client_publish() const { return !publish_patterns_.empty(); }
  bool services() const { return !service_patterns_.empty(); }
  bool parameters() const { return !parameter_patterns_.empty(); }
  bool parameters_subscribe() const { return parameters() && opt_.parameters_subscribe; }
  bool parameter_allowed(const std::string& name) const { return matches_any(parameter_patterns_, name); }
  std::vector<std::string> capabilities() const;
  Client* find(uint64_t id);
  void run(const Deferred& d) const;

  // sessions.cpp
  bool take_token(Client& c);
  void send(const Client& c, std::string frame, bool binary);
  void status(const Client& c, int level, const std::string& message) {
    send(c, protocol::status(level, message), false);
  }
  // channels.cpp
  std::string advertise_all() const;
  std::size_t subscribers_locked(uint32_t channel) const;
  void subscribe(Client& c, uint32_t sub_id, uint32_t channel, Deferred& d);
  void unsubscribe(Client& c, uint32_t sub_id, Deferred& d);
  // client_publish.cpp
  void advertise(Client& c, const protocol::ClientAdvertisement& a);
  void unadvertise(Client& c, uint32_t channel_id, Deferred& d);
  void client_message(Client& c, const std::string& frame);
  // service_calls.cpp
  std::string advertise_services_all() const;
  void service_call(Client& c, const std::string& frame);
  // parameters.cpp
  void parameter_request(Client& c, const protocol::Request& req);
  void subscribe_parameters(Client& c, const protocol::Request& req);
  // connection_graph.cpp
  void subscribe_graph(Client& c, bool on);

  ServerOptions opt_;
  std::vector<std::regex> rate_patterns_, publish_patterns_, service_patterns_, parameter_patterns_;
  std::string session_id_;

  mutable std::mutex mutex_;  // everything below
  std::map<uint32_t, Channel> channels_;
  std::map<uint64_t, Client> clients_;
  std::map<uint32_t, ServiceInfo> services_;
  ConnectionGraph graph_;
  uint32_t next_channel_ = 1, next_service_ = 1;
  uint64_t next_client_ = 1;
};

}  // namespace flexstereo::bridge
