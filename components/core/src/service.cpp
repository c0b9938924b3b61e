#include "flexstereo/core/service.hpp"

#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/common/InstanceHandle.h>

#include <algorithm>
#include <cstring>
#include <sstream>
#include <thread>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/topic_names.hpp"

namespace flexstereo::core {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {
// RTPS vendor ids (the OMG's list): what the GUID prefix of both implementations starts with, too.
constexpr std::array<uint8_t, 2> kVendorEclipseCyclone = {0x01, 0x10};
// Classic CDR encapsulation ids (XCDR1): byte 1 says the byte order. Anything else (XCDR2, PL_CDR) is
// not what either RMW writes for a ROS 2 service.
constexpr uint8_t kCdrBigEndian = 0x00, kCdrLittleEndian = 0x01;
// A first guess of a service sample's size: enough for every request here; the QoS role's
// PREALLOCATED_WITH_REALLOC grows it for bigger ones (a DescribeParameters reply).
constexpr uint32_t kInitialSampleSize = 4096;

bool little_endian_payload(const std::vector<uint8_t>& p, bool& little) {
  if (p.size() < kEncapsulationSize || p[0] != 0x00 || (p[1] != kCdrBigEndian && p[1] != kCdrLittleEndian)) return false;
  little = p[1] == kCdrLittleEndian;
  return true;
}

uint64_t read_u64(const uint8_t* d, bool little) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= uint64_t(d[little ? i : 7 - i]) << (8 * i);
  return v;
}

void write_u64(uint8_t* d, uint64_t v, bool little) {
  for (int i = 0; i < 8; ++i) d[little ? i : 7 - i] = static_cast<uint8_t>(v >> (8 * i));
}

std::string guid_string(const rtps::GUID_t& g) {
  std::ostringstream s;
  s << g;
  return s.str();
}

int64_t to_int64(const rtps::SequenceNumber_t& s) { return (int64_t(s.high) << 32) | int64_t(s.low); }
/// Records a service's two endpoints in the topic graph and in ros_discovery_info (so `ros2 service
/// list` shows the node's service or client); their QoS is the writer's (one role for both).
void note_endpoints(Context& ctx, dds::DataReader* reader, const dds::Topic& reader_topic, dds::DataWriter* writer,
                    const dds::Topic& writer_topic) {
  Participant& p = ctx.participant();
  const bool reliable = writer->get_qos().reliability().kind == dds::RELIABLE_RELIABILITY_QOS;
  p.note_local_endpoint(writer->guid(), true, writer_topic, reliable, false);
  p.note_local_endpoint(reader->guid(), false, reader_topic, reliable, false);
  p.graph_add_endpoint(ctx.fq_name(), writer->guid(), true);
  p.graph_add_endpoint(ctx.fq_name(), reader->guid(), false);
}

/// Detaches, forgets and deletes a service's two endpoints (server: request reader + reply writer;
/// client: reply reader + request writer).
void delete_endpoints(Participant& p, dds::DataReader* reader, dds::DataWriter* writer) {
  reader->set_listener(nullptr);
  writer->set_listener(nullptr);
  p.forget_local_endpoint(reader->guid());
  p.forget_local_endpoint(writer->guid());
  p.dds_subscriber()->delete_datareader(reader);
  p.dds_publisher()->delete_datawriter(writer);
}

}  // namespace

// ---------------------------------------------------------------------------------------------------

SerializedType::SerializedType(const std::string& dds_type_name) {
  setName(dds_type_name.c_str());
  m_typeSize = kInitialSampleSize;
  m_isGetKeyDefined = false;
}

bool SerializedType::serialize(void* data, rtps::SerializedPayload_t* payload) {
  const auto& s = *static_cast<SerializedSample*>(data);
  if (s.data.size() < kEncapsulationSize || payload->max_size < s.data.size()) return false;
  std::memcpy(payload->data, s.data.data(), s.data.size());
  payload->length = static_cast<uint32_t>(s.data.size());
  payload->encapsulation = s.data[1] == kCdrLittleEndian ? CDR_LE : CDR_BE;
  return true;
}

