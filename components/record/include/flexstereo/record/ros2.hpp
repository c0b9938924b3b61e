#pragma once
// rosbag2 conventions on top of the MCAP writer: ros2msg schemas, cdr channels, offered_qos_profiles, and
// the "rosbag2" Metadata record with the bag's metadata.yaml content.
#include <cstdint>
#include <string>
#include <vector>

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
/// The same profile as rosbag2 metadata version 9 writes it (policy names: keep_last, reliable /
/// best_effort, transient_local / volatile, automatic), used inside the serialized metadata.
std::string offered_qos_yaml_names(const OfferedQos& qos);

/// One recorded topic as rosbag2's metadata describes it.
struct Rosbag2Topic {
  uint16_t channel_id = 0;
  std::string name, type;
  OfferedQos qos;
};
/// rosbag2's metadata.yaml content (`rosbag2_bagfile_information`, version 9, storage_identifier mcap) for
/// the single file `file_name`: duration and starting time from the statistics, message counts per topic
/// (topic_metadata name / type / serialization_format cdr / offered_qos_profiles / type_description_hash),
/// relative_file_paths and files, no compression (chunk compression is MCAP's own), ros_distro.
std::string rosbag2_metadata_yaml(const std::string& file_name, const std::vector<Rosbag2Topic>& topics,
                                  const Statistics& stats, const std::string& ros_distro);
/// The ROS 2 distribution whose conventions recordings follow (Metadata ROS_DISTRO and ros_distro).
inline constexpr const char* kRosDistro = "jazzy";

/// Adds schema `ros_type` ("sensor_msgs/msg/Imu", encoding ros2msg, text from ros2msg_schema(); reused if
/// already added) and channel `ros_topic` ("/flexstereo/imu", encoding cdr) with metadata
/// offered_qos_profiles, ros_topic and dds_topic ("rt" + ros_topic). Throws for an unknown type.
/// close() writes the Metadata record "rosbag2" (keys serialized_metadata: rosbag2_metadata_yaml(), and
/// ROS_DISTRO), as rosbag2's MCAP storage does, so `ros2 bag info` and `mcap info` show the bag's metadata.
class Ros2Writer {
 public:
  explicit Ros2Writer(const std::string& path, WriterOptions options = {});
  ~Ros2Writer();  ///< closes (errors swallowed; call close() to see them)
  Ros2Writer(const Ros2Writer&) = delete;
  Ros2Writer& operator=(const Ros2Writer&) = delete;
  uint16_t add_topic(const std::string& ros_topic, const std::string& ros_type, const OfferedQos& qos = {});
  /// `cdr` is the serialized sample as on the wire, incl. the 4-byte encapsulation header.
  void write(uint16_t channel_id, uint64_t log_time_ns, const uint8_t* cdr, std::size_t size,
             uint64_t publish_time_ns = 0);
  void flush_chunk() { writer_.flush_chunk(); }
  /// Writes the rosbag2 metadata, then closes the file (idempotent).
  void close();
  Writer& writer() { return writer_; }

 private:
  Writer writer_;
  std::vector<Rosbag2Topic> topics_;
  bool closed_ = false;
  std::map<std::string, uint16_t> schema_ids_;
  std::map<uint16_t, uint32_t> sequences_;
};

}  // namespace flexstereo::record
