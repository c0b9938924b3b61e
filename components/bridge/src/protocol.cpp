#include "protocol.hpp"

#include <algorithm>
#include <limits>
#include <set>

namespace flexstereo::bridge::protocol {

using nlohmann::json;

std::string server_info(const std::string& name, const std::map<std::string, std::string>& metadata,
                        const std::string& session_id, const std::vector<std::string>& capabilities) {
  json j = {{"op", "serverInfo"},
            {"name", name},
            {"capabilities", capabilities},
            {"metadata", metadata},
            {"sessionId", session_id}};
  // Clients may publish and call with CDR only (what the DDS side validates and forwards).
  auto has = [&](const char* c) { return std::find(capabilities.begin(), capabilities.end(), c) != capabilities.end(); };
  if (has("clientPublish") || has("services")) j["supportedEncodings"] = json::array({"cdr"});
  return j.dump();
}

std::string advertise(const std::vector<std::pair<uint32_t, const ChannelInfo*>>& channels) {
  json list = json::array();
  for (const auto& [id, c] : channels)
    list.push_back({{"id", id},
                    {"topic", c->topic},
                    {"encoding", c->encoding},
                    {"schemaName", c->schema_name},
                    {"schema", c->schema},
                    {"schemaEncoding", c->schema_encoding}});
  return json{{"op", "advertise"}, {"channels", list}}.dump();
}

std::string unadvertise(const std::vector<uint32_t>& channel_ids) {
  return json{{"op", "unadvertise"}, {"channelIds", channel_ids}}.dump();
}

std::string status(int level, const std::string& message) {
  return json{{"op", "status"}, {"level", level}, {"message", message}}.dump();
}

std::string message_data(uint32_t subscription_id, uint64_t timestamp_ns, const uint8_t* data, std::size_t size) {
  std::string f(kMessageHeaderBytes + size, '\0');
  f[0] = char(kOpMessageData);
  for (int i = 0; i < 4; ++i) f[1 + i] = char((subscription_id >> (8 * i)) & 0xff);
  for (int i = 0; i < 8; ++i) f[5 + i] = char((timestamp_ns >> (8 * i)) & 0xff);
  if (size) std::copy(data, data + size, f.begin() + kMessageHeaderBytes);
  return f;
}

std::string time(uint64_t timestamp_ns) {
  std::string f(1 + 8, '\0');
  f[0] = char(kOpTime);
  for (int i = 0; i < 8; ++i) f[1 + i] = char((timestamp_ns >> (8 * i)) & 0xff);
  return f;
}

std::string advertise_services(const std::vector<std::pair<uint32_t, const ServiceInfo*>>& services) {
  json list = json::array();
  for (const auto& entry : services) {
    const uint32_t id = entry.first;
    const ServiceInfo* s = entry.second;
    // Both forms: the current spec's request/response objects, and the schema strings older clients read.
    auto part = [s](const std::string& suffix, const std::string& schema) {
      return json{{"encoding", "cdr"}, {"schemaName", s->type + suffix}, {"schemaEncoding", "ros2msg"}, {"schema", schema}};
    };
    list.push_back({{"id", id},
                    {"name", s->name},
                    {"type", s->type},
                    {"request", part("_Request", s->request_schema)},
                    {"response", part("_Response", s->response_schema)},
                    {"requestSchema", s->request_schema},
                    {"responseSchema", s->response_schema}});
  }
  return json{{"op", "advertiseServices"}, {"services", list}}.dump();
}

std::string unadvertise_services(const std::vector<uint32_t>& service_ids) {
  return json{{"op", "unadvertiseServices"}, {"serviceIds", service_ids}}.dump();
}

namespace {

void put_u32(std::string& f, std::size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) f[at + i] = char((v >> (8 * i)) & 0xff);
}

uint32_t read_u32(const std::string& f, std::size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= uint32_t(uint8_t(f[at + i])) << (8 * i);
  return v;
}

}  // namespace

std::string service_call_response(const ServiceCall& call, const uint8_t* data, std::size_t size) {
  std::string f(1 + 12 + call.encoding.size() + size, '\0');
  f[0] = char(kOpServiceCallResponse);
  put_u32(f, 1, call.service_id);
  put_u32(f, 5, call.call_id);
  put_u32(f, 9, uint32_t(call.encoding.size()));
  std::copy(call.encoding.begin(), call.encoding.end(), f.begin() + 13);
  if (size) std::copy(data, data + size, f.begin() + 13 + std::ptrdiff_t(call.encoding.size()));
  return f;
}

std::string service_call_failure(uint32_t service_id, uint32_t call_id, const std::string& message) {
  return json{{"op", "serviceCallFailure"}, {"serviceId", service_id}, {"callId", call_id}, {"message", message}}.dump();
}

