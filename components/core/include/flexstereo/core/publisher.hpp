#pragma once
// Typed publisher over a DataWriter, owned RAII-style (the writer is deleted with the publisher).
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include "flexstereo/core/participant.hpp"
#include "flexstereo/core/topic_names.hpp"

namespace flexstereo::core {

class PublisherBase {
 public:
  virtual ~PublisherBase() = default;
  const std::string& ros_topic() const { return ros_topic_; }
  const std::string& role() const { return role_; }
  uint64_t published() const { return published_; }
  uint64_t failed() const { return failed_; }
  const eprosima::fastrtps::rtps::GUID_t& guid() const { return writer_->guid(); }
  /// Number of matched readers right now.
  size_t matched() const;
  /// Waits (without spinning) until at least `n` readers matched; false on timeout.
  bool wait_for_matched(size_t n, std::chrono::milliseconds timeout) const;
  /// Blocks until every matched reliable reader acknowledged all samples written; false on timeout.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) const;

 protected:
  std::string ros_topic_, role_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::atomic<uint64_t> published_{0}, failed_{0};
};

template <class MsgT>
class Publisher : public PublisherBase {
 public:
  Publisher(Participant& participant, const std::string& ros_topic, const std::string& default_role)
      : participant_(participant) {
    ros_topic_ = ros_topic;
    role_ = participant.qos().role_for(ros_topic, default_role);
    auto* topic = participant.topic<MsgT>(to_dds_topic(ros_topic));
    writer_ = participant.dds_publisher()->create_datawriter(topic, participant.writer_qos(role_));
    if (!writer_) throw std::runtime_error("cannot create writer for " + ros_topic + " (role " + role_ + ")");
    const auto q = writer_->get_qos();
    participant.note_local_endpoint(writer_->guid(), true, *topic,
                                    q.reliability().kind == eprosima::fastdds::dds::RELIABLE_RELIABILITY_QOS,
                                    q.durability().kind != eprosima::fastdds::dds::VOLATILE_DURABILITY_QOS);
  }
  ~Publisher() override {
    participant_.forget_local_endpoint(writer_->guid());
    participant_.dds_publisher()->delete_datawriter(writer_);
  }
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  /// Writes one sample; false (and counted) if DDS refused it, e.g. history full on a blocked link.
  bool publish(const MsgT& msg) {
    const bool ok = writer_->write(const_cast<MsgT*>(&msg));
    (ok ? published_ : failed_)++;
    return ok;
  }

 private:
  Participant& participant_;
};

}  // namespace flexstereo::core
