#include "bridge_publish.hpp"

namespace flexstereo::bridge {

PublishBridge::PublishBridge(core::Context& ctx, std::string role, int max_pending,
                             std::function<void(const std::string&)> note_action)
    : ctx_(ctx), role_(std::move(role)), max_pending_(max_pending), note_action_(std::move(note_action)) {
  ctx.participant().qos().check_role(role_, true);
}

PublishBridge::~PublishBridge() = default;

bool PublishBridge::on_advertise(const ClientChannel& c, std::string& why) {
  if (!core::has_raw_type_support(c.schema_name)) {
    why = "type '" + c.schema_name + "' has no type support here";
    return false;
  }
  note_action_("client " + c.remote + " advertised " + c.topic + " [" + c.schema_name + "]");
  return true;
}

void PublishBridge::on_message(const ClientChannel& c, const uint8_t* d, std::size_t n) {
  if (pending_.fetch_add(1) >= max_pending_) {
    pending_.fetch_sub(1);
    ++dropped_;
    return;
  }
  ctx_.executor().post([this, c, payload = std::vector<uint8_t>(d, d + n)] {
    pending_.fetch_sub(1);
    publish(c, payload);
  });
}

void PublishBridge::on_unadvertise(const ClientChannel& c) {
  ctx_.executor().post([this, c] { release(c); });
}

void PublishBridge::publish(const ClientChannel& c, const std::vector<uint8_t>& payload) {
  const Key key{c.topic, c.schema_name};
  auto it = writers_.find(key);
  if (it == writers_.end()) {
    try {
      it = writers_.emplace(key, Writer{core::create_raw_publisher(ctx_, c.schema_name, c.topic, role_), {}}).first;
    } catch (const std::exception& e) {
      ++invalid_;
      note_action_("client " + c.remote + ": cannot publish " + c.topic + ": " + e.what());
      return;
    }
  }
  if (it->second.users.insert({c.client, c.id}).second) note_action_("client " + c.remote + " publishes on " + c.topic);
  try {
    it->second.pub->publish(payload.data(), payload.size());
    ++published_;
  } catch (const std::invalid_argument& e) {  // not a valid CDR payload of the type
    if (invalid_++ == 0) ctx_.log().warn("client {} sent an invalid {} on {}: {}", c.remote, c.schema_name, c.topic, e.what());
  }
}

void PublishBridge::release(const ClientChannel& c) {
  note_action_("client " + c.remote + " stopped publishing on " + c.topic);
  const auto it = writers_.find({c.topic, c.schema_name});
  if (it == writers_.end()) return;
  it->second.users.erase({c.client, c.id});
  if (it->second.users.empty()) writers_.erase(it);
}

}  // namespace flexstereo::bridge