bool SerializedType::deserialize(rtps::SerializedPayload_t* payload, void* data) {
  auto& s = *static_cast<SerializedSample*>(data);
  s.data.assign(payload->data, payload->data + payload->length);
  return true;
}

std::function<uint32_t()> SerializedType::getSerializedSizeProvider(void* data) {
  const auto* s = static_cast<SerializedSample*>(data);
  return [s] { return static_cast<uint32_t>(s->data.size()); };
}

const char* to_string(ServiceConvention c) {
  return c == ServiceConvention::kRequestHeader ? "request header (rmw_cyclonedds)"
                                                : "sample identity (rmw_fastrtps)";
}

ServiceConvention convention_for(const rtps::GUID_t& writer, const std::optional<std::array<uint8_t, 2>>& vendor) {
  const std::array<uint8_t, 2> v =
      vendor ? *vendor : std::array<uint8_t, 2>{writer.guidPrefix.value[0], writer.guidPrefix.value[1]};
  return v == kVendorEclipseCyclone ? ServiceConvention::kRequestHeader : ServiceConvention::kSampleIdentity;
}

bool split_request_header(const std::vector<uint8_t>& payload, RequestHeader& header, std::vector<uint8_t>& body) {
  bool little = true;
  if (!little_endian_payload(payload, little) || payload.size() < kEncapsulationSize + kRequestHeaderSize) return false;
  const uint8_t* h = payload.data() + kEncapsulationSize;
  header.client_id = read_u64(h, little);
  header.sequence_number = static_cast<int64_t>(read_u64(h + 8, little));
  // The header is 16 bytes, a multiple of CDR's largest alignment (8), so the body keeps its alignment
  // when moved up to right after the encapsulation.
  body.assign(payload.begin(), payload.begin() + kEncapsulationSize);
  body.insert(body.end(), payload.begin() + kEncapsulationSize + kRequestHeaderSize, payload.end());
  return true;
}

std::vector<uint8_t> join_request_header(const RequestHeader& header, const std::vector<uint8_t>& payload) {
  bool little = true;
  if (!little_endian_payload(payload, little)) throw std::invalid_argument("reply is not classic CDR");
  std::vector<uint8_t> out(payload.begin(), payload.begin() + kEncapsulationSize);
  out.resize(kEncapsulationSize + kRequestHeaderSize);
  write_u64(out.data() + kEncapsulationSize, header.client_id, little);
  write_u64(out.data() + kEncapsulationSize + 8, static_cast<uint64_t>(header.sequence_number), little);
  out.insert(out.end(), payload.begin() + kEncapsulationSize, payload.end());
  return out;
}

namespace {
constexpr const char* kRequestPrefix = "rq";
constexpr const char* kRequestSuffix = "Request";
}  // namespace

std::string service_request_topic(const std::string& service_name) {
  to_dds_topic(service_name);  // validates
  return kRequestPrefix + service_name + kRequestSuffix;
}

std::string service_reply_topic(const std::string& service_name) {
  to_dds_topic(service_name);
  return "rr" + service_name + "Reply";
}

std::string service_of_request_topic(const std::string& dds_topic) {
  const std::string p = kRequestPrefix, sfx = kRequestSuffix;
  if (dds_topic.size() <= p.size() + sfx.size() + 1 || dds_topic.compare(0, p.size() + 1, p + "/") != 0 ||
      dds_topic.compare(dds_topic.size() - sfx.size(), sfx.size(), sfx) != 0)
    return "";
  return dds_topic.substr(p.size(), dds_topic.size() - p.size() - sfx.size());
}

// ---------------------------------------------------------------------------------------------------