bool parse_service_call(const std::string& frame, ServiceCall& call) {
  if (frame.size() < 13 || uint8_t(frame[0]) != kOpServiceCallRequest) return false;
  call.service_id = read_u32(frame, 1);
  call.call_id = read_u32(frame, 5);
  const uint32_t n = read_u32(frame, 9);
  if (n > frame.size() - 13) return false;
  call.encoding = frame.substr(13, n);
  call.payload.assign(frame.begin() + 13 + std::ptrdiff_t(n), frame.end());
  return true;
}

std::string parameter_values(const nlohmann::json& parameters, const std::string& id) {
  json j = {{"op", "parameterValues"}, {"parameters", parameters}};
  if (!id.empty()) j["id"] = id;
  return j.dump();
}

std::string connection_graph_update(const ConnectionGraph& now, const ConnectionGraph* before) {
  using Ids = std::map<std::string, std::set<std::string>>;
  static const Ids kNone;
  // A topic is in the graph while anything publishes or subscribes it; a service while it has a provider.
  auto topic_in = [](const ConnectionGraph& g, const std::string& t) { return g.published.count(t) || g.subscribed.count(t); };
  auto changed = [&](const Ids& m, const Ids& old, const char* ids_key) {
    std::set<std::string> names;
    for (const auto& kv : m) names.insert(kv.first);
    for (const auto& kv : old) names.insert(kv.first);
    json out = json::array();
    for (const std::string& name : names) {
      const auto it = m.find(name), ot = old.find(name);
      const std::set<std::string> ids = it == m.end() ? std::set<std::string>{} : it->second;
      if (before && ot != old.end() && ot->second == ids) continue;  // unchanged
      if (ids.empty() && !(&m != &now.services && topic_in(now, name))) continue;  // gone: in the removed lists
      out.push_back({{"name", name}, {ids_key, ids}});
    }
    return out;
  };
  json removed_topics = json::array(), removed_services = json::array();
  if (before) {
    std::set<std::string> topics;
    for (const Ids* m : {&before->published, &before->subscribed})
      for (const auto& kv : *m) topics.insert(kv.first);
    for (const std::string& t : topics)
      if (!topic_in(now, t)) removed_topics.push_back(t);
    for (const auto& kv : before->services)
      if (!now.services.count(kv.first)) removed_services.push_back(kv.first);
  }
  return json{{"op", "connectionGraphUpdate"},
              {"publishedTopics", changed(now.published, before ? before->published : kNone, "publisherIds")},
              {"subscribedTopics", changed(now.subscribed, before ? before->subscribed : kNone, "subscriberIds")},
              {"advertisedServices", changed(now.services, before ? before->services : kNone, "providerIds")},
              {"removedTopics", removed_topics},
              {"removedServices", removed_services}}
      .dump();
}

namespace {

bool get_u32(const json& obj, const char* key, uint32_t& out) {
  const auto it = obj.find(key);
  if (it == obj.end() || !it->is_number_integer()) return false;
  if (it->is_number_unsigned()) {
    const auto v = it->get<uint64_t>();
    if (v > std::numeric_limits<uint32_t>::max()) return false;
    out = uint32_t(v);
    return true;
  }
  const auto v = it->get<int64_t>();
  if (v < 0 || v > int64_t(std::numeric_limits<uint32_t>::max())) return false;
  out = uint32_t(v);
  return true;
}

/// `key` of `j` as a list of unsigned 32-bit ids; each problem becomes an error naming `op`.
void get_u32_array(const json& j, const char* op, const char* key, std::vector<uint32_t>& out,
                   std::vector<std::string>& errors) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_array()) {
    errors.push_back(std::string(op) + ": '" + key + "' must be an array");
    return;
  }
  for (const auto& s : *it) {
    if (!s.is_number_integer() || s.get<int64_t>() < 0 || s.get<int64_t>() > int64_t(std::numeric_limits<uint32_t>::max()))
      errors.push_back(std::string(op) + ": ids in '" + key + "' are unsigned 32-bit integers, got " + s.dump());
    else
      out.push_back(s.get<uint32_t>());
  }
}

}  // namespace

