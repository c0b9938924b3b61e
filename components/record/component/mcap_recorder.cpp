// mcap_recorder: records a set of topics to one MCAP file (profile ros2, cdr + ros2msg, chunked).
// Raw CDR: each typed sample is serialized back with its PubSubType (the same code that produced the wire
// bytes, so the payload, encapsulation header included, equals what travelled on DDS). This keeps the
// recorder on the runtime's typed Subscription (executor, QoS roles, graph info) at one extra copy.
//   parameters: out (path), topics: {ros_topic: ros_type}, default_role (state), roles: {ros_topic: role},
//               compression (zstd|lz4|none), chunk_size_bytes (1 MiB), flush_period_s (1.0), fsync_chunks
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <filesystem>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/record/ros2.hpp"

namespace flexstereo::record {
namespace {

using RawCallback = std::function<void(const uint8_t*, std::size_t, const core::MessageInfo&)>;
using RawSubscribe = std::unique_ptr<core::SubscriptionBase> (*)(core::Context&, const std::string&,
                                                                 const std::string&, RawCallback);

template <class MsgT>
std::unique_ptr<core::SubscriptionBase> subscribe_raw(core::Context& ctx, const std::string& topic,
                                                      const std::string& role, RawCallback cb) {
  auto ts = std::make_shared<typename core::TypeSupportOf<MsgT>::type>();
  return ctx.create_subscription<MsgT>(topic, role, [ts, cb, topic](const MsgT& m, const core::MessageInfo& info) {
    auto* data = const_cast<MsgT*>(&m);  // Fast DDS 2.x serialize() takes void*; it does not modify
    eprosima::fastrtps::rtps::SerializedPayload_t payload(ts->getSerializedSizeProvider(data)());
    if (!ts->serialize(data, &payload)) throw std::runtime_error("mcap_recorder: cannot serialize a sample of " + topic);
    cb(payload.data, payload.length, info);
  });
}

const std::map<std::string, RawSubscribe>& subscribers() {
  static const std::map<std::string, RawSubscribe> m = {
      {"builtin_interfaces/msg/Time", &subscribe_raw<msg::Time>},
      {"diagnostic_msgs/msg/DiagnosticArray", &subscribe_raw<msg::DiagnosticArray>},
      {"flexstereo_msgs/msg/BaselineEstimate", &subscribe_raw<msg::BaselineEstimate>},
      {"flexstereo_msgs/msg/BaselinePrior", &subscribe_raw<msg::BaselinePrior>},
      {"flexstereo_msgs/msg/DepthSummary", &subscribe_raw<msg::DepthSummary>},
      {"flexstereo_msgs/msg/StereoImagePair", &subscribe_raw<msg::StereoImagePair>},
      {"flexstereo_msgs/msg/VisualRelativePose", &subscribe_raw<msg::VisualRelativePose>},
      {"geometry_msgs/msg/PoseWithCovarianceStamped", &subscribe_raw<msg::PoseWithCovarianceStamped>},
      {"geometry_msgs/msg/TransformStamped", &subscribe_raw<msg::TransformStamped>},
      {"rmw_dds_common/msg/ParticipantEntitiesInfo", &subscribe_raw<msg::ParticipantEntitiesInfo>},
      {"sensor_msgs/msg/CameraInfo", &subscribe_raw<msg::CameraInfo>},
      {"sensor_msgs/msg/CompressedImage", &subscribe_raw<msg::CompressedImage>},
      {"sensor_msgs/msg/Image", &subscribe_raw<msg::Image>},
      {"sensor_msgs/msg/Imu", &subscribe_raw<msg::Imu>},
      {"sensor_msgs/msg/PointCloud2", &subscribe_raw<msg::PointCloud2>},
      {"stereo_msgs/msg/DisparityImage", &subscribe_raw<msg::DisparityImage>},
      {"tf2_msgs/msg/TFMessage", &subscribe_raw<msg::TFMessage>},
  };
  return m;
}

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
    for (const auto& kv : topics.yaml()) {
      const std::string name = kv.first.as<std::string>();
      const std::string type = topics.require<std::string>(name);
      const auto sub = subscribers().find(type);
      if (sub == subscribers().end()) throw topics.error(name, "type '" + type + "' has no type support here");
      const std::string topic = ctx.topic(name);
      const std::string role = ctx.participant().qos().role_for(
          topic, p.has("roles") && roles.has(name) ? roles.require<std::string>(name) : default_role);
      const uint16_t channel = writer_.add_topic(topic, type, offered_qos(role));
      subs_.push_back(sub->second(ctx, name, role, [this, channel](const uint8_t* d, std::size_t n,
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
  core::register_component<McapRecorder>("mcap_recorder", "records topics to an MCAP file (ros2 profile, cdr)");
}

}  // namespace flexstereo::record