ServiceServerBase::ServiceServerBase(Context& ctx, const std::string& name, const std::string& ros_type,
                                     const std::string& request_dds_type, const std::string& reply_dds_type)
    : ctx_(ctx), name_(ctx.topic(name)), ros_type_(ros_type) {
  Participant& p = ctx.participant();
  const std::string role = p.qos().role_for(name_, "service");
  auto* rq = p.serialized_topic(service_request_topic(name_), request_dds_type);
  auto* rr = p.serialized_topic(service_reply_topic(name_), reply_dds_type);
  writer_ = p.dds_publisher()->create_datawriter(rr, p.writer_qos(role), &writer_listener_,
                                                 dds::StatusMask::publication_matched());
  if (!writer_) throw std::runtime_error("cannot create the reply writer of service " + name_);
  reader_ = p.dds_subscriber()->create_datareader(rq, p.reader_qos(role), this, dds::StatusMask::data_available());
  if (!reader_) {
    p.dds_publisher()->delete_datawriter(writer_);
    throw std::runtime_error("cannot create the request reader of service " + name_);
  }
  note_endpoints(ctx, reader_, *rq, writer_, *rr);
  ctx.log().debug("serves {} [{}, role {}]", name_, ros_type_, role);
}

void ServiceServerBase::start() {
  ready_ = true;
  on_data_available(reader_);
}

ServiceServerBase::~ServiceServerBase() {
  tasks_.stop();
  if (flush_timer_) ctx_.executor().cancel_timer(flush_timer_);
  delete_endpoints(ctx_.participant(), reader_, writer_);
}

ServiceStats ServiceServerBase::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

void ServiceServerBase::count_callback_error() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.callback_errors;
}

void ServiceServerBase::on_data_available(dds::DataReader*) {
  if (!ready_) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Taken t;
    dds::SampleInfo info;
    while (reader_->take_next_sample(&t.sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      t.identity = info.sample_identity;
      t.related = info.related_sample_identity;
      taken_.push_back(std::move(t));
      t = Taken();
    }
  }
  if (drain_pending_.exchange(true)) return;  // one drain task for a burst
  ctx_.executor().post(tasks_.wrap([this] {
    drain_pending_ = false;
    drain();
  }));
}

void ServiceServerBase::WriterListener::on_publication_matched(dds::DataWriter*,
                                                               const dds::PublicationMatchedStatus& status) {
  const rtps::GUID_t reader = rtps::iHandle2GUID(status.last_subscription_handle);
  {
    std::lock_guard<std::mutex> lock(server_.mutex_);
    if (status.current_count_change > 0) server_.matched_.insert(reader);
    else if (status.current_count_change < 0) server_.matched_.erase(reader);
  }
  if (status.current_count_change <= 0 || !server_.ready_) return;
  ServiceServerBase* s = &server_;
  server_.ctx_.executor().post(server_.tasks_.wrap([s] { s->flush(); }));
}

void ServiceServerBase::drain() {
  std::vector<Taken> taken;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    taken.swap(taken_);
  }
  for (const Taken& t : taken) on_request(t);
}

