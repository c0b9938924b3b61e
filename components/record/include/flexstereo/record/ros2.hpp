#pragma once
// rosbag2 conventions on top of the MCAP writer: ros2msg schemas, cdr channels, offered_qos_profiles.
#include <cstdint>
#include <string>

#include "flexstereo/record/mcap.hpp"

namespace flexstereo::record {

/// The QoS the topic's publisher offers, as rosbag2 stores it in channel metadata.
struct OfferedQos {
  bool reliable = true;
  bool transient_local = false;
  uint32_t depth = 10;
};

/// rosbag2's offered_qos_profiles YAML (one profile, rmw enum integers as Humble..Jazzy rosbag2 read them:
/// history 1 keep_last, reliability 1 reliable / 2 best_effort, durability 1 transient_local / 2 volatile;
/// infinite durations as sec 2147483647, nsec 4294967295).
std::string offered_qos_yaml(const OfferedQos& qos);

/// Adds schema `ros_type` ("sensor_msgs/msg/Imu", encoding ros2msg, text from ros2msg_schema(); reused if
/// already added) and channel `ros_topic` ("/flexstereo/imu", encoding cdr) with metadata
/// offered_qos_profiles, ros_topic and dds_topic ("rt" + ros_topic). Throws for an unknown type.
class Ros2Writer {
 public:
  explicit Ros2Writer(const std::string& path, WriterOptions options = {});
  uint16_t add_topic(const std::string& ros_topic, const std::string& ros_type, const OfferedQos& qos = {});
  /// `cdr` is the serialized sample as on the wire, incl. the 4-byte encapsulation header.
  void write(uint16_t channel_id, uint64_t log_time_ns, const uint8_t* cdr, std::size_t size,
             uint64_t publish_time_ns = 0);
  void flush_chunk() { writer_.flush_chunk(); }
  void close() { writer_.close(); }
  Writer& writer() { return writer_; }

 private:
  Writer writer_;
  std::map<std::string, uint16_t> schema_ids_;
  std::map<uint16_t, uint32_t> sequences_;
};

}  // namespace flexstereo::record
