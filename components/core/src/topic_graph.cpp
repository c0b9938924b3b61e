#include "flexstereo/core/topic_graph.hpp"

#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>

#include "flexstereo/core/raw_topic.hpp"
#include "flexstereo/core/topic_names.hpp"

namespace flexstereo::core {

namespace rtps = eprosima::fastrtps::rtps;

namespace {
template <class Proxy>
EndpointInfo from_proxy(const Proxy& p, bool writer) {
  EndpointInfo e;
  e.guid = p.guid();
  e.writer = writer;
  e.dds_topic = p.topicName().to_string();
  e.ros_topic = to_ros_topic(e.dds_topic);
  e.dds_type = p.typeName().to_string();
  e.ros_type = ros_type_from_dds(e.dds_type);
  e.reliable = p.m_qos.m_reliability.kind == eprosima::fastrtps::RELIABLE_RELIABILITY_QOS;
  e.transient_local = p.m_qos.m_durability.kind != eprosima::fastrtps::VOLATILE_DURABILITY_QOS;
  return e;
}
}  // namespace

std::vector<EndpointInfo> TopicGraph::endpoints() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<EndpointInfo> out;
  out.reserve(endpoints_.size());
  for (const auto& kv : endpoints_) out.push_back(kv.second);
  return out;
}

uint64_t TopicGraph::version() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return version_;
}

std::vector<std::string> TopicGraph::participants() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> out;
  for (const auto& kv : participants_) out.push_back(kv.second);
  return out;
}

std::string TopicGraph::participant_name(const rtps::GuidPrefix_t& prefix) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = participants_.find(prefix);
  return it == participants_.end() ? std::string() : it->second;
}

std::optional<std::array<uint8_t, 2>> TopicGraph::vendor_of(const rtps::GuidPrefix_t& prefix) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = vendors_.find(prefix);
  if (it == vendors_.end()) return std::nullopt;
  return it->second;
}

void TopicGraph::put(EndpointInfo e) {
  std::lock_guard<std::mutex> lock(mutex_);
  endpoints_[e.guid] = std::move(e);
  ++version_;
}

void TopicGraph::add_local(const EndpointInfo& e) {
  EndpointInfo l = e;
  l.local = true;
  put(std::move(l));
}

void TopicGraph::remove(const rtps::GUID_t& guid) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (endpoints_.erase(guid)) ++version_;
}

void TopicGraph::on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) {
  using S = rtps::WriterDiscoveryInfo::DISCOVERY_STATUS;
  if (info.status == S::DISCOVERED_WRITER || info.status == S::CHANGED_QOS_WRITER) {
    put(from_proxy(info.info, true));
  } else {
    remove(info.info.guid());
  }
}

void TopicGraph::on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                         rtps::ReaderDiscoveryInfo&& info) {
  using S = rtps::ReaderDiscoveryInfo::DISCOVERY_STATUS;
  if (info.status == S::DISCOVERED_READER || info.status == S::CHANGED_QOS_READER) {
    put(from_proxy(info.info, false));
  } else {
    remove(info.info.guid());
  }
}

void TopicGraph::on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                          rtps::ParticipantDiscoveryInfo&& info) {
  using S = rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
  const rtps::GuidPrefix_t prefix = info.info.m_guid.guidPrefix;
  std::lock_guard<std::mutex> lock(mutex_);
  if (info.status == S::DISCOVERED_PARTICIPANT || info.status == S::CHANGED_QOS_PARTICIPANT) {
    participants_[prefix] = info.info.m_participantName.to_string();
    vendors_[prefix] = {info.info.m_VendorId[0], info.info.m_VendorId[1]};
  } else {
    participants_.erase(prefix);
    vendors_.erase(prefix);
    // Endpoints of a participant that left (or was dropped on lease expiry) go with it.
    for (auto it = endpoints_.begin(); it != endpoints_.end();) {
      it = it->first.guidPrefix == prefix ? endpoints_.erase(it) : std::next(it);
    }
  }
  ++version_;
}

}  // namespace flexstereo::core
