#pragma once
// The DDS side of the bridge's parameters capability (docs/bridge.md): every node that serves ROS 2
// parameter services (`<node>/get_parameters` of rcl_interfaces/srv/GetParameters, with set_ and list_
// beside it) is reachable as `/node/name.parameter`, foxglove_bridge's naming. A client's get becomes
// GetParameters (ListParameters first when it names none), a set becomes SetParameters followed by a
// get, so the answer is what the node holds. Runs on the bridge component's executor; the server's io
// thread only posts requests to it.
#include <chrono>
#include <map>
#include <memory>
#include <vector>
#include <string>

#include "flexstereo/bridge/server.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/services.hpp"
#include "server_link.hpp"

namespace flexstereo::bridge {

class ParameterBridge {
 public:
  ParameterBridge(core::Context& ctx, ServerLink& server, std::chrono::milliseconds timeout);
  ~ParameterBridge();
  /// Nodes with parameter services among the discovered services (name -> type). Executor only.
  void update(const std::map<std::string, std::string>& services);
  /// From the io thread: queues the request for the executor.
  void on_request(const ParameterRequest& request);

 private:
  struct Node;
  struct Gather;
  void handle(const ParameterRequest& request);
  void get(const std::string& node_name, std::vector<std::string> names, std::shared_ptr<Gather> g);
  void finish(Gather& g);

  core::Context& ctx_;
  ServerLink& server_;
  std::chrono::milliseconds timeout_;
  std::map<std::string, std::unique_ptr<Node>> nodes_;  // by node name
};

}  // namespace flexstereo::bridge
