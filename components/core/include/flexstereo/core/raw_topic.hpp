#pragma once
// Topics handled by ROS type name, payloads as serialized CDR (encapsulation header included): what the
// MCAP recorder/player and the Foxglove bridge need. Only types this build has type support for
// (messages.hpp) can be handled; the payload is the exact wire form (the same PubSubType produced it).
#include <cstdint>
#include <functional>
#include <memory>
#include <set>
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

/// Image-sized types: readers of these get the short-history roles.
const std::set<std::string>& default_large_types();

/// Reader roles (profiles of bringup/qos) for topics whose writers are known only from discovery or a
/// recording: a reliable reader never matches a best-effort writer and a transient-local one never a
/// volatile writer (docs/messages.md), so the reader asks for no more than every writer offers.
struct ReaderRoles {
  std::string latched = "latched";            // every writer reliable and transient local
  std::string reliable = "state";             // every writer reliable
  std::string reliable_large = "image_pair";  // ... of a large type (short history)
  std::string best_effort = "sensor";         // some writer best effort
  std::string best_effort_large = "image";
  const std::string& for_offered(bool offers_reliable, bool offers_transient_local, bool large) const {
    if (offers_reliable && offers_transient_local) return latched;
    if (offers_reliable) return large ? reliable_large : reliable;
    return large ? best_effort_large : best_effort;
  }
};

/// `pkg::msg::dds_::Name_` -> `pkg/msg/Name`; empty if the DDS name is not a ROS 2 type name.
std::string ros_type_from_dds(const std::string& dds_type);

}  // namespace flexstereo::core
