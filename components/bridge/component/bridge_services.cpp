#include "bridge_services.hpp"

#include <algorithm>
#include <cstdio>
#include <set>
#include <utility>

#include "flexstereo_msgs/ros2msg_schemas.hpp"

namespace flexstereo::bridge {

namespace {

/// "pkg/srv/Name_Request" -> "pkg/srv/Name" ("" otherwise).
std::string service_type_of_request(const std::string& ros_type) {
  const std::string sfx = "_Request";
  if (ros_type.find("/srv/") == std::string::npos || ros_type.size() <= sfx.size() ||
      ros_type.compare(ros_type.size() - sfx.size(), sfx.size(), sfx) != 0)
    return "";
  return ros_type.substr(0, ros_type.size() - sfx.size());
}

/// pkg/srv/Name -> the DDS type of its request or response part.
std::string dds_part(const std::string& type, const char* part) {
  const auto a = type.find('/'), b = type.rfind('/');
  return type.substr(0, a) + "::srv::dds_::" + type.substr(b + 1) + "_" + part + "_";
}

std::string prefix_hex(const eprosima::fastrtps::rtps::GuidPrefix_t& p) {
  std::string s;
  char b[3];
  for (auto o : p.value) {
    std::snprintf(b, sizeof b, "%02x", unsigned(o));
    s += b;
  }
  return s;
}

}  // namespace

namespace {

struct Served {
  std::string type;
  std::vector<const core::EndpointInfo*> providers;  // their request readers
};

/// Services whose server is complete: a participant (remote, or this one when the bridge shares a
/// process with the stages) with a request reader on rq<name>Request of a `pkg/srv/Name_Request` type
/// and a reply writer on rr<name>Reply; a half-discovered or half-gone server cannot answer. Clients,
/// the bridge's own included, write requests and read replies, so never count.
std::map<std::string, Served> served(const std::vector<core::EndpointInfo>& endpoints) {
  std::set<std::pair<std::string, eprosima::fastrtps::rtps::GuidPrefix_t>> reply_writers;
  for (const auto& e : endpoints)
    if (e.writer) reply_writers.emplace(e.dds_topic, e.guid.guidPrefix);
  std::map<std::string, Served> out;
  for (const auto& e : endpoints) {
    if (e.writer) continue;
    const std::string name = core::service_of_request_topic(e.dds_topic), type = service_type_of_request(e.ros_type);
    if (name.empty() || type.empty()) continue;
    std::string reply;
    try {
      reply = core::service_reply_topic(name);
    } catch (const std::exception&) {
      continue;  // not a valid ROS name
    }
    if (!reply_writers.count({reply, e.guid.guidPrefix})) continue;
    Served& s = out[name];
    if (s.type.empty()) s.type = type;  // a name with two types keeps the first seen
    if (s.type == type) s.providers.push_back(&e);
  }
  return out;
}

}  // namespace

std::map<std::string, std::string> discover_services(const std::vector<core::EndpointInfo>& endpoints) {
  std::map<std::string, std::string> out;
  for (const auto& [name, s] : served(endpoints)) out.emplace(name, s.type);
  return out;
}

ConnectionGraph connection_graph_of(const std::vector<core::EndpointInfo>& endpoints,
                                    const std::function<std::string(const core::EndpointInfo&)>& name_of) {
  ConnectionGraph g;
  auto id_of = [&](const core::EndpointInfo& e) {
    std::string id = name_of(e);
    return id.empty() ? prefix_hex(e.guid.guidPrefix) : id;
  };
  for (const auto& e : endpoints)
    if (!e.ros_topic.empty()) (e.writer ? g.published : g.subscribed)[e.ros_topic].insert(id_of(e));
  for (const auto& [name, s] : served(endpoints))
    for (const core::EndpointInfo* e : s.providers) g.services[name].insert(id_of(*e));
  return g;
}

/// ServiceClientBase with its untyped send made public: the payloads are the clients' CDR as it came.
class ServiceBridge::RawClient : public core::ServiceClientBase {
 public:
  RawClient(core::Context& ctx, const std::string& name, const std::string& type)
      : ServiceClientBase(ctx, name, dds_part(type, "Request"), dds_part(type, "Response")) {
    start();
  }
  using ServiceClientBase::Done;
  using ServiceClientBase::send;
};

ServiceBridge::ServiceBridge(core::Context& ctx, ServerLink& server, std::chrono::milliseconds timeout, int max_pending)
    : ctx_(ctx), server_(server), timeout_(timeout), max_pending_(max_pending) {}

ServiceBridge::~ServiceBridge() = default;

void ServiceBridge::update(const std::map<std::string, std::string>& services) {
  for (auto it = services_.begin(); it != services_.end();) {
    const auto now = services.find(it->first);
    if (now != services.end() && now->second == it->second.type) {
      ++it;
      continue;
    }
    if (it->second.id) {
      ctx_.log().info("unadvertising service {} (no server left)", it->first);
      server_.server().remove_service(it->second.id);
      names_.erase(it->second.id);
    }
    it = services_.erase(it);
  }
  for (const auto& [name, type] : services) {
    if (services_.count(name)) continue;
    Entry& e = services_[name];
    e.type = type;
    const char* req = flexstereo_msgs::ros2msg_schema(type + "_Request");
    const char* res = flexstereo_msgs::ros2msg_schema(type + "_Response");
    if (!req || !res) continue;  // kept (id 0) so it is not looked at again
    e.id = server_.server().add_service({name, type, req, res});
    if (!e.id) continue;  // not on the allowlist
    e.client = std::make_unique<RawClient>(ctx_, name, type);
    names_[e.id] = name;
    ctx_.log().info("advertising service {} [{}] as {}", name, type, e.id);
  }
}

void ServiceBridge::on_call(const ServiceCall& call) {
  ++calls_;
  if (pending_.fetch_add(1) >= max_pending_) {
    pending_.fetch_sub(1);
    ++failed_;
    server_.server().fail(call, "too many calls in flight");
    return;
  }
  ctx_.executor().post([this, call] {
    pending_.fetch_sub(1);
    forward(call);
  });
}

void ServiceBridge::forward(const ServiceCall& call) {
  const auto n = names_.find(call.service_id);
  const auto it = n == names_.end() ? services_.end() : services_.find(n->second);
  if (it == services_.end() || !it->second.client) return respond(call, nullptr, "the service is no longer offered");
  const int64_t seq = it->second.client->send(call.payload, timeout_,
                                              [this, call](const std::vector<uint8_t>* reply) { respond(call, reply); });
  if (seq < 0) respond(call, nullptr, "DDS refused to write the request to " + call.service);
}

void ServiceBridge::respond(const ServiceCall& call, const std::vector<uint8_t>* reply, const std::string& why) {
  ++(reply ? answered_ : failed_);
  server_.answer([&](Server& s) {
    if (reply) return s.respond(call, reply->data(), reply->size());
    s.fail(call, !why.empty() ? why : "no reply from " + call.service + " within " + std::to_string(timeout_.count()) + " ms");
  });
}

}  // namespace flexstereo::bridge
