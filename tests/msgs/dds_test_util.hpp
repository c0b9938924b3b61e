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
#include <fastrtps/utils/IPLocator.h>

namespace msgs_test {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

struct ParticipantOptions {
  int domain = 0;
  bool loopback_only = false;       // interop: UDP on 127.0.0.1 only, unicast peers on 127.0.0.1
  uint32_t socket_buffer_bytes = 0; // 0 = OS default; large samples need ~4 MiB (docs/performance.md)
};

/// Owns a participant and every entity it creates (deleted on destruction).
class Participant {
 public:
  explicit Participant(const ParticipantOptions& o) {
    fdds::DomainParticipantQos qos;
    qos.name("flexstereo_msgs_test");
    if (o.loopback_only || o.socket_buffer_bytes) {
      auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
      udp->sendBufferSize = o.socket_buffer_bytes;
      udp->receiveBufferSize = o.socket_buffer_bytes;
      if (o.loopback_only) {
        udp->interfaceWhiteList.push_back("127.0.0.1");
        // Port 0: Fast DDS tries the unicast discovery ports of participant ids 0..maxInitialPeersRange.
        eprosima::fastrtps::rtps::Locator_t peer;
        eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
        qos.wire_protocol().builtin.initialPeersList.push_back(peer);
      }
      qos.transport().use_builtin_transports = !o.loopback_only;
      qos.transport().user_transports.push_back(udp);
      qos.transport().send_socket_buffer_size = o.socket_buffer_bytes;
      qos.transport().listen_socket_buffer_size = o.socket_buffer_bytes;
    }
    p_ = fdds::DomainParticipantFactory::get_instance()->create_participant(o.domain, qos);
    if (!p_) throw std::runtime_error("cannot create a Fast DDS participant on domain " + std::to_string(o.domain));
    pub_ = p_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    sub_ = p_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  }
  ~Participant() {
    p_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(p_);
  }
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  template <class PubSubType>
  fdds::Topic* topic(const std::string& name) {
    fdds::TypeSupport ts(new PubSubType());
    ts.register_type(p_);  // idempotent for the same type
    if (auto* t = dynamic_cast<fdds::Topic*>(p_->lookup_topicdescription(name))) return t;
    auto* t = p_->create_topic(name, ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (!t) throw std::runtime_error("cannot create topic " + name);
    return t;
  }
  static fdds::DataWriterQos writer_qos() {
    fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = 1;
    q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
    q.data_sharing().off();  // plain types would otherwise skip CDR entirely: the test is about CDR
    // A lost fragment is repaired at the next heartbeat: 3 s by default, 50 ms here.
    q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 50000000);
    return q;
  }
  static fdds::DataReaderQos reader_qos() {
    fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = 1;
    q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
    q.data_sharing().off();  // plain types would otherwise skip CDR entirely: the test is about CDR
    return q;
  }
  template <class PubSubType>
  fdds::DataWriter* writer(const std::string& topic_name, fdds::DataWriterListener* l = nullptr) {
    auto* w = pub_->create_datawriter(topic<PubSubType>(topic_name), writer_qos(), l);
    if (!w) throw std::runtime_error("cannot create a writer on " + topic_name);
    return w;
  }
  template <class PubSubType>
  fdds::DataReader* reader(const std::string& topic_name, fdds::DataReaderListener* l = nullptr) {
    auto* r = sub_->create_datareader(topic<PubSubType>(topic_name), reader_qos(), l);
    if (!r) throw std::runtime_error("cannot create a reader on " + topic_name);
    return r;
  }
  void remove(fdds::DataWriter* w) { pub_->delete_datawriter(w); }
  void remove(fdds::DataReader* r) { sub_->delete_datareader(r); }
  fdds::DomainParticipant* get() { return p_; }

 private:
  fdds::DomainParticipant* p_ = nullptr;
  fdds::Publisher* pub_ = nullptr;
  fdds::Subscriber* sub_ = nullptr;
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

inline int matched(fdds::DataWriter* w) {
  fdds::PublicationMatchedStatus s;
  w->get_publication_matched_status(s);
  return s.current_count;
}
inline int matched(fdds::DataReader* r) {
  fdds::SubscriptionMatchedStatus s;
  r->get_subscription_matched_status(s);
  return s.current_count;
}

/// Takes one valid sample of T, waiting up to `timeout`; false on timeout.
template <class T>
bool take_one(fdds::DataReader* r, T& out, std::chrono::milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  for (;;) {
    fdds::SampleInfo info;
    while (r->take_next_sample(&out, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      if (info.valid_data) return true;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
    if (left.count() <= 0) return false;
    r->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, static_cast<uint32_t>(
        std::min<int64_t>(left.count(), 100) * 1000000)));
  }
}

}  // namespace msgs_test
