#pragma once
// One DDS DomainParticipant per process, shared by every component in it (as rclcpp shares one per
// context): components in one process then get Fast DDS intra-process delivery, components in
// different processes SHM or UDP, with no change to the component code.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/rtps/common/Guid.h>

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "flexstereo/core/qos.hpp"
#include "flexstereo/core/topic_graph.hpp"

namespace flexstereo::core {

/// Maps a generated message type to its fastddsgen PubSubType; specialised in messages.hpp.
template <class MsgT>
struct TypeSupportOf;

struct ParticipantOptions {
  int domain_id = 0;                // ROS_DOMAIN_ID when set
  std::string name = "flexstereo";  // participant name (the process name in a launch)
  std::string participant_profile;  // empty: the QoS file's default participant profile
  bool fastdds_defaults = false;    // ignore the profiles: Fast DDS's built-in participant QoS (benchmarks)
  // >= 0: the RTPS participant id (it numbers the participant's unicast ports), unless the profile fixes
  // one; -1: Fast DDS's choice. The launcher gives every process incarnation its own (launch.cpp).
  int participant_id = -1;
};

class Participant {
 public:
  Participant(const ParticipantOptions& options, std::shared_ptr<QosLibrary> qos);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// The topic for `dds_name` with type `MsgT`, created once; throws if the name is taken by another type.
  template <class MsgT>
  eprosima::fastdds::dds::Topic* topic(const std::string& dds_name) {
    eprosima::fastdds::dds::TypeSupport ts(new typename TypeSupportOf<MsgT>::type());
    return topic_for(dds_name, ts);
  }

  /// The topic for `dds_name` carrying raw CDR (SerializedType) registered under `dds_type`: what
  /// services use (core/service.hpp). Throws if the name is taken by another type.
  eprosima::fastdds::dds::Topic* serialized_topic(const std::string& dds_name, const std::string& dds_type);

  eprosima::fastdds::dds::DataWriterQos writer_qos(const std::string& role) const;
  eprosima::fastdds::dds::DataReaderQos reader_qos(const std::string& role) const;

  /// The ROS 2 graph (`ros_discovery_info`, what `ros2 node list` / `ros2 topic info -v` read): every
  /// node of this process with the GIDs of its readers and writers. Republished on every change.
  void graph_add_node(const std::string& fq_name, const std::string& ns, const std::string& name);
  void graph_remove_node(const std::string& fq_name);
  void graph_add_endpoint(const std::string& fq_name, const eprosima::fastrtps::rtps::GUID_t& guid, bool writer);

  /// Endpoints on the domain as discovery reports them, plus this process's own.
  const TopicGraph& topic_graph() const { return topic_graph_; }
  /// The participant name (the process name in a launch).
  const std::string& name() const { return options_.name; }
  /// Called by the typed endpoints so the topic graph includes local endpoints.
  void note_local_endpoint(const eprosima::fastrtps::rtps::GUID_t& guid, bool writer,
                           const eprosima::fastdds::dds::Topic& topic, bool reliable, bool transient_local);
  void forget_local_endpoint(const eprosima::fastrtps::rtps::GUID_t& guid) { topic_graph_.remove(guid); }

  eprosima::fastdds::dds::DomainParticipant* dds() { return participant_; }
  eprosima::fastdds::dds::Publisher* dds_publisher() { return publisher_; }
  eprosima::fastdds::dds::Subscriber* dds_subscriber() { return subscriber_; }
  const QosLibrary& qos() const { return *qos_; }
  const ParticipantOptions& options() const { return options_; }

 private:
  eprosima::fastdds::dds::Topic* topic_for(const std::string& dds_name, eprosima::fastdds::dds::TypeSupport& ts);

  ParticipantOptions options_;
  std::shared_ptr<QosLibrary> qos_;
  TopicGraph topic_graph_;  // the participant's listener: outlives it
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;

  struct GraphNode {
    std::string ns, name;
    std::vector<eprosima::fastrtps::rtps::GUID_t> readers, writers;
  };
  void publish_graph();  // with graph_mutex_ held
  std::mutex graph_mutex_;
  std::map<std::string, GraphNode> graph_;
  eprosima::fastdds::dds::DataWriter* graph_writer_ = nullptr;
};

/// ROS_DOMAIN_ID from the environment (0 when unset); throws on garbage.
int domain_id_from_env();

}  // namespace flexstereo::core
