#pragma once
// Typed subscription over a DataReader. The DDS listener thread only flags "data available" and posts a
// task to the owning component's executor; the user callback runs there, serialised with the
// component's other callbacks. Each task takes ONE sample and queues the next task behind whatever else
// is waiting (like rclcpp's executor, one message per ready entity): a backlog on two topics (imu1 and
// imu2 after the executor was held up) is then handled in arrival order, interleaved, not one topic's
// whole burst before the other's. No sample is left behind, no busy wait. With `supersede_after_s` (the
// depth stage's pairs: a map is worth something only fresh) a sample that has waited in the reader
// longer than that while a newer one waits is dropped for it, and counted as superseded.
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "flexstereo/core/executor.hpp"
#include "flexstereo/core/participant.hpp"
#include "flexstereo/core/topic_names.hpp"

namespace flexstereo::core {

/// Metadata delivered with each sample.
struct MessageInfo {
  int64_t source_timestamp_ns = 0;
  int64_t reception_timestamp_ns = 0;
  uint64_t lost_before = 0;  // samples the reader reported lost since the previous callback
  uint64_t superseded = 0;   // supersede_after_s: older samples taken with this one and not handed over
};

struct SubscriptionOptions {
  double supersede_after_s = 0.0;  // > 0: drop a sample that waited longer than this for a newer one
};

class SubscriptionBase : public eprosima::fastdds::dds::DataReaderListener {
 public:
  ~SubscriptionBase() override = default;
  const std::string& ros_topic() const { return ros_topic_; }
  const std::string& role() const { return role_; }
  uint64_t received() const { return received_; }
  uint64_t superseded() const { return superseded_; }  // supersede_after_s: samples never handed over
  uint64_t lost() const { return lost_; }
  uint64_t unread() const { return reader_->get_unread_count(); }  // delivered, not yet taken
  size_t matched() const;
  const eprosima::fastrtps::rtps::GUID_t& guid() const { return reader_->guid(); }

 protected:
  void on_data_available(eprosima::fastdds::dds::DataReader*) override;
  void on_sample_lost(eprosima::fastdds::dds::DataReader*, const eprosima::fastdds::dds::SampleLostStatus& s) override {
    lost_ = s.total_count;
  }
  /// Takes and handles one sample; false when there was none.
  virtual bool take_one() = 0;
  /// Called at the end of the derived constructor: from then on data-available notifications drain.
  void start();
  /// Queues the task for the next sample (unless one is queued): called by take_one() once it has a sample.
  void post_next();

  std::string ros_topic_, role_;
  Executor* executor_ = nullptr;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::atomic<bool> ready_{false}, drain_pending_{false};
  std::atomic<uint64_t> received_{0}, lost_{0}, superseded_{0};
  int64_t supersede_after_ns_ = 0;  // 0: every sample is handed over
  uint64_t lost_reported_ = 0;
  TaskGuard tasks_;  // the posted drains; stopped first in ~Subscription
};

template <class MsgT>
class Subscription : public SubscriptionBase {
 public:
  using Callback = std::function<void(const MsgT&, const MessageInfo&)>;

  Subscription(Participant& participant, Executor& executor, const std::string& ros_topic,
               const std::string& default_role, Callback cb, const SubscriptionOptions& options = {})
      : participant_(participant), callback_(std::move(cb)) {
    supersede_after_ns_ = static_cast<int64_t>(options.supersede_after_s * 1e9);
    ros_topic_ = ros_topic;
    role_ = participant.qos().role_for(ros_topic, default_role);
    executor_ = &executor;
    auto* topic = participant.topic<MsgT>(to_dds_topic(ros_topic));
    eprosima::fastdds::dds::StatusMask mask = eprosima::fastdds::dds::StatusMask::data_available();
    mask << eprosima::fastdds::dds::StatusMask::sample_lost();
    reader_ = participant.dds_subscriber()->create_datareader(topic, participant.reader_qos(role_), this, mask);
    if (!reader_) throw std::runtime_error("cannot create reader for " + ros_topic + " (role " + role_ + ")");
    const auto q = reader_->get_qos();
    participant.note_local_endpoint(reader_->guid(), false, *topic,
                                    q.reliability().kind == eprosima::fastdds::dds::RELIABLE_RELIABILITY_QOS,
                                    q.durability().kind != eprosima::fastdds::dds::VOLATILE_DURABILITY_QOS);
    start();
  }
  ~Subscription() override {
    tasks_.stop();  // no drain runs from here on (a running one is waited for)
    participant_.forget_local_endpoint(reader_->guid());
    reader_->set_listener(nullptr);
    participant_.dds_subscriber()->delete_datareader(reader_);
  }
  Subscription(const Subscription&) = delete;
  Subscription& operator=(const Subscription&) = delete;

 private:
  bool take_one() override {
    eprosima::fastdds::dds::SampleInfo info;
    while (reader_->take_next_sample(&msg_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;  // disposal notices carry nothing to handle
      post_next();
      ++received_;
      uint64_t superseded = 0;
      if (supersede_after_ns_ > 0) {
        // While the sample in hand has waited too long, a newer one replaces it (taken into the same
        // buffers: a large message is not copied per superseded sample; a failed take writes nothing).
        const int64_t now_ns = eprosima::fastrtps::Time_t(std::chrono::duration<double>(
                                   std::chrono::system_clock::now().time_since_epoch()).count()).to_ns();
        eprosima::fastdds::dds::SampleInfo next;
        while (now_ns - info.reception_timestamp.to_ns() > supersede_after_ns_ &&
               reader_->take_next_sample(&msg_, &next) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
          if (!next.valid_data) continue;
          ++received_;
          ++superseded;
          info = next;
        }
        superseded_ += superseded;
      }
      MessageInfo mi;
      mi.superseded = superseded;
      mi.source_timestamp_ns = info.source_timestamp.to_ns();
      mi.reception_timestamp_ns = info.reception_timestamp.to_ns();
      const uint64_t lost = lost_;
      mi.lost_before = lost - lost_reported_;
      lost_reported_ = lost;
      callback_(msg_, mi);
      return true;
    }
    return false;
  }

  Participant& participant_;
  Callback callback_;
  MsgT msg_;  // reused: a large message (an image pair) keeps its buffers between samples
};

}  // namespace flexstereo::core
