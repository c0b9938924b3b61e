// Sessions' connectionGraph capability (read only): the whole graph on subscribing, then what changed.
#include "sessions.hpp"

namespace flexstereo::bridge {

void Sessions::subscribe_graph(Client& c, bool on) {
  if (!on) {
    c.graph = false;
    return;
  }
  if (!opt_.connection_graph)
    return status(c, protocol::kError, "subscribeConnectionGraph: this server has no connectionGraph capability");
  c.graph = true;
  send(c, protocol::connection_graph_update(graph_, nullptr), false);
}

void Sessions::set_connection_graph(const ConnectionGraph& graph) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (graph == graph_) return;
  const std::string msg = protocol::connection_graph_update(graph, &graph_);
  graph_ = graph;
  for (const auto& [id, c] : clients_)
    if (c.graph) send(c, msg, false);
}

}  // namespace flexstereo::bridge
