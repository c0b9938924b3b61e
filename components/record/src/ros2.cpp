#include "flexstereo/record/ros2.hpp"

#include <stdexcept>

#include "flexstereo_msgs/ros2msg_schemas.hpp"

namespace flexstereo::record {

std::string offered_qos_yaml(const OfferedQos& q) {
  const std::string inf = "\n    sec: 2147483647\n    nsec: 4294967295";
  return "- history: 1\n  depth: " + std::to_string(q.depth) + "\n  reliability: " +
         (q.reliable ? "1" : "2") + "\n  durability: " + (q.transient_local ? "1" : "2") +
         "\n  deadline:" + inf + "\n  lifespan:" + inf + "\n  liveliness: 1\n  liveliness_lease_duration:" + inf +
         "\n  avoid_ros_namespace_conventions: false";
}

Ros2Writer::Ros2Writer(const std::string& path, WriterOptions options) : writer_(path, [&] {
  options.profile = "ros2";
  return options;
}()) {}

uint16_t Ros2Writer::add_topic(const std::string& ros_topic, const std::string& ros_type, const OfferedQos& qos) {
  if (ros_topic.empty() || ros_topic[0] != '/')
    throw std::runtime_error("mcap: " + writer_.path() + ": ROS topic '" + ros_topic + "' must start with '/'");
  auto it = schema_ids_.find(ros_type);
  if (it == schema_ids_.end()) {
    const char* text = flexstereo_msgs::ros2msg_schema(ros_type);
    if (!text) throw std::runtime_error("mcap: " + writer_.path() + ": no ros2msg schema for type '" + ros_type + "'");
    it = schema_ids_.emplace(ros_type, writer_.add_schema(ros_type, "ros2msg", text)).first;
  }
  return writer_.add_channel(it->second, ros_topic, "cdr",
                             {{"offered_qos_profiles", offered_qos_yaml(qos)},
                              {"ros_topic", ros_topic},
                              {"dds_topic", "rt" + ros_topic}});
}

void Ros2Writer::write(uint16_t channel_id, uint64_t log_time_ns, const uint8_t* cdr, std::size_t size,
                       uint64_t publish_time_ns) {
  if (size < 4) throw std::runtime_error("mcap: " + writer_.path() + ": CDR payload shorter than its header");
  writer_.write(channel_id, log_time_ns, publish_time_ns ? publish_time_ns : log_time_ns, cdr, size,
                sequences_[channel_id]++);
}

}  // namespace flexstereo::record
