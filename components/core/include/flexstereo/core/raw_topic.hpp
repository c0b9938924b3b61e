#pragma once
// Topics handled by ROS type name, payloads as serialized CDR (encapsulation header included): what the
// MCAP recorder/player and the Foxglove bridge need. Only types this build has type support for
// (messages.hpp) can be handled; the payload is the exact wire form (the same PubSubType produced it).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "flexstereo/core/component.hpp"

namespace flexstereo::core {

using RawCallback = std::function<void(const uint8_t* cdr, std::size_t size, const MessageInfo& info)>;

/// Publishes CDR payloads of one type: deserialized once (which validates them) and written typed.
class RawPublisher {
 public:
  virtual ~RawPublisher() = default;
  /// Throws std::invalid_argument if `cdr` is not a valid payload of the type; false if DDS refused it.
  virtual bool publish(const uint8_t* cdr, std::size_t size) = 0;
  virtual PublisherBase& base() = 0;
};

/// Subscribes `topic` (resolved like Context::create_subscription) of ROS type `ros_type`
/// (`sensor_msgs/msg/Imu`); the callback gets each sample serialized. Throws std::invalid_argument for a
/// type without type support here.
std::unique_ptr<SubscriptionBase> create_raw_subscription(Context& ctx, const std::string& ros_type,
                                                          const std::string& topic, const std::string& role,
                                                          RawCallback cb);
std::unique_ptr<RawPublisher> create_raw_publisher(Context& ctx, const std::string& ros_type,
                                                   const std::string& topic, const std::string& role);

/// The ROS type names with type support in this build, sorted.
std::vector<std::string> raw_topic_types();
bool has_raw_type_support(const std::string& ros_type);

/// `pkg::msg::dds_::Name_` -> `pkg/msg/Name`; empty if the DDS name is not a ROS 2 type name.
std::string ros_type_from_dds(const std::string& dds_type);

}  // namespace flexstereo::core
