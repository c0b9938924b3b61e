#pragma once
// The DDS side of the bridge's parameters capability (docs/bridge.md): every node that serves ROS 2
// parameter services (`<node>/get_parameters` of rcl_interfaces/srv/GetParameters, with set_ and list_
// beside it) is reachable as `/node/name.parameter`, foxglove_bridge's naming. A client's get becomes
// GetParameters (ListParameters first when it names none), a set becomes SetParameters followed by a
// get, so the answer is what the node holds (a value the node refuses is reported to the client with its
// reason). Subscribed parameters are polled with GetParameters; their changes, and a set's results at
// once, are sent as updates. Runs on the bridge component's executor; the server's io thread only posts
// requests to it.
#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <vector>
#include <string>

#include <nlohmann/json.hpp>

#include "flexstereo/bridge/server.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/services.hpp"
#include "server_link.hpp"

namespace flexstereo::bridge {

class ParameterBridge {
 public:
  /// `timeout`: per node service call; `max_pending`: requests queued for the executor at once (more are
  /// refused at once with a status, never queued).
  ParameterBridge(core::Context& ctx, ServerLink& server, std::chrono::milliseconds timeout, int max_pending);
  ~ParameterBridge();
  /// Nodes with parameter services among the discovered services (name -> type). Executor only.
  void update(const std::map<std::string, std::string>& services);
  /// From the io thread: queues the request for the executor (bounded).
  void on_request(const ParameterRequest& request);
  /// Reads the subscribed parameters and sends those that changed since they were last seen to their
  /// subscribers. Executor only; skipped while the previous poll is unanswered.
  void poll(const ParameterSubscriptions& subscriptions);

  uint64_t requests() const { return requests_; }  // get and set requests of clients
  uint64_t refused() const { return refused_; }    // values a node refused, requests over the bound

 private:
  struct Node;
  struct Gather;
  void handle(const ParameterRequest& request, std::function<void(const nlohmann::json&)> done);
  void get(const std::string& node_name, std::vector<std::string> names, std::shared_ptr<Gather> g);
  void refuse(const ParameterRequest& request, const std::string& name, const std::string& reason);
  /// Values that differ from the last ones seen go to their subscribers (a first sight is only noted:
  /// clients read current values with getParameters, as from foxglove_bridge).
  void notify_changes(const nlohmann::json& values);

  core::Context& ctx_;
  ServerLink& server_;
  std::chrono::milliseconds timeout_;
  int max_pending_;
  std::atomic<int> pending_{0};
  std::atomic<uint64_t> requests_{0}, refused_{0};
  std::map<std::string, std::unique_ptr<Node>> nodes_;  // by node name
  std::map<std::string, std::string> polled_;           // full name -> its last polled entry (JSON text)
  bool polling_ = false;
};

}  // namespace flexstereo::bridge
