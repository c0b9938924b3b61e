// Sessions' data path: advertised channels, client subscriptions, and publish() with its per-client
// rate limits and send budgets (a slow client loses its own large frames first, then every frame).
#include "sessions.hpp"

namespace flexstereo::bridge {

uint32_t Sessions::add_channel(const ChannelInfo& info) {
  std::lock_guard<std::mutex> lock(mutex_);
  const uint32_t id = next_channel_++;
  Channel& ch = channels_[id];
  ch.info = info;
  for (std::size_t i = 0; i < rate_patterns_.size(); ++i) {
    if (std::regex_match(info.topic, rate_patterns_[i])) {
      ch.min_interval_ns = int64_t(1e9 / opt_.rate_limits[i].max_rate_hz);
      break;
    }
  }
  const std::string msg = protocol::advertise({{id, &ch.info}});
  for (const auto& [cid, c] : clients_) send(c, msg, false);
  return id;
}

void Sessions::remove_channel(uint32_t channel_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!channels_.erase(channel_id)) return;
  const std::string msg = protocol::unadvertise({channel_id});
  for (auto& [cid, c] : clients_) {
    const auto s = c.subscriptions.find(channel_id);
    if (s != c.subscriptions.end()) {
      c.channel_of.erase(s->second.id);
      c.subscriptions.erase(s);
    }
    send(c, msg, false);
  }
}

void Sessions::publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, std::size_t size) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto ch = channels_.find(channel_id);
  if (ch == channels_.end()) return;
  if (ch->second.info.latched) {
    ch->second.last = std::make_shared<const std::string>(reinterpret_cast<const char*>(data), size);
    ch->second.last_timestamp_ns = timestamp_ns;
  }
  const int64_t now = steady_ns();
  const std::size_t frame_bytes = protocol::kMessageHeaderBytes + size;
  for (auto& [cid, c] : clients_) {
    const auto s = c.subscriptions.find(channel_id);
    if (s == c.subscriptions.end()) continue;
    Subscription& sub = s->second;
    if (ch->second.min_interval_ns > 0 && sub.last_sent_ns != std::numeric_limits<int64_t>::min() &&
        now - sub.last_sent_ns < ch->second.min_interval_ns) {
      ++c.rate_limited;
      continue;
    }
    const std::size_t backlog = c.link->backlog();
    if (backlog > opt_.send_limit_bytes || (frame_bytes >= opt_.large_frame_bytes && backlog > opt_.send_budget_bytes)) {
      ++c.dropped;
      c.link->refresh();
      continue;
    }
    sub.last_sent_ns = now;
    ++c.sent;
    send(c, protocol::message_data(sub.id, timestamp_ns, data, size), true);
  }
}

void Sessions::broadcast_time(uint64_t timestamp_ns) {
  if (!opt_.time_capability) return;
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [cid, c] : clients_) send(c, protocol::time(timestamp_ns), true);
}

std::size_t Sessions::subscribers(uint32_t channel_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return subscribers_locked(channel_id);
}

std::size_t Sessions::subscribers_locked(uint32_t channel) const {
  std::size_t n = 0;
  for (const auto& [cid, c] : clients_) n += c.subscriptions.count(channel);
  return n;
}

std::string Sessions::advertise_all() const {
  std::vector<std::pair<uint32_t, const ChannelInfo*>> list;
  for (const auto& [id, ch] : channels_) list.emplace_back(id, &ch.info);
  return protocol::advertise(list);
}

void Sessions::subscribe(Client& c, uint32_t sub_id, uint32_t channel, Deferred& d) {
  const auto ch = channels_.find(channel);
  if (ch == channels_.end()) return status(c, protocol::kError, "subscribe: unknown channel " + std::to_string(channel));
  if (c.channel_of.count(sub_id))
    return status(c, protocol::kError, "subscribe: subscription id " + std::to_string(sub_id) + " is in use");
  if (c.subscriptions.count(channel))
    return status(c, protocol::kError, "subscribe: already subscribed to channel " + std::to_string(channel));
  const bool first = subscribers_locked(channel) == 0;
  c.channel_of[sub_id] = channel;
  c.subscriptions[channel].id = sub_id;
  if (first) d.demand.emplace_back(channel, true);
  if (ch->second.last) {
    const auto& last = *ch->second.last;
    send(c, protocol::message_data(sub_id, ch->second.last_timestamp_ns, reinterpret_cast<const uint8_t*>(last.data()), last.size()),
         true);
    ++c.sent;
  }
}

void Sessions::unsubscribe(Client& c, uint32_t sub_id, Deferred& d) {
  const auto it = c.channel_of.find(sub_id);
  if (it == c.channel_of.end()) return status(c, protocol::kWarning, "unsubscribe: no subscription " + std::to_string(sub_id));
  const uint32_t channel = it->second;
  c.subscriptions.erase(channel);
  c.channel_of.erase(it);
  if (subscribers_locked(channel) == 0) d.demand.emplace_back(channel, false);
}

}  // namespace flexstereo::bridge
