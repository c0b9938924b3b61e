// Sessions' services capability: the allowlisted services clients may call, and the calls. A call names
// the service by the id advertised here, so nothing off the allowlist is reachable; the component does
// the DDS call off the io thread and answers through answer().
#include "sessions.hpp"

namespace flexstereo::bridge {

uint32_t Sessions::add_service(const ServiceInfo& info) {
  if (!matches_any(service_patterns_, info.name)) return 0;
  std::lock_guard<std::mutex> lock(mutex_);
  const uint32_t id = next_service_++;
  const ServiceInfo& s = services_[id] = info;
  const std::string msg = protocol::advertise_services({{id, &s}});
  for (const auto& [cid, c] : clients_) send(c, msg, false);
  return id;
}

void Sessions::remove_service(uint32_t service_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!services_.erase(service_id)) return;
  const std::string msg = protocol::unadvertise_services({service_id});
  for (const auto& [cid, c] : clients_) send(c, msg, false);
}

std::string Sessions::advertise_services_all() const {
  std::vector<std::pair<uint32_t, const ServiceInfo*>> list;
  for (const auto& [id, info] : services_) list.emplace_back(id, &info);
  return protocol::advertise_services(list);
}

void Sessions::answer(const ServiceCall& call, std::string frame, bool binary) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (const Client* c = find(call.client)) send(*c, std::move(frame), binary);
}

void Sessions::service_call(Client& c, const std::string& frame) {
  if (!take_token(c)) return;
  if (!services()) {
    ++c.refused;  // never acted on
    return status(c, protocol::kError, "service calls are not supported (no services capability)");
  }
  ServiceCall call;
  if (!protocol::parse_service_call(frame, call) || call.payload.size() > opt_.client_publish.max_message_bytes) {
    ++c.refused;
    return status(c, protocol::kError, "service call refused: malformed or too large");
  }
  const auto s = services_.find(call.service_id);
  std::string why;
  if (s == services_.end()) why = "unknown service id " + std::to_string(call.service_id);
  else if (call.encoding != "cdr") why = "encoding '" + call.encoding + "' (only cdr)";
  if (!why.empty()) {
    ++c.refused;
    return send(c, protocol::service_call_failure(call.service_id, call.call_id, why), false);
  }
  call.client = c.id;
  call.remote = c.remote;
  call.service = s->second.name;
  ++c.service_calls;
  if (opt_.on_service_call) opt_.on_service_call(call);
}

}  // namespace flexstereo::bridge