Request parse_request(const std::string& text) {
  Request r;
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    r.errors.push_back("malformed JSON message");
    return r;
  }
  if (!j.is_object() || !j.contains("op") || !j["op"].is_string()) {
    r.errors.push_back("message is not a JSON object with a string 'op'");
    return r;
  }
  const std::string op = j["op"];
  if (op == "subscribe") {
    r.op = Request::kSubscribe;
    const auto it = j.find("subscriptions");
    if (it == j.end() || !it->is_array()) {
      r.errors.push_back("subscribe: 'subscriptions' must be an array");
      return r;
    }
    for (const auto& s : *it) {
      uint32_t id = 0, channel = 0;
      if (!s.is_object() || !get_u32(s, "id", id) || !get_u32(s, "channelId", channel))
        r.errors.push_back("subscribe: each subscription needs unsigned 32-bit 'id' and 'channelId', got " + s.dump());
      else
        r.subscriptions.emplace_back(id, channel);
    }
  } else if (op == "unsubscribe") {
    r.op = Request::kUnsubscribe;
    get_u32_array(j, "unsubscribe", "subscriptionIds", r.subscription_ids, r.errors);
  } else if (op == "advertise") {
    r.op = Request::kAdvertise;
    const auto it = j.find("channels");
    if (it == j.end() || !it->is_array()) {
      r.errors.push_back("advertise: 'channels' must be an array");
      return r;
    }
    for (const auto& c : *it) {
      ClientAdvertisement a;
      const bool ok = c.is_object() && get_u32(c, "id", a.id) && c.contains("topic") && c["topic"].is_string() &&
                      c.contains("encoding") && c["encoding"].is_string() && c.contains("schemaName") &&
                      c["schemaName"].is_string();
      if (!ok) {
        r.errors.push_back("advertise: each channel needs 'id', 'topic', 'encoding', 'schemaName', got " + c.dump());
        continue;
      }
      a.topic = c["topic"];
      a.encoding = c["encoding"];
      a.schema_name = c["schemaName"];
      r.advertised.push_back(std::move(a));
    }
  } else if (op == "unadvertise") {
    r.op = Request::kUnadvertise;
    get_u32_array(j, "unadvertise", "channelIds", r.channel_ids, r.errors);
  } else if (op == "getParameters" || op == "setParameters") {
    const bool set = op == "setParameters";
    r.op = set ? Request::kSetParameters : Request::kGetParameters;
    if (j.contains("id")) {
      if (!j["id"].is_string()) r.errors.push_back(op + ": 'id' must be a string");
      else r.request_id = j["id"];
    }
    const auto it = j.find(set ? "parameters" : "parameterNames");
    if (it == j.end() || !it->is_array()) {
      r.errors.push_back(op + ": '" + (set ? "parameters" : "parameterNames") + "' must be an array");
      r.op = Request::kNone;  // not "every parameter"
      return r;
    }
    for (const auto& p : *it) {
      const json* name = set ? (p.is_object() && p.contains("name") ? &p["name"] : nullptr) : &p;
      if (!name || !name->is_string() || (set && !p.contains("value"))) {
        r.errors.push_back(op + ": each entry needs a string name" + (set ? " and a value" : "") + ", got " + p.dump());
        continue;
      }
      if (set && p.contains("type") && !p["type"].is_string()) {
        r.errors.push_back(op + ": 'type' must be a string, got " + p.dump());
        continue;
      }
      r.parameter_names.push_back(*name);
      if (!set) continue;
      json entry = {{"name", *name}, {"value", p["value"]}};
      if (p.contains("type")) entry["type"] = p["type"];  // float64: a double even when written as 3
      r.parameters.push_back(std::move(entry));
    }
  } else if (op == "subscribeParameterUpdates" || op == "unsubscribeParameterUpdates") {
    r.op = op == "subscribeParameterUpdates" ? Request::kSubscribeParameters : Request::kUnsubscribeParameters;
    const auto it = j.find("parameterNames");
    if (it == j.end() || !it->is_array()) {
      r.errors.push_back(op + ": 'parameterNames' must be an array");
      r.op = Request::kNone;
      return r;
    }
    for (const auto& p : *it) {
      if (p.is_string()) r.parameter_names.push_back(p);
      else r.errors.push_back(op + ": parameter names are strings, got " + p.dump());
    }
  } else if (op == "subscribeConnectionGraph") {
    r.op = Request::kSubscribeGraph;
  } else if (op == "unsubscribeConnectionGraph") {
    r.op = Request::kUnsubscribeGraph;
  } else {
    r.errors.push_back("unsupported op '" + op + "' (subscribe, unsubscribe, subscribeConnectionGraph, "
                       "unsubscribeConnectionGraph, getParameters, setParameters, subscribeParameterUpdates, "
                       "unsubscribeParameterUpdates, and with clientPublish "
                       "advertise, unadvertise)");
  }
  return r;
}

bool parse_client_message(const std::string& frame, uint32_t& channel_id, const uint8_t*& data, std::size_t& size) {
  if (frame.size() < 5 || uint8_t(frame[0]) != kOpMessageData) return false;
  channel_id = 0;
  for (int i = 0; i < 4; ++i) channel_id |= uint32_t(uint8_t(frame[1 + i])) << (8 * i);
  data = reinterpret_cast<const uint8_t*>(frame.data()) + 5;
  size = frame.size() - 5;
  return true;
}

}  // namespace flexstereo::bridge::protocol
