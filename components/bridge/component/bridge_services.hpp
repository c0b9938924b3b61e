#pragma once
// The DDS side of the bridge's services and connectionGraph capabilities (docs/bridge.md): which ROS 2
// services the domain offers (a server's request reader on rq/<name>Request), one untyped client per
// advertised service, and the calls a client makes forwarded to DDS with their CDR unchanged. Everything
// here runs on the bridge component's executor; the server's io thread only posts calls to it.
#include <atomic>
#include <chrono>
#include <map>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "flexstereo/bridge/server.hpp"
#include "server_link.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/service.hpp"

namespace flexstereo::bridge {

/// A ROS 2 service found in discovery: /ns/name with type pkg/srv/Name.
struct DiscoveredService {
  std::string name, type;
};

/// The services the endpoints offer (a participant with a request reader on `rq<name>Request` of
/// `pkg::srv::dds_::Name_Request_` and a reply writer on `rr<name>Reply`), by name; a name with two types
/// keeps the first seen.
std::map<std::string, std::string> discover_services(const std::vector<core::EndpointInfo>& endpoints);

/// Who publishes, subscribes and serves what, ids being participant names (`name_of`, "" for an
/// unknown participant: its GUID prefix then). ROS topics only; services as discover_services sees them.
ConnectionGraph connection_graph_of(const std::vector<core::EndpointInfo>& endpoints,
                                    const std::function<std::string(const core::EndpointInfo&)>& name_of);

class ServiceBridge {
 public:
  /// `timeout`: how long a call waits for the DDS server's reply before the client gets a failure;
  /// `max_pending`: calls queued for the executor at once (more are failed at once, never queued).
  ServiceBridge(core::Context& ctx, ServerLink& server, std::chrono::milliseconds timeout, int max_pending);
  ~ServiceBridge();

  /// Advertises services that appeared (with a ros2msg schema for both parts; the server applies the
  /// allowlist) and withdraws the ones that are gone. Executor only.
  void update(const std::map<std::string, std::string>& services);
  /// From the io thread: queues the call for the executor (bounded).
  void on_call(const ServiceCall& call);

  uint64_t calls() const { return calls_; }
  uint64_t answered() const { return answered_; }
  uint64_t failed() const { return failed_; }

 private:
  class RawClient;
  struct Entry {
    uint32_t id = 0;
    std::string type;
    std::unique_ptr<RawClient> client;
  };
  void forward(const ServiceCall& call);
  /// reply nullptr: a failure, `why` or the timeout.
  void respond(const ServiceCall& call, const std::vector<uint8_t>* reply, const std::string& why = "");

  core::Context& ctx_;
  ServerLink& server_;
  std::chrono::milliseconds timeout_;
  int max_pending_;
  std::atomic<int> pending_{0};
  std::atomic<uint64_t> calls_{0}, answered_{0}, failed_{0};
  std::map<std::string, Entry> services_;  // by name
  std::map<uint32_t, std::string> names_;  // server service id -> name
};

}  // namespace flexstereo::bridge
