#include "flexstereo/core/participant.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <cstdlib>
#include <stdexcept>
#include <typeinfo>

#include "flexstereo/core/lockstep.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/core/raw_topic.hpp"
#include "flexstereo/core/service.hpp"
#include "flexstereo/core/topic_names.hpp"

namespace flexstereo::core {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

int domain_id_from_env() {
  const char* env = std::getenv("ROS_DOMAIN_ID");
  if (!env || !*env) return 0;
  char* end = nullptr;
  const long v = std::strtol(env, &end, 10);
  if (*end != '\0' || v < 0 || v > 232) {
    throw std::invalid_argument(std::string("ROS_DOMAIN_ID='") + env + "' is not a domain id in [0, 232]");
  }
  return static_cast<int>(v);
}

Participant::Participant(const ParticipantOptions& options, std::shared_ptr<QosLibrary> qos)
    : options_(options), qos_(std::move(qos)) {
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos pqos;
  const std::string profile =
      options_.participant_profile.empty() ? qos_->participant_profile() : options_.participant_profile;
  if (!profile.empty() && !options_.fastdds_defaults) {
    if (!qos_->has_participant_profile(profile)) {
      throw QosError(qos_->file() + ": no <participant profile_name=\"" + profile + "\">");
    }
    if (factory->get_participant_qos_from_profile(profile, pqos) != ReturnCode_t::RETCODE_OK) {
      throw QosError(qos_->file() + ": cannot read participant profile '" + profile + "'");
    }
  }
  pqos.name(options_.name);
  if (options_.participant_id >= 0 && pqos.wire_protocol().participant_id < 0) {
    pqos.wire_protocol().participant_id = options_.participant_id;
  }
  // ROS 2 tools look for the security enclave in USER_DATA (docs/runtime.md).
  const std::string enclave = "enclave=/;";
  pqos.user_data().data_vec(std::vector<eprosima::fastrtps::rtps::octet>(enclave.begin(), enclave.end()));
  // Discovery callbacks only (StatusMask::none): data statuses stay with the readers' own listeners.
  participant_ = factory->create_participant(options_.domain_id, pqos, &topic_graph_, dds::StatusMask::none());
  if (!participant_) {
    throw std::runtime_error("cannot create DDS participant on domain " + std::to_string(options_.domain_id) +
                             " (profile '" + profile + "' of " + qos_->file() + "; see the Fast DDS log)");
  }
  publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) throw std::runtime_error("cannot create DDS publisher/subscriber");
  // rmw's QoS for ros_discovery_info, a protocol constant rather than tuning: reliable, transient local,
  // keep last 1 (docs/runtime.md).
  dds::DataWriterQos gq = dds::DATAWRITER_QOS_DEFAULT;
  gq.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  gq.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  gq.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  gq.history().depth = 1;
  gq.data_sharing().off();
  graph_writer_ = publisher_->create_datawriter(topic<msg::ParticipantEntitiesInfo>("ros_discovery_info"), gq);
  if (!graph_writer_) throw std::runtime_error("cannot create the ros_discovery_info writer");
  {
    std::lock_guard<std::mutex> lock(graph_mutex_);
    publish_graph();
  }
  // Last: a constructor that threw has no destructor to take it out of the registry again.
  lockstep::add_participant(publisher_, subscriber_);
}

namespace {
// rmw_dds_common Gid: the 16-byte GUID (12-byte prefix + 4-byte entity id), zero-padded to 24 bytes on
// Humble; the array type differs by distro (uint8[16] / char[24]), hence the template.
template <class Array>
void fill_gid(Array& data, const eprosima::fastrtps::rtps::GUID_t& guid) {
  data.fill(0);
  for (size_t i = 0; i < 12 && i < data.size(); ++i) data[i] = static_cast<typename Array::value_type>(guid.guidPrefix.value[i]);
  for (size_t i = 0; i < 4 && 12 + i < data.size(); ++i) data[12 + i] = static_cast<typename Array::value_type>(guid.entityId.value[i]);
}
}  // namespace

void Participant::graph_add_node(const std::string& fq_name, const std::string& ns, const std::string& name) {
  std::lock_guard<std::mutex> lock(graph_mutex_);
  graph_[fq_name] = GraphNode{ns, name, {}, {}};
  publish_graph();
}

void Participant::graph_remove_node(const std::string& fq_name) {
  std::lock_guard<std::mutex> lock(graph_mutex_);
  if (graph_.erase(fq_name)) publish_graph();
}

