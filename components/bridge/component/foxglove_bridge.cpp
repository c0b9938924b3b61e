// foxglove_bridge: serves every ROS 2 topic on the domain to Foxglove over its WebSocket protocol
// (docs/bridge.md). Topics come from the participant's topic graph (remote and local writers); each
// (topic, type) with type support and a ros2msg schema is advertised with encoding cdr, and a DDS reader
// exists only while some client subscribes (lazy, as ROS's foxglove_bridge). CDR payloads are forwarded
// unchanged. All DDS work runs on this component's executor; the server's io thread only posts here.
//   parameters: see bringup/params/bridge.yaml
#include <algorithm>
#include <map>
#include <regex>
#include <set>

#include "flexstereo/bridge/server.hpp"
#include "flexstereo/bridge/components.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/core/raw_topic.hpp"
#include "flexstereo_msgs/ros2msg_schemas.hpp"

namespace flexstereo::bridge {
namespace {

/// foxglove_bridge's own parameter names are accepted beside ours (`topic_whitelist` for `topics`,
/// `send_buffer_limit` for `send_limit_bytes`); giving both is an error.
std::string key_of(const ConfigNode& p, const std::string& ours, const std::string& reference) {
  if (p.has(ours) && p.has(reference)) throw p.error(reference, "give `" + ours + "` or `" + reference + "`, not both");
  return p.has(reference) ? reference : ours;
}

ServerOptions server_options(const ConfigNode& p, bool use_sim_time, spdlog::logger& log) {
  ServerOptions o;
  o.time_capability = use_sim_time;
  o.address = p.get<std::string>("address", o.address);
  o.port = static_cast<uint16_t>(p.get_int_in_range("port", o.port, 0, 65535));
  o.name = p.get<std::string>("server_name", o.name);
  o.metadata["ROS_DISTRO"] = p.get<std::string>("ros_distro", "jazzy");
  o.send_budget_bytes = std::size_t(p.get_in_range("send_budget_bytes", double(o.send_budget_bytes), 1024, 1e10));
  o.send_limit_bytes = std::size_t(p.get_in_range(key_of(p, "send_limit_bytes", "send_buffer_limit"), double(o.send_limit_bytes), 1024, 1e10));
  o.large_frame_bytes = std::size_t(p.get_in_range("large_frame_bytes", double(o.large_frame_bytes), 1, 1e10));
  if (o.send_limit_bytes < o.send_budget_bytes) throw p.error("send_limit_bytes", "must be >= send_budget_bytes");
  if (p.has("max_rate_hz")) {
    const ConfigNode rates = p.child("max_rate_hz");
    for (const std::string& pattern : rates.keys()) {
      o.rate_limits.push_back({pattern, rates.get_in_range(pattern, 0.0, 1e-3, 1e6)});
    }
  }
  o.log = [&log](int level, const std::string& text) {
    log.log(level == 0 ? spdlog::level::info : level == 1 ? spdlog::level::warn : spdlog::level::err, "{}", text);
  };
  return o;
}

class FoxgloveBridge : public core::Component {
 public:
  explicit FoxgloveBridge(core::Context& ctx) : Component(ctx) {
    const ConfigNode& p = ctx.params();
    const std::string topics_key = key_of(p, "topics", "topic_whitelist");
    for (const auto& pattern : p.get<std::vector<std::string>>(topics_key, {".*"})) {
      try {
        whitelist_.emplace_back(pattern, std::regex::ECMAScript);
      } catch (const std::regex_error& e) {
        throw p.error(topics_key, "'" + pattern + "' is not a valid regex: " + e.what());
      }
    }
    const auto& defaults = core::default_large_types();
    for (const auto& t : p.get<std::vector<std::string>>("large_types", {defaults.begin(), defaults.end()}))
      large_types_.insert(t);
    const ConfigNode r = p.child("roles");
    roles_.latched = r.get<std::string>("latched", roles_.latched);
    roles_.reliable = r.get<std::string>("reliable", roles_.reliable);
    roles_.reliable_large = r.get<std::string>("reliable_large", roles_.reliable_large);
    roles_.best_effort = r.get<std::string>("best_effort", roles_.best_effort);
    roles_.best_effort_large = r.get<std::string>("best_effort_large", roles_.best_effort_large);
    for (const auto* role : {&roles_.latched, &roles_.reliable, &roles_.reliable_large, &roles_.best_effort,
                             &roles_.best_effort_large})
      ctx.participant().qos().check_role(*role, false);
    const double poll = p.get_in_range("graph_poll_period_s", 0.5, 0.01, 60.0);

    ServerOptions o = server_options(p, ctx.use_sim_time(), ctx.log());
    o.on_demand = [this](uint32_t, bool) { ctx_.executor().post([this] { sync_readers(); }); };
    const std::string address = o.address;
    server_ = std::make_unique<Server>(std::move(o));
    ctx.log().info("Foxglove WebSocket server on ws://{}:{}", address, server_->port());
    if (ctx.use_sim_time()) {
      // Capability `time`: clients follow the data's /clock (each sample, rclcpp's ClockQoS).
      clock_sub_ = ctx.create_subscription<msg::Clock>("/clock", "clock", [this](const msg::Clock& c, const core::MessageInfo&) {
        server_->broadcast_time(static_cast<uint64_t>(std::max<int64_t>(0, msg::to_ns(c.clock()))));
      });
    }
    ctx.create_timer(std::chrono::nanoseconds(int64_t(poll * 1e9)), [this] { refresh_graph(); });
    ctx.executor().post([this] { refresh_graph(); });
  }
  ~FoxgloveBridge() override {
    clock_sub_.reset();
    server_.reset();  // no more demand callbacks
    channels_.clear();
  }

