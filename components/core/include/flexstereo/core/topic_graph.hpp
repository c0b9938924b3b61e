#pragma once
// What DDS discovery tells about the other endpoints on the domain (remote writers and readers, any
// vendor), kept current from the participant's discovery callbacks: the Foxglove bridge advertises from
// it, the monitor lists topics from it. Local endpoints of this process are included too (registered by
// the typed Publisher/Subscription), so a bridge sharing a process with the pipeline sees its topics.
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/rtps/common/Guid.h>

#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace flexstereo::core {

struct EndpointInfo {
  eprosima::fastrtps::rtps::GUID_t guid;
  bool writer = true;
  bool local = false;        // created by this process
  std::string dds_topic;     // rt/flexstereo/estimate
  std::string ros_topic;     // /flexstereo/estimate (empty for non-ROS topics)
  std::string dds_type;      // flexstereo_msgs::msg::dds_::BaselineEstimate_
  std::string ros_type;      // flexstereo_msgs/msg/BaselineEstimate (empty if not a ROS type name)
  bool reliable = false;
  bool transient_local = false;
};

class TopicGraph : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  /// Snapshot of every known endpoint.
  std::vector<EndpointInfo> endpoints() const;
  /// Incremented on every change, so pollers can skip unchanged graphs.
  uint64_t version() const;
  /// Remote participants discovered (by name) and currently alive.
  std::vector<std::string> participants() const;
  /// The name of a discovered participant ("" for this process's own and for unknown ones).
  std::string participant_name(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) const;
  /// The SPDP vendor id of a discovered participant (eProsima 0x01 0x0f, Eclipse Cyclone 0x01 0x10);
  /// nullopt for this process's own participant and for unknown ones.
  std::optional<std::array<uint8_t, 2>> vendor_of(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) const;

  void add_local(const EndpointInfo& e);
  void remove(const eprosima::fastrtps::rtps::GUID_t& guid);

  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override;
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;

 private:
  void put(EndpointInfo e);
  mutable std::mutex mutex_;
  std::map<eprosima::fastrtps::rtps::GUID_t, EndpointInfo> endpoints_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, std::string> participants_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, std::array<uint8_t, 2>> vendors_;
  uint64_t version_ = 0;
};

}  // namespace flexstereo::core
