#include "bridge_parameters.hpp"

#include <nlohmann/json.hpp>

#include "flexstereo/core/parameters.hpp"

namespace flexstereo::bridge {

namespace {

constexpr int kStatusError = 2;  // Foxglove status level
constexpr const char* kGetSuffix = "/get_parameters";
constexpr const char* kGetType = "rcl_interfaces/srv/GetParameters";

using GetReq = rcl_interfaces::srv::dds_::GetParameters_Request_;
using GetRes = rcl_interfaces::srv::dds_::GetParameters_Response_;
using SetReq = rcl_interfaces::srv::dds_::SetParameters_Request_;
using SetRes = rcl_interfaces::srv::dds_::SetParameters_Response_;
using ListReq = rcl_interfaces::srv::dds_::ListParameters_Request_;
using ListRes = rcl_interfaces::srv::dds_::ListParameters_Response_;

/// A JSON value as a ROS 2 parameter value: true/false, an integer (a double with `type: float64`, the
/// Foxglove panel's hint), a number with a fraction, a string; nullopt for anything else (arrays, maps).
std::optional<core::ParameterValue> from_json(const nlohmann::json& v, const nlohmann::json& entry) {
  const bool float64 = entry.contains("type") && entry["type"] == "float64";
  if (v.is_boolean()) return core::ParameterValue(v.get<bool>());
  if (v.is_number_integer() && !float64) return core::ParameterValue(v.get<int64_t>());
  if (v.is_number()) return core::ParameterValue(v.get<double>());
  if (v.is_string()) return core::ParameterValue(v.get<std::string>());
  return std::nullopt;
}

nlohmann::json to_json(const std::string& name, const core::ParameterValue& v) {
  nlohmann::json j = {{"name", name}};
  std::visit([&](const auto& x) { j["value"] = x; }, v);
  if (std::holds_alternative<double>(v)) j["type"] = "float64";
  return j;
}

}  // namespace

struct ParameterBridge::Node {
  std::unique_ptr<core::ServiceClient<srv::GetParameters>> get;
  std::unique_ptr<core::ServiceClient<srv::SetParameters>> set;
  std::unique_ptr<core::ServiceClient<srv::ListParameters>> list;
};

/// One client request fanned out to several nodes; answered when the last node has (or timed out).
struct ParameterBridge::Gather {
  ParameterRequest request;
  nlohmann::json values = nlohmann::json::array();
  int pending = 0;
  std::function<void(const nlohmann::json&)> done;
};

ParameterBridge::ParameterBridge(core::Context& ctx, ServerLink& server, std::chrono::milliseconds timeout,
                                 int max_pending)
    : ctx_(ctx), server_(server), timeout_(timeout), max_pending_(max_pending) {}

ParameterBridge::~ParameterBridge() = default;

void ParameterBridge::update(const std::map<std::string, std::string>& services) {
  const std::string sfx = kGetSuffix;
  std::map<std::string, bool> seen;
  for (const auto& [name, type] : services) {
    if (type != kGetType || name.size() <= sfx.size() || name.compare(name.size() - sfx.size(), sfx.size(), sfx) != 0)
      continue;
    const std::string node = name.substr(0, name.size() - sfx.size());
    seen[node] = true;
    if (nodes_.count(node)) continue;
    auto n = std::make_unique<Node>();
    n->get = ctx_.create_client<srv::GetParameters>(node + kGetSuffix);
    n->set = ctx_.create_client<srv::SetParameters>(node + "/set_parameters");
    n->list = ctx_.create_client<srv::ListParameters>(node + "/list_parameters");
    ctx_.log().info("parameters of {} reachable", node);
    nodes_.emplace(node, std::move(n));
  }
  for (auto it = nodes_.begin(); it != nodes_.end();) it = seen.count(it->first) ? std::next(it) : nodes_.erase(it);
}

void ParameterBridge::on_request(const ParameterRequest& request) {
  ++requests_;
  if (pending_.fetch_add(1) >= max_pending_) {
    pending_.fetch_sub(1);
    ++refused_;
    server_.answer([&](Server& s) {
      s.client_status(request.client, kStatusError, "parameter request refused: too many requests in flight");
      s.parameter_values(request, "[]");  // a request with an id is always answered
    });
    return;
  }
  ctx_.executor().post([this, request] {
    pending_.fetch_sub(1);
    handle(request, [this, request](const nlohmann::json& values) {
      server_.answer([&](Server& s) { s.parameter_values(request, values.dump()); });
      if (request.set) notify_changes(values);  // subscribers hear of it now, not at the next poll
    });
  });
}

void ParameterBridge::poll(const ParameterSubscriptions& subscriptions) {
  if (polling_ || subscriptions.empty()) return;
  polling_ = true;
  ParameterRequest r;  // a get, answered to nobody: its values become updates
  if (!subscriptions.all) r.names.assign(subscriptions.names.begin(), subscriptions.names.end());
  handle(r, [this](const nlohmann::json& values) {
    polling_ = false;
    notify_changes(values);
  });
}

void ParameterBridge::notify_changes(const nlohmann::json& values) {
  nlohmann::json changed = nlohmann::json::array();
  for (const auto& v : values) {
    const auto seen = polled_.emplace(v["name"].get<std::string>(), v.dump());
    if (seen.second || seen.first->second == v.dump()) continue;
    seen.first->second = v.dump();
    changed.push_back(v);
  }
  if (!changed.empty()) server_.answer([&](Server& s) { s.parameter_updates(changed.dump()); });
}

void ParameterBridge::refuse(const ParameterRequest& request, const std::string& name, const std::string& reason) {
  ++refused_;
  ctx_.log().warn("client {}: {} not set: {}", request.remote, name, reason);
  server_.answer([&](Server& s) { s.client_status(request.client, kStatusError, "setParameters: " + name + " not set: " + reason); });
}

void ParameterBridge::handle(const ParameterRequest& request, std::function<void(const nlohmann::json&)> done) {
  auto g = std::make_shared<Gather>();
  g->request = request;
  g->done = std::move(done);
  // "/node/name.parameter": node names hold no '.', so the first one ends the node.
  std::map<std::string, std::vector<std::string>> by_node;
  std::map<std::string, nlohmann::json> entries;  // set: name -> {name, value[, type]}
  if (request.set)
    for (const auto& e : nlohmann::json::parse(request.values_json)) entries[e["name"]] = e;
  for (const std::string& full : request.names) {
    const auto dot = full.find('.');
    if (dot == std::string::npos || dot == 0) continue;
    by_node[full.substr(0, dot)].push_back(full.substr(dot + 1));
  }
  if (request.names.empty() && !request.set)
    for (const auto& kv : nodes_) by_node[kv.first];  // every parameter of every node
  for (const auto& entry : by_node) {
    const std::string node_name = entry.first;  // captured below: structured bindings cannot be (C++17)
    const std::vector<std::string> names = entry.second;
    const auto it = nodes_.find(node_name);
    if (it == nodes_.end()) continue;
    Node& node = *it->second;
    ++g->pending;
    if (!request.set) {
      get(node_name, names, g);
      continue;
    }
    SetReq req;
    std::vector<msg::Parameter> params;
    std::vector<std::string> sent_names;  // the names in `params`, in order
    for (const std::string& n : names) {
      const auto& e = entries[node_name + "." + n];
      const auto v = from_json(e["value"], e);
      if (!v) {
        refuse(request, node_name + "." + n, "not a ROS 2 bool, integer, double or string");
        continue;
      }
      msg::Parameter p;
      p.name(n);
      p.value(core::to_msg(*v));
      params.push_back(p);
      sent_names.push_back(n);
    }
    req.parameters(params);
    const bool sent = node.set->async_call(req, timeout_, [this, node_name, names, sent_names, g](std::optional<SetRes> res) {
      if (!res) refuse(g->request, node_name, "no answer from its set_parameters within " + std::to_string(timeout_.count()) + " ms");
      else
        for (std::size_t i = 0; i < res->results().size() && i < sent_names.size(); ++i)
          if (!res->results()[i].successful()) refuse(g->request, node_name + "." + sent_names[i], res->results()[i].reason());
      get(node_name, names, g);  // answer with what the node holds now
    });
    if (!sent) get(node_name, names, g);
  }
  if (g->pending == 0) g->done(g->values);
}

void ParameterBridge::get(const std::string& node_name, std::vector<std::string> names, std::shared_ptr<Gather> g) {
  // Looked up again each time: a node that went away meanwhile answers nothing, never a freed client.
  auto done = [g] {
    if (--g->pending == 0) g->done(g->values);
  };
  const auto it = nodes_.find(node_name);
  if (it == nodes_.end()) return done();
  auto ask = [this, node_name, g, done](const std::vector<std::string>& ns) {
    const auto n = nodes_.find(node_name);
    if (n == nodes_.end()) return done();
    GetReq req;
    req.names(ns);
    const bool sent = n->second->get->async_call(req, timeout_, [node_name, ns, g, done](std::optional<GetRes> res) {
      if (res)
        for (std::size_t i = 0; i < res->values().size() && i < ns.size(); ++i)
          if (const auto v = core::from_msg(res->values()[i])) g->values.push_back(to_json(node_name + "." + ns[i], *v));
      done();
    });
    if (!sent) done();
  };
  if (!names.empty()) return ask(names);
  const bool sent = it->second->list->async_call(ListReq(), timeout_, [ask, done](std::optional<ListRes> res) {
    if (res && !res->result().names().empty()) return ask(res->result().names());
    done();
  });
  if (!sent) done();
}

}  // namespace flexstereo::bridge