 private:
  struct Entry {
    uint32_t id = 0;
    std::string role;
    std::unique_ptr<core::SubscriptionBase> reader;
  };
  using Key = std::pair<std::string, std::string>;  // (ros topic, ros type)

  bool wanted(const std::string& topic) const {
    for (const auto& re : whitelist_)
      if (std::regex_match(topic, re)) return true;
    return false;
  }

  std::string role_for(const std::string& type, bool reliable, bool transient_local) const {
    return roles_.for_offered(reliable, transient_local, large_types_.count(type) > 0);
  }

  void refresh_graph() {
    const auto version = ctx_.participant().topic_graph().version();
    if (version == graph_version_) return;
    graph_version_ = version;
    struct Offer {
      bool reliable = true, transient_local = true;
    };
    std::map<Key, Offer> offers;
    for (const auto& e : ctx_.participant().topic_graph().endpoints()) {
      if (!e.writer || e.ros_topic.empty() || e.ros_type.empty() || !wanted(e.ros_topic)) continue;
      if (!core::has_raw_type_support(e.ros_type) || !flexstereo_msgs::ros2msg_schema(e.ros_type)) {
        if (unsupported_.insert(e.ros_type).second)
          ctx_.log().warn("not bridging {}: no type support for {}", e.ros_topic, e.ros_type);
        continue;
      }
      Offer& o = offers[{e.ros_topic, e.ros_type}];
      o.reliable = o.reliable && e.reliable;
      o.transient_local = o.transient_local && e.transient_local;
    }
    for (auto it = channels_.begin(); it != channels_.end();) {
      if (offers.count(it->first)) {
        ++it;
        continue;
      }
      ctx_.log().info("unadvertising {} (no writer left)", it->first.first);
      server_->remove_channel(it->second.id);
      it = channels_.erase(it);
    }
    for (const auto& [key, offer] : offers) {
      const std::string role = role_for(key.second, offer.reliable, offer.transient_local);
      auto it = channels_.find(key);
      if (it == channels_.end()) {
        ChannelInfo info;
        info.topic = key.first;
        info.schema_name = key.second;
        info.schema = flexstereo_msgs::ros2msg_schema(key.second);
        info.latched = offer.transient_local;
        Entry e;
        e.id = server_->add_channel(info);
        e.role = role;
        ctx_.log().info("advertising {} [{}] as channel {} (reader role {})", key.first, key.second, e.id, role);
        channels_.emplace(key, std::move(e));
      } else if (it->second.role != role) {
        it->second.role = role;  // the writers' QoS changed: a new reader with the matching role
        it->second.reader.reset();
      }
    }
    sync_readers();
  }

  // A DDS reader exactly for the channels some client subscribes to.
  void sync_readers() {
    for (auto& [key, e] : channels_) {
      const bool want = server_->subscribers(e.id) > 0;
      if (want && !e.reader) {
        try {
          const uint32_t id = e.id;
          e.reader = core::create_raw_subscription(
              ctx_, key.second, key.first, e.role, [this, id](const uint8_t* d, std::size_t n, const core::MessageInfo& i) {
                // With use_sim_time, frames carry the data's time (receipt on /clock, as foxglove_bridge
                // stamps with its ROS clock), so they line up with the `time` the clients follow.
                const int64_t t = ctx_.use_sim_time()        ? ctx_.ros_now_ns()
                                  : i.source_timestamp_ns > 0 ? i.source_timestamp_ns
                                                              : i.reception_timestamp_ns;
                server_->publish(id, uint64_t(t), d, n);
              });
          ctx_.log().debug("reading {} [{}]", key.first, e.role);
        } catch (const std::exception& ex) {
          ctx_.log().error("cannot subscribe {}: {}", key.first, ex.what());
          server_->broadcast_status(2, "cannot subscribe " + key.first + ": " + ex.what());
        }
      } else if (!want && e.reader) {
        e.reader.reset();
        ctx_.log().debug("stopped reading {}", key.first);
      }
    }
  }

  std::vector<std::regex> whitelist_;
  std::set<std::string> large_types_, unsupported_;
  core::ReaderRoles roles_;
  std::unique_ptr<Server> server_;
  std::unique_ptr<core::Subscription<msg::Clock>> clock_sub_;
  std::map<Key, Entry> channels_;
  uint64_t graph_version_ = ~uint64_t(0);
};

}  // namespace

void register_bridge_components() {
  core::register_component<FoxgloveBridge>("foxglove_bridge",
                                           "serves DDS topics to Foxglove over its WebSocket protocol (cdr)");
}

}  // namespace flexstereo::bridge
