// Sessions' parameters and parametersSubscribe capabilities: only allowlisted `/node/name.parameter`
// names are passed on, shown or sent as updates; a get of other names says nothing about them, a set of
// one is refused with a status. The component reads and writes the nodes' ROS 2 parameter services.
#include "sessions.hpp"

namespace flexstereo::bridge {

void Sessions::parameter_request(Client& c, const protocol::Request& req) {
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
    if (!r.id.empty()) send(c, protocol::parameter_values(nlohmann::json::array(), r.id), false);
    return;
  }
  r.values_json = values.dump();
  if (opt_.on_parameter_request) opt_.on_parameter_request(r);
}

void Sessions::subscribe_parameters(Client& c, const protocol::Request& req) {
  const bool on = req.op == protocol::Request::kSubscribeParameters;
  if (!parameters_subscribe())
    return status(c, protocol::kError, std::string(on ? "subscribe" : "unsubscribe") +
                                           "ParameterUpdates: this server has no parametersSubscribe capability");
  if (!on && req.parameter_names.empty()) {  // "leave empty to unsubscribe from all"
    c.parameters.clear();
    c.all_parameters = false;
    return;
  }
  if (on && req.parameter_names.empty()) c.all_parameters = true;  // every allowlisted one, as it is polled
  for (const std::string& name : req.parameter_names) {
    if (!on) c.parameters.erase(name);
    else if (parameter_allowed(name)) c.parameters.insert(name);  // others: silently, as for a get
  }
}

ParameterSubscriptions Sessions::parameter_subscriptions() const {
  std::lock_guard<std::mutex> lock(mutex_);
  ParameterSubscriptions s;
  for (const auto& [id, c] : clients_) {
    s.all = s.all || c.all_parameters;
    s.names.insert(c.parameters.begin(), c.parameters.end());
  }
  return s;
}

/// Entries of `parameters_json` (an array of {name, value[, type]}) that are allowlisted.
static nlohmann::json allowed_entries(const std::string& parameters_json, const std::vector<std::regex>& allowlist) {
  nlohmann::json in = nlohmann::json::parse(parameters_json, nullptr, false), out = nlohmann::json::array();
  if (in.is_array())
    for (auto& p : in)
      if (p.is_object() && p.contains("name") && p["name"].is_string() && matches_any(allowlist, p["name"]))
        out.push_back(p);
  return out;
}

void Sessions::parameter_values(const ParameterRequest& request, const std::string& parameters_json) {
  if (request.set && request.id.empty()) return;
  const nlohmann::json out = allowed_entries(parameters_json, parameter_patterns_);
  std::lock_guard<std::mutex> lock(mutex_);
  if (const Client* c = find(request.client)) send(*c, protocol::parameter_values(out, request.id), false);
}

void Sessions::parameter_updates(const std::string& parameters_json) {
  const nlohmann::json in = allowed_entries(parameters_json, parameter_patterns_);
  if (in.empty()) return;
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [id, c] : clients_) {
    nlohmann::json mine = nlohmann::json::array();
    for (const auto& p : in)
      if (c.all_parameters || c.parameters.count(p["name"].get<std::string>())) mine.push_back(p);
    if (!mine.empty()) send(c, protocol::parameter_values(mine, ""), false);
  }
}

}  // namespace flexstereo::bridge
