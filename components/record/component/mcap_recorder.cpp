// mcap_recorder: records a set of topics to one MCAP file (profile ros2, cdr + ros2msg, chunked).
// Raw CDR via core/raw_topic.hpp: each typed sample is serialized back with its PubSubType (the payload,
// encapsulation header included, equals what travelled on DDS), at one extra copy.
//   parameters: out (path), topics: {ros_topic: ros_type}, default_role (state), roles: {ros_topic: role},
//               compression (zstd|lz4|none), chunk_size_bytes (1 MiB), flush_period_s (1.0), fsync_chunks
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>

#include <filesystem>

#include "flexstereo/core/component.hpp"
#include "flexstereo/record/components.hpp"
#include "flexstereo/core/raw_topic.hpp"
#include "flexstereo/record/ros2.hpp"

namespace flexstereo::record {
namespace {

WriterOptions writer_options(const ConfigNode& p) {
  WriterOptions o;
  o.compression = parse_compression(p.get<std::string>("compression", "zstd"));
  o.chunk_size = static_cast<std::size_t>(p.get_int_in_range("chunk_size_bytes", 1 << 20, 1024, 1 << 30));
  o.fsync_chunks = p.get<bool>("fsync_chunks", false);
  return o;
}

/// The resolved `out` path, its directory created.
std::string prepare_output(const ConfigNode& p) {
  const std::string path = p.resolve_path(p.require<std::string>("out"));
  const auto dir = std::filesystem::path(path).parent_path();
  if (!dir.empty()) std::filesystem::create_directories(dir);
  return path;
}

class McapRecorder : public core::Component {
 public:
  explicit McapRecorder(core::Context& ctx)
      : Component(ctx),
        path_(prepare_output(ctx.params())),
        writer_(path_,
                writer_options(ctx.params())) {
    const ConfigNode& p = ctx.params();
    const std::string default_role = p.get<std::string>("default_role", "state");
    const ConfigNode roles = p.has("roles") ? p.child("roles") : ConfigNode();
    const ConfigNode topics = p.child("topics");
    for (const std::string& name : topics.keys()) {
      const std::string type = topics.require<std::string>(name);
      if (!core::has_raw_type_support(type)) throw topics.error(name, "type '" + type + "' has no type support here");
      const std::string topic = ctx.topic(name);
      const std::string role = ctx.participant().qos().role_for(
          topic, p.has("roles") && roles.has(name) ? roles.require<std::string>(name) : default_role);
      const uint16_t channel = writer_.add_topic(topic, type, offered_qos(role));
      subs_.push_back(core::create_raw_subscription(ctx, type, name, role, [this, channel](const uint8_t* d, std::size_t n,
                                                                   const core::MessageInfo& info) {
        // log_time = reception (as rosbag2), publish_time = the writer's source timestamp.
        writer_.write(channel, uint64_t(info.reception_timestamp_ns), d, n, uint64_t(info.source_timestamp_ns));
        ++count_;
      }));
      ctx.log().info("recording {} [{}] as {}", topic, role, type);
    }
    if (subs_.empty()) throw p.error("topics", "name at least one {ros_topic: ros_type}");
    const double period = p.get_in_range("flush_period_s", 1.0, 0.01, 3600.0);
    ctx.create_timer(std::chrono::nanoseconds(static_cast<int64_t>(period * 1e9)), [this] { writer_.flush_chunk(); });
    ctx.log().info("writing {}", path_);
  }
  ~McapRecorder() override {
    subs_.clear();
    try {
      writer_.close();
      ctx_.log().info("closed {} ({} messages)", path_, count_);
    } catch (const std::exception& e) {
      ctx_.log().error("{}", e.what());
    }
  }

 private:
  OfferedQos offered_qos(const std::string& role) const {
    // What our own publishers of this role offer (the recorder does not read remote endpoint QoS).
    OfferedQos q;
    try {
      const auto w = ctx_.participant().writer_qos(role);
      q.reliable = w.reliability().kind == eprosima::fastdds::dds::RELIABLE_RELIABILITY_QOS;
      q.transient_local = w.durability().kind != eprosima::fastdds::dds::VOLATILE_DURABILITY_QOS;
      q.depth = static_cast<uint32_t>(std::max(1, w.history().depth));
    } catch (const std::exception&) {
    }
    return q;
  }

  std::string path_;
  Ros2Writer writer_;
  uint64_t count_ = 0;
  std::vector<std::unique_ptr<core::SubscriptionBase>> subs_;
};

}  // namespace


void register_record_components() {
  register_player_component();
  core::register_component<McapRecorder>("mcap_recorder", "records topics to an MCAP file (ros2 profile, cdr)");
}

}  // namespace flexstereo::record
