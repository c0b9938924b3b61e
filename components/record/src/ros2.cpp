#include "flexstereo/record/ros2.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>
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

std::string offered_qos_yaml_names(const OfferedQos& q) {
  const std::string inf = "\n    sec: 2147483647\n    nsec: 4294967295";
  return "- history: keep_last\n  depth: " + std::to_string(q.depth) + "\n  reliability: " +
         (q.reliable ? "reliable" : "best_effort") + "\n  durability: " +
         (q.transient_local ? "transient_local" : "volatile") + "\n  deadline:" + inf + "\n  lifespan:" + inf +
         "\n  liveliness: automatic\n  liveliness_lease_duration:" + inf +
         "\n  avoid_ros_namespace_conventions: false";
}

std::string rosbag2_metadata_yaml(const std::string& file_name, const std::vector<Rosbag2Topic>& topics,
                                  const Statistics& stats, const std::string& ros_distro) {
  const uint64_t start = stats.message_count ? stats.message_start_time : 0;
  const uint64_t duration = stats.message_count ? stats.message_end_time - stats.message_start_time : 0;
  auto time_fields = [&](YAML::Emitter& e) {
    e << YAML::Key << "starting_time" << YAML::Value << YAML::BeginMap << YAML::Key << "nanoseconds_since_epoch"
      << YAML::Value << start << YAML::EndMap;
    e << YAML::Key << "duration" << YAML::Value << YAML::BeginMap << YAML::Key << "nanoseconds" << YAML::Value
      << duration << YAML::EndMap;
  };
  YAML::Emitter e;
  e << YAML::BeginMap << YAML::Key << "rosbag2_bagfile_information" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "version" << YAML::Value << 9;
  e << YAML::Key << "storage_identifier" << YAML::Value << "mcap";
  time_fields(e);
  e << YAML::Key << "message_count" << YAML::Value << stats.message_count;
  e << YAML::Key << "topics_with_message_count" << YAML::Value << YAML::BeginSeq;
  for (const auto& t : topics) {
    const auto n = stats.channel_message_counts.find(t.channel_id);
    e << YAML::BeginMap << YAML::Key << "topic_metadata" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "name" << YAML::Value << t.name;
    e << YAML::Key << "type" << YAML::Value << t.type;
    e << YAML::Key << "serialization_format" << YAML::Value << "cdr";
    e << YAML::Key << "offered_qos_profiles" << YAML::Value << YAML::DoubleQuoted << offered_qos_yaml_names(t.qos);
    e << YAML::Key << "type_description_hash" << YAML::Value << YAML::DoubleQuoted << "";
    e << YAML::EndMap;
    e << YAML::Key << "message_count" << YAML::Value << (n == stats.channel_message_counts.end() ? 0 : n->second);
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::Key << "compression_format" << YAML::Value << YAML::DoubleQuoted << "";
  e << YAML::Key << "compression_mode" << YAML::Value << YAML::DoubleQuoted << "";
  e << YAML::Key << "relative_file_paths" << YAML::Value << YAML::BeginSeq << file_name << YAML::EndSeq;
  e << YAML::Key << "files" << YAML::Value << YAML::BeginSeq << YAML::BeginMap;
  e << YAML::Key << "path" << YAML::Value << file_name;
  time_fields(e);
  e << YAML::Key << "message_count" << YAML::Value << stats.message_count << YAML::EndMap << YAML::EndSeq;
  e << YAML::Key << "custom_data" << YAML::Value << YAML::Null;
  e << YAML::Key << "ros_distro" << YAML::Value << ros_distro;
  e << YAML::EndMap << YAML::EndMap;
  if (!e.good()) throw std::logic_error("rosbag2 metadata: " + e.GetLastError());
  return std::string(e.c_str()) + "\n";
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
  const uint16_t id = writer_.add_channel(it->second, ros_topic, "cdr",
                                          {{"offered_qos_profiles", offered_qos_yaml(qos)},
                                           {"ros_topic", ros_topic},
                                           {"dds_topic", "rt" + ros_topic}});
  topics_.push_back({id, ros_topic, ros_type, qos});
  return id;
}

Ros2Writer::~Ros2Writer() {
  try { close(); } catch (...) {}
}

void Ros2Writer::close() {
  if (closed_) return;
  closed_ = true;
  // rosbag2 writes its metadata when the bag is closed: the counts and times are final then.
  writer_.flush_chunk();
  const std::string file = std::filesystem::path(writer_.path()).filename().string();
  writer_.add_metadata("rosbag2", {{"serialized_metadata", rosbag2_metadata_yaml(file, topics_, writer_.statistics(), kRosDistro)},
                                   {"ROS_DISTRO", kRosDistro}});
  writer_.close();
}

void Ros2Writer::write(uint16_t channel_id, uint64_t log_time_ns, const uint8_t* cdr, std::size_t size,
                       uint64_t publish_time_ns) {
  if (size < 4) throw std::runtime_error("mcap: " + writer_.path() + ": CDR payload shorter than its header");
  writer_.write(channel_id, log_time_ns, publish_time_ns ? publish_time_ns : log_time_ns, cdr, size,
                sequences_[channel_id]++);
}

}  // namespace flexstereo::record
