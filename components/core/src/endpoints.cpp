#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>

#include "flexstereo/core/publisher.hpp"
#include "flexstereo/core/subscription.hpp"

namespace flexstereo::core {

size_t PublisherBase::matched() const {
  eprosima::fastdds::dds::PublicationMatchedStatus s;
  writer_->get_publication_matched_status(s);
  return static_cast<size_t>(s.current_count);
}

bool PublisherBase::wait_for_matched(size_t n, std::chrono::milliseconds timeout) const {
  // Matching is rare and slow (discovery); a coarse sleep keeps this simple and off the hot path.
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (matched() < n) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

bool PublisherBase::wait_for_acknowledgments(std::chrono::milliseconds timeout) const {
  const eprosima::fastrtps::Duration_t d(static_cast<int32_t>(timeout.count() / 1000),
                                         static_cast<uint32_t>((timeout.count() % 1000) * 1000000));
  return writer_->wait_for_acknowledgments(d) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
}

size_t SubscriptionBase::matched() const {
  eprosima::fastdds::dds::SubscriptionMatchedStatus s;
  reader_->get_subscription_matched_status(s);
  return static_cast<size_t>(s.current_count);
}

void SubscriptionBase::start() {
  ready_ = true;
  on_data_available(reader_);  // samples that arrived during create_datareader (transient local)
}

void SubscriptionBase::on_data_available(eprosima::fastdds::dds::DataReader*) {
  // Fast DDS may call this from inside create_datareader (a latched sample delivered intra-process),
  // before reader_ is assigned: start() drains those once the subscription is complete.
  if (!ready_) return;
  post_next();
}

void SubscriptionBase::post_next() {
  // One queued task at a time. The task clears the flag before it takes: a sample arriving after its
  // take queues a new task, one arriving before it is taken by it.
  if (drain_pending_.exchange(true)) return;
  executor_->post(tasks_.wrap([this] {
    drain_pending_ = false;
    take_one();
  }));
}

}  // namespace flexstereo::core
