#pragma once
// Raw Fast DDS plumbing shared by the msgs and interop tests: one participant, typed reliable
// transient-local endpoints (a late-matching peer still gets the sample), bounded waits with messages.
#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>

namespace msgs_test {

namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

struct ParticipantOptions {
  int domain = 0;
  bool udp_only = false;            // interop: Cyclone never shares memory with us
  uint32_t socket_buffer_bytes = 0; // 0 = OS default; large samples need ~4 MiB (design notes §7)
};

/// Owns a participant and every entity it creates (deleted on destruction).
class Participant {
 public:
  explicit Participant(const ParticipantOptions& o) {
    dds::DomainParticipantQos qos;
    qos.name("flexstereo_msgs_test");
    if (o.udp_only || o.socket_buffer_bytes) {
      auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
      udp->sendBufferSize = o.socket_buffer_bytes;
      udp->receiveBufferSize = o.socket_buffer_bytes;
      qos.transport().use_builtin_transports = !o.udp_only;
      qos.transport().user_transports.push_back(udp);
      qos.transport().send_socket_buffer_size = o.socket_buffer_bytes;
      qos.transport().listen_socket_buffer_size = o.socket_buffer_bytes;
    }
    p_ = dds::DomainParticipantFactory::get_instance()->create_participant(o.domain, qos);
    if (!p_) throw std::runtime_error("cannot create a Fast DDS participant on domain " + std::to_string(o.domain));
    pub_ = p_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    sub_ = p_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  }
  ~Participant() {
    p_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(p_);
  }
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  template <class PubSubType>
  dds::Topic* topic(const std::string& name) {
    dds::TypeSupport ts(new PubSubType());
    ts.register_type(p_);  // idempotent for the same type
    if (auto* t = dynamic_cast<dds::Topic*>(p_->lookup_topicdescription(name))) return t;
    auto* t = p_->create_topic(name, ts.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    if (!t) throw std::runtime_error("cannot create topic " + name);
    return t;
  }
  static dds::DataWriterQos writer_qos() {
    dds::DataWriterQos q = dds::DATAWRITER_QOS_DEFAULT;
    q.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
    q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = 1;
    q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
    return q;
  }
  static dds::DataReaderQos reader_qos() {
    dds::DataReaderQos q = dds::DATAREADER_QOS_DEFAULT;
    q.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
    q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = 1;
    q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
    return q;
  }
  template <class PubSubType>
  dds::DataWriter* writer(const std::string& topic_name, dds::DataWriterListener* l = nullptr) {
    auto* w = pub_->create_datawriter(topic<PubSubType>(topic_name), writer_qos(), l);
    if (!w) throw std::runtime_error("cannot create a writer on " + topic_name);
    return w;
  }
  template <class PubSubType>
  dds::DataReader* reader(const std::string& topic_name, dds::DataReaderListener* l = nullptr) {
    auto* r = sub_->create_datareader(topic<PubSubType>(topic_name), reader_qos(), l);
    if (!r) throw std::runtime_error("cannot create a reader on " + topic_name);
    return r;
  }
  void remove(dds::DataWriter* w) { pub_->delete_datawriter(w); }
  void remove(dds::DataReader* r) { sub_->delete_datareader(r); }
  dds::DomainParticipant* get() { return p_; }

 private:
  dds::DomainParticipant* p_ = nullptr;
  dds::Publisher* pub_ = nullptr;
  dds::Subscriber* sub_ = nullptr;
};

/// Polls `pred` every 2 ms until true or `timeout` (tests only; runtime code uses wait-sets).
template <class Pred>
bool wait_until(Pred pred, std::chrono::milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  while (!pred()) {
    if (Clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

inline int matched(dds::DataWriter* w) {
  dds::PublicationMatchedStatus s;
  w->get_publication_matched_status(s);
  return s.current_count;
}
inline int matched(dds::DataReader* r) {
  dds::SubscriptionMatchedStatus s;
  r->get_subscription_matched_status(s);
  return s.current_count;
}

/// Takes one valid sample of T, waiting up to `timeout`; false on timeout.
template <class T>
bool take_one(dds::DataReader* r, T& out, std::chrono::milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  for (;;) {
    dds::SampleInfo info;
    while (r->take_next_sample(&out, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      if (info.valid_data) return true;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
    if (left.count() <= 0) return false;
    r->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, static_cast<uint32_t>(
        std::min<int64_t>(left.count(), 100) * 1000000)));
  }
}

}  // namespace msgs_test
