// Sessions' clientPublish: a client advertising channels on allowlisted topics and sending messages on
// them. Only accepted messages reach the component, which queues them for DDS with a bound.
#include "sessions.hpp"

namespace flexstereo::bridge {

void Sessions::advertise(Client& c, const protocol::ClientAdvertisement& a) {
  if (!client_publish()) return status(c, protocol::kError, "advertise: this server has no clientPublish capability");
  std::string why;
  if (!matches_any(publish_patterns_, a.topic)) why = "topic " + a.topic + " is not in the client_topic_whitelist";
  else if (a.encoding != "cdr") why = "encoding '" + a.encoding + "' (only cdr)";
  else if (c.published.count(a.id)) why = "client channel " + std::to_string(a.id) + " is advertised already";
  ClientChannel ch{c.id, c.remote, a.id, a.topic, a.schema_name};
  if (why.empty() && opt_.on_client_advertise && !opt_.on_client_advertise(ch, why) && why.empty()) why = "refused";
  if (!why.empty()) {
    log(1, "client " + c.remote + " refused to advertise " + a.topic + ": " + why);
    return status(c, protocol::kError, "advertise refused: " + why);
  }
  log(0, "client " + c.remote + " advertised " + a.topic + " (" + a.schema_name + ")");
  c.published.emplace(a.id, std::move(ch));
}

void Sessions::unadvertise(Client& c, uint32_t channel_id, Deferred& d) {
  const auto p = c.published.find(channel_id);
  if (p == c.published.end()) return status(c, protocol::kWarning, "unadvertise: no client channel " + std::to_string(channel_id));
  log(0, "client " + c.remote + " unadvertised " + p->second.topic);
  d.unadvertised.push_back(p->second);
  c.published.erase(p);
}

void Sessions::client_message(Client& c, const std::string& frame) {
  if (!take_token(c)) return;
  if (!client_publish()) {
    ++c.refused;  // never acted on
    return status(c, protocol::kError, "binary client messages are not supported (no clientPublish capability)");
  }
  uint32_t id = 0;
  const uint8_t* data = nullptr;
  std::size_t size = 0;
  const auto p = protocol::parse_client_message(frame, id, data, size) ? c.published.find(id) : c.published.end();
  if (p == c.published.end() || size > opt_.client_publish.max_message_bytes) {
    ++c.refused;
    return status(c, protocol::kError, "client message refused: malformed, too large or on an unadvertised channel");
  }
  ++c.client_messages;
  if (opt_.on_client_message) opt_.on_client_message(p->second, data, size);
}

}  // namespace flexstereo::bridge