void Participant::graph_add_endpoint(const std::string& fq_name, const eprosima::fastrtps::rtps::GUID_t& guid,
                                     bool writer) {
  std::lock_guard<std::mutex> lock(graph_mutex_);
  const auto it = graph_.find(fq_name);
  if (it == graph_.end()) return;
  (writer ? it->second.writers : it->second.readers).push_back(guid);
  publish_graph();
}

void Participant::publish_graph() {
  if (!graph_writer_) return;
  msg::ParticipantEntitiesInfo info;
  fill_gid(info.gid().data(), participant_->guid());
  for (const auto& [fq, node] : graph_) {
    rmw_dds_common::msg::dds_::NodeEntitiesInfo_ n;
    n.node_namespace(node.ns.c_str());
    n.node_name(node.name.c_str());
    for (const auto& g : node.readers) {
      rmw_dds_common::msg::dds_::Gid_ gid;
      fill_gid(gid.data(), g);
      n.reader_gid_seq().push_back(gid);
    }
    for (const auto& g : node.writers) {
      rmw_dds_common::msg::dds_::Gid_ gid;
      fill_gid(gid.data(), g);
      n.writer_gid_seq().push_back(gid);
    }
    info.node_entities_info_seq().push_back(n);
  }
  graph_writer_->write(&info);
}

Participant::~Participant() {
  if (!participant_) return;
  lockstep::remove_participant(publisher_, subscriber_);
  graph_writer_ = nullptr;  // deleted with the contained entities below
  participant_->set_listener(nullptr);
  participant_->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

dds::Topic* Participant::topic_for(const std::string& dds_name, dds::TypeSupport& ts) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = topics_.find(dds_name);
  if (it != topics_.end()) {
    if (it->second->get_type_name() != ts.get_type_name()) {
      throw std::invalid_argument("topic '" + dds_name + "' already has type " + it->second->get_type_name() +
                                  ", not " + ts.get_type_name());
    }
    return it->second;
  }
  ts.register_type(participant_);  // idempotent for the same type
  // One DDS type name, one C++ representation: a service's raw CDR type (SerializedType) and the
  // generated type of the same name must not meet in one participant (the samples would be misread).
  const dds::TypeSupport registered = participant_->find_type(ts.get_type_name());
  if (registered.empty() || typeid(*registered.get()) != typeid(*ts.get())) {
    throw std::invalid_argument("type '" + ts.get_type_name() + "' is already registered here with another representation");
  }
  dds::Topic* t = participant_->create_topic(dds_name, ts.get_type_name(), dds::TOPIC_QOS_DEFAULT);
  if (!t) throw std::runtime_error("cannot create topic '" + dds_name + "'");
  topics_[dds_name] = t;
  return t;
}

dds::Topic* Participant::serialized_topic(const std::string& dds_name, const std::string& dds_type) {
  dds::TypeSupport ts(new SerializedType(dds_type));
  return topic_for(dds_name, ts);
}

void Participant::note_local_endpoint(const eprosima::fastrtps::rtps::GUID_t& guid, bool writer,
                                      const dds::Topic& topic, bool reliable, bool transient_local) {
  EndpointInfo e;
  e.guid = guid;
  e.writer = writer;
  e.dds_topic = topic.get_name();
  e.ros_topic = to_ros_topic(e.dds_topic);
  e.dds_type = topic.get_type_name();
  e.ros_type = ros_type_from_dds(e.dds_type);
  e.reliable = reliable;
  e.transient_local = transient_local;
  topic_graph_.add_local(e);
}

dds::DataWriterQos Participant::writer_qos(const std::string& role) const {
  qos_->check_role(role, true);
  dds::DataWriterQos q;
  if (publisher_->get_datawriter_qos_from_profile(role, q) != ReturnCode_t::RETCODE_OK) {
    throw QosError(qos_->file() + ": cannot read data_writer profile '" + role + "'");
  }
  return q;
}

dds::DataReaderQos Participant::reader_qos(const std::string& role) const {
  qos_->check_role(role, false);
  dds::DataReaderQos q;
  if (subscriber_->get_datareader_qos_from_profile(role, q) != ReturnCode_t::RETCODE_OK) {
    throw QosError(qos_->file() + ": cannot read data_reader profile '" + role + "'");
  }
  return q;
}

}  // namespace flexstereo::core