void ServiceServerBase::on_request(const Taken& t) {
  const SerializedSample& sample = t.sample;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.requests;
  }
  const rtps::GUID_t writer = t.identity.writer_guid();
  const ServiceConvention conv = convention_for(writer, ctx_.participant().topic_graph().vendor_of(writer.guidPrefix));
  auto malformed = [&](const std::string& why) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.malformed;
    }
    ctx_.log().warn("service {}: request from {} dropped ({}): {}", name_, guid_string(writer), to_string(conv), why);
  };
  PendingReply r;
  r.participant = writer.guidPrefix;
  r.client = guid_string(writer);
  std::vector<uint8_t> body;
  RequestHeader header;
  if (conv == ServiceConvention::kRequestHeader) {
    if (!split_request_header(sample.data, header, body)) return malformed("no request header before the body");
  } else {
    body = sample.data;
    // rmw_fastrtps names its reply reader in the request's related_sample_identity; without it (older
    // clients) the reply goes to the request writer's GUID, which such clients also accept.
    const rtps::GUID_t& reply_reader = t.related.writer_guid();
    r.reader = reply_reader;  // unknown(): matched by the request writer's participant instead
    r.params.related_sample_identity().writer_guid(reply_reader != rtps::GUID_t::unknown() ? reply_reader : writer);
    r.params.related_sample_identity().sequence_number(t.identity.sequence_number());
  }
  std::vector<uint8_t> reply;
  std::string error;
  if (!handle(body, reply, error)) return malformed(error);
  if (!error.empty()) ctx_.log().error("service {}: callback failed: {} (answered with the default response)", name_, error);
  try {
    if (conv == ServiceConvention::kRequestHeader) {
      reply = join_request_header(header, reply);
      // Also the sample-identity way: costs nothing, and a client reading either finds its reply.
      r.params.related_sample_identity().writer_guid(writer);
      r.params.related_sample_identity().sequence_number(t.identity.sequence_number());
    }
  } catch (const std::exception& e) {
    return malformed(e.what());
  }
  r.payload = std::move(reply);
  r.deadline = Executor::Clock::now() + kReplyMatchTimeout;
  pending_.push_back(std::move(r));
  flush();
}

bool ServiceServerBase::reader_matched(const PendingReply& r) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (r.reader != rtps::GUID_t::unknown()) return matched_.count(r.reader) > 0;
  return std::any_of(matched_.begin(), matched_.end(),
                     [&](const rtps::GUID_t& g) { return g.guidPrefix == r.participant; });
}

void ServiceServerBase::flush() {
  const auto now = Executor::Clock::now();
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (reader_matched(*it)) {
      SerializedSample s{std::move(it->payload)};
      {
        std::lock_guard<std::mutex> lock(mutex_);  // before the write: the client may have it first
        ++stats_.replies;
      }
      if (!writer_->write(&s, it->params)) {
        std::lock_guard<std::mutex> lock(mutex_);
        --stats_.replies;
        ++stats_.reply_timeouts;
        ctx_.log().warn("service {}: reply to {} refused by DDS", name_, it->client);
      }
      it = pending_.erase(it);
    } else if (now >= it->deadline) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ++stats_.reply_timeouts;
      }
      ctx_.log().warn("service {}: no reply reader of client {} matched within {} ms: reply dropped", name_,
                      it->client, kReplyMatchTimeout.count());
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
  // A reply still waiting needs a wake-up even if no match event comes (to expire it).
  if (pending_.empty() && flush_timer_) {
    ctx_.executor().cancel_timer(flush_timer_);
    flush_timer_ = 0;
  } else if (!pending_.empty() && !flush_timer_) {
    flush_timer_ = ctx_.executor().add_timer(kReplyMatchTimeout / 10, tasks_.wrap([this] { flush(); }));
  }
}

// ---------------------------------------------------------------------------------------------------

ServiceClientBase::ServiceClientBase(Context& ctx, const std::string& name, const std::string& request_dds_type,
                                     const std::string& reply_dds_type)
    : ctx_(ctx), name_(ctx.topic(name)) {
  Participant& p = ctx.participant();
  const std::string role = p.qos().role_for(name_, "service");
  auto* rq = p.serialized_topic(service_request_topic(name_), request_dds_type);
  auto* rr = p.serialized_topic(service_reply_topic(name_), reply_dds_type);
  writer_ = p.dds_publisher()->create_datawriter(rq, p.writer_qos(role));
  if (!writer_) throw std::runtime_error("cannot create the request writer of a client of " + name_);
  reader_ = p.dds_subscriber()->create_datareader(rr, p.reader_qos(role), this, dds::StatusMask::data_available());
  if (!reader_) {
    p.dds_publisher()->delete_datawriter(writer_);
    throw std::runtime_error("cannot create the reply reader of a client of " + name_);
  }
  note_endpoints(ctx, reader_, *rr, writer_, *rq);
}

void ServiceClientBase::start() {
  ready_ = true;
  on_data_available(reader_);
}

ServiceClientBase::~ServiceClientBase() {
  tasks_.stop();
  if (expire_timer_) ctx_.executor().cancel_timer(expire_timer_);
  delete_endpoints(ctx_.participant(), reader_, writer_);
}

bool ServiceClientBase::service_ready() const {
  dds::PublicationMatchedStatus w;
  dds::SubscriptionMatchedStatus r;
  writer_->get_publication_matched_status(w);
  reader_->get_subscription_matched_status(r);
  return w.current_count > 0 && r.current_count > 0;
}

bool ServiceClientBase::wait_for_service(std::chrono::milliseconds timeout) const {
  // Discovery is slow and rare; a coarse sleep keeps this simple (as PublisherBase::wait_for_matched).
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!service_ready()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

int64_t ServiceClientBase::send(const std::vector<uint8_t>& payload, std::chrono::milliseconds timeout, Done done) {
  rtps::WriteParams params;
  params.related_sample_identity().writer_guid(reader_->guid());  // where the reply must go (rmw_fastrtps)
  SerializedSample s{payload};
  std::lock_guard<std::mutex> lock(mutex_);  // a fast reply must find its call registered
  if (!writer_->write(&s, params)) return -1;
  const int64_t seq = to_int64(params.sample_identity().sequence_number());
  calls_[seq] = Call{std::move(done), Executor::Clock::now() + timeout};
  ctx_.executor().post(tasks_.wrap([this] {  // the expiry timer lives on the executor
    if (!expire_timer_) expire_timer_ = ctx_.executor().add_timer(std::chrono::milliseconds(50), tasks_.wrap([this] { expire(); }));
  }));
  return seq;
}

void ServiceClientBase::on_data_available(dds::DataReader*) {
  if (!ready_) return;
  bool any = false;
  {
    SerializedSample sample;
    dds::SampleInfo info;
    std::lock_guard<std::mutex> lock(mutex_);
    while (reader_->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      // Replies to every client of the service arrive here: keep the ones naming us.
      const rtps::SampleIdentity& related = info.related_sample_identity;
      if (related.writer_guid() != reader_->guid() && related.writer_guid() != writer_->guid()) continue;
      replies_.emplace_back(to_int64(related.sequence_number()), std::move(sample.data));
      sample = SerializedSample();
      any = true;
    }
  }
  if (!any || drain_pending_.exchange(true)) return;
  ctx_.executor().post(tasks_.wrap([this] {
    drain_pending_ = false;
    drain();
  }));
}

void ServiceClientBase::drain() {
  std::vector<std::pair<int64_t, std::vector<uint8_t>>> replies;
  std::vector<std::pair<Done, std::vector<uint8_t>>> ready;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    replies.swap(replies_);
    for (auto& [seq, body] : replies) {
      const auto it = calls_.find(seq);
      if (it == calls_.end()) continue;  // timed out already, or a duplicate
      ready.emplace_back(std::move(it->second.done), std::move(body));
      calls_.erase(it);
    }
  }
  for (auto& [done, body] : ready) done(&body);
}

void ServiceClientBase::expire() {
  const auto now = Executor::Clock::now();
  std::vector<Done> expired;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = calls_.begin(); it != calls_.end();) {
      if (now >= it->second.deadline) {
        expired.push_back(std::move(it->second.done));
        it = calls_.erase(it);
      } else {
        ++it;
      }
    }
    if (calls_.empty()) {
      ctx_.executor().cancel_timer(expire_timer_);
      expire_timer_ = 0;
    }
  }
  for (auto& d : expired) d(nullptr);
}

}  // namespace flexstereo::core
