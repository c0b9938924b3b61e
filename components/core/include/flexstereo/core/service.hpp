#pragma once
// ROS 2 services over DDS, without ROS: a service `/ns/node/reset` of type std_srvs/srv/Trigger is a
// request topic `rq/ns/node/resetRequest` (std_srvs::srv::dds_::Trigger_Request_) and a reply topic
// `rr/ns/node/resetReply` (..._Response_), reliable and volatile (QoS role `service`). How a reply names
// its request depends on the client's RMW (docs/runtime.md, "Services"):
//   - sample identity (rmw_fastrtps, ROS 2's default, and our own ServiceClient): the request's RTPS
//     sample identity is the request id; the request's related_sample_identity carries the GUID of the
//     client's reply reader; the reply's related_sample_identity is {that reader GUID (else the request
//     writer's), the request's sequence number}, which the client filters replies by;
//   - request header (rmw_cyclonedds): 16 bytes in front of the CDR body of both request and reply,
//     {uint64 client id, int64 sequence number} in the payload's byte order; the reply echoes them.
// The server decides per request from the request writer's vendor (SPDP vendor id of its participant,
// else GUID prefix bytes 0-1): Eclipse Cyclone DDS (0x01 0x10) gets the header convention, every other
// vendor the sample identity. Both endpoints carry raw CDR (SerializedType) so the body is decoded with
// the generated type after the header is handled.
//
// A reply is only written once the reply writer has matched the client's reply reader (a volatile
// reply sent earlier would never reach it): until then it waits, without blocking the executor, for at
// most kReplyMatchTimeout. Callbacks run on the component's executor like subscriptions; a request that
// does not decode is logged and dropped, a throwing callback is logged and answered with the default
// response, never a crash.
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/common/SampleIdentity.h>

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "flexstereo/core/cdr.hpp"
#include "flexstereo/core/executor.hpp"
#include "flexstereo/core/participant.hpp"

namespace flexstereo::core {

/// A sample as its serialized CDR payload (encapsulation header included).
struct SerializedSample {
  std::vector<uint8_t> data;
};

/// Topic type that carries SerializedSample under any DDS type name: what a service's endpoints use, so
/// the server can look at the payload (the Cyclone header) before the generated type decodes it.
class SerializedType : public eprosima::fastdds::dds::TopicDataType {
 public:
  explicit SerializedType(const std::string& dds_type_name);
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override { return new SerializedSample(); }
  void deleteData(void* data) override { delete static_cast<SerializedSample*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

/// How a request names itself and how its reply must answer (see the header comment).
enum class ServiceConvention { kSampleIdentity, kRequestHeader };
const char* to_string(ServiceConvention c);
/// The convention for a request written by `writer`; `vendor` is its participant's SPDP vendor id when
/// discovery reported one (else the GUID prefix's first two bytes decide).
ServiceConvention convention_for(const eprosima::fastrtps::rtps::GUID_t& writer,
                                 const std::optional<std::array<uint8_t, 2>>& vendor);

/// The rmw_cyclonedds request header: {client id, sequence number} before the CDR body.
struct RequestHeader {
  uint64_t client_id = 0;
  int64_t sequence_number = 0;
};
constexpr size_t kEncapsulationSize = 4;
constexpr size_t kRequestHeaderSize = 16;
/// Splits `payload` (encapsulation + header + body) into the header and encapsulation + body; false if
/// it is too short or not classic CDR (XCDR1, either byte order).
bool split_request_header(const std::vector<uint8_t>& payload, RequestHeader& header, std::vector<uint8_t>& body);
/// Inserts `header` after the encapsulation of `payload`, in the payload's byte order.
std::vector<uint8_t> join_request_header(const RequestHeader& header, const std::vector<uint8_t>& payload);

/// A reply waits at most this long for the reply writer to match the client's reply reader. Discovery
/// of a new client (`ros2 service call` starts a fresh participant) takes tens of milliseconds here;
/// rmw_fastrtps waits 100 ms, blocking. We do not block, so we can afford to wait longer.
constexpr std::chrono::milliseconds kReplyMatchTimeout{2000};

/// `rq<name>Request` / `rr<name>Reply` of a fully qualified service name (validated like a topic).
std::string service_request_topic(const std::string& service_name);
std::string service_reply_topic(const std::string& service_name);
/// The inverse of service_request_topic: "rq/ns/nameRequest" -> "/ns/name" ("" for any other topic).
std::string service_of_request_topic(const std::string& dds_topic);

/// Counters of one service server (also exported to /diagnostics by components that want them).
struct ServiceStats {
  uint64_t requests = 0, replies = 0, malformed = 0, callback_errors = 0, reply_timeouts = 0;
};

class Context;

/// The untyped part of a server: endpoints, conventions, matching and the pending replies.
class ServiceServerBase : public eprosima::fastdds::dds::DataReaderListener {
 public:
  ~ServiceServerBase() override;
  const std::string& service_name() const { return name_; }
  const std::string& ros_type() const { return ros_type_; }
  ServiceStats stats() const;
  const eprosima::fastrtps::rtps::GUID_t& request_reader_guid() const { return reader_->guid(); }
  const eprosima::fastrtps::rtps::GUID_t& reply_writer_guid() const { return writer_->guid(); }

 protected:
  /// Decodes `body` (encapsulation + CDR), runs the callback and encodes the reply body into `reply`.
  /// Returns false (and sets `error`) when the request does not decode.
  virtual bool handle(const std::vector<uint8_t>& body, std::vector<uint8_t>& reply, std::string& error) = 0;
  ServiceServerBase(Context& ctx, const std::string& name, const std::string& ros_type,
                    const std::string& request_dds_type, const std::string& reply_dds_type);
  void start();
  /// First thing in the derived destructor: no request is handled any more (a running one is waited for).
  void stop() { tasks_.stop(); }
  void count_callback_error();

 private:
  struct PendingReply {
    std::vector<uint8_t> payload;
    eprosima::fastrtps::rtps::WriteParams params;
    eprosima::fastrtps::rtps::GUID_t reader;  // the client's reply reader, when known
    eprosima::fastrtps::rtps::GuidPrefix_t participant;
    Executor::Clock::time_point deadline;
    std::string client;  // for the log
  };
  class WriterListener : public eprosima::fastdds::dds::DataWriterListener {
   public:
    explicit WriterListener(ServiceServerBase& s) : server_(s) {}
    void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                                const eprosima::fastdds::dds::PublicationMatchedStatus& status) override;

   private:
    ServiceServerBase& server_;
  };
  struct Taken {
    SerializedSample sample;
    eprosima::fastrtps::rtps::SampleIdentity identity, related;
  };
  /// DDS thread: takes every request at once (a burst beyond the reader's history would otherwise
  /// overwrite requests not yet handled) and posts their handling to the executor.
  void on_data_available(eprosima::fastdds::dds::DataReader*) override;
  void drain();
  void on_request(const Taken& t);
  bool reader_matched(const PendingReply& r) const;
  void flush();  // on the executor: writes every pending reply whose reader matched, expires the others

  Context& ctx_;
  std::string name_, ros_type_;
  WriterListener writer_listener_{*this};
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::atomic<bool> ready_{false}, drain_pending_{false};
  TaskGuard tasks_;           // everything posted to the executor and the flush timer
  mutable std::mutex mutex_;  // matched_ (DDS threads) and stats_
  std::set<eprosima::fastrtps::rtps::GUID_t> matched_;
  ServiceStats stats_;
  std::vector<Taken> taken_;  // mutex_
  std::vector<PendingReply> pending_;  // executor only
  uint64_t flush_timer_ = 0;           // executor only; 0 = none
};

/// Maps a service tag to its request/response types; specialised in services.hpp.
template <class Srv>
struct ServiceTypes;

template <class Srv>
class ServiceServer : public ServiceServerBase {
 public:
  using Request = typename ServiceTypes<Srv>::Request;
  using Response = typename ServiceTypes<Srv>::Response;
  using Callback = std::function<void(const Request&, Response&)>;

  ServiceServer(Context& ctx, const std::string& name, Callback cb)
      : ServiceServerBase(ctx, name, ServiceTypes<Srv>::kRosType, dds_name<Request>(), dds_name<Response>()),
        callback_(std::move(cb)) {
    start();
  }
  ~ServiceServer() override { stop(); }

 private:
  template <class T>
  static std::string dds_name() {
    typename TypeSupportOf<T>::type ts;
    return ts.getName();
  }
  bool handle(const std::vector<uint8_t>& body, std::vector<uint8_t>& reply, std::string& error) override {
    Request req;
    try {
      req = decode_cdr<Request>(body.data(), body.size(), service_name());
    } catch (const std::exception& e) {
      error = e.what();
      return false;
    }
    Response res;
    try {
      callback_(req, res);
    } catch (const std::exception& e) {
      count_callback_error();
      error = e.what();
      res = Response();  // the client gets an answer (its default) rather than waiting for a timeout
    }
    reply = encode_cdr(res);
    return true;
  }
  Callback callback_;
};

/// The untyped part of a client (sample-identity convention, as rmw_fastrtps): a request writer, a reply
/// reader that keeps only the replies naming it, pending calls by sequence number.
class ServiceClientBase : public eprosima::fastdds::dds::DataReaderListener {
 public:
  ~ServiceClientBase() override;
  const std::string& service_name() const { return name_; }
  /// True once a server's request reader and reply writer are both matched.
  bool service_ready() const;
  /// Waits (without spinning the executor) until service_ready(); false on timeout.
  bool wait_for_service(std::chrono::milliseconds timeout) const;

 protected:
  using Done = std::function<void(const std::vector<uint8_t>* reply_body)>;  // nullptr: timed out
  ServiceClientBase(Context& ctx, const std::string& name, const std::string& request_dds_type,
                    const std::string& reply_dds_type);
  void start();
  /// Writes `payload`; `done` runs on the executor with the reply body, or with nullptr after `timeout`.
  /// Returns the request's sequence number (-1 if DDS refused the write; `done` is not called then).
  int64_t send(const std::vector<uint8_t>& payload, std::chrono::milliseconds timeout, Done done);

 private:
  struct Call {
    Done done;
    Executor::Clock::time_point deadline;
  };
  /// DDS thread: takes every reply at once and keeps those naming this client (all clients of a
  /// service read every reply; the reader's history must not fill with other clients' replies).
  void on_data_available(eprosima::fastdds::dds::DataReader*) override;
  void drain();
  void expire();

  Context& ctx_;
  std::string name_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::atomic<bool> ready_{false}, drain_pending_{false};
  TaskGuard tasks_;  // everything posted to the executor and the expiry timer
  std::mutex mutex_;
  std::map<int64_t, Call> calls_;  // by request sequence number
  std::vector<std::pair<int64_t, std::vector<uint8_t>>> replies_;  // taken, for the executor (mutex_)
  uint64_t expire_timer_ = 0;
};

/// A client of service `name` (resolved like a topic, `~/x` under the node's name). The done callbacks
/// run on the component's executor, so a component can call another's services from its callbacks.
template <class Srv>
class ServiceClient : public ServiceClientBase {
 public:
  using Request = typename ServiceTypes<Srv>::Request;
  using Response = typename ServiceTypes<Srv>::Response;

  ServiceClient(Context& ctx, const std::string& name)
      : ServiceClientBase(ctx, name, dds_name<Request>(), dds_name<Response>()) {
    start();
  }

  /// Sends `req`; `done` gets the response, or nullopt when none came within `timeout` (or it did not
  /// decode). False if the request could not be written.
  bool async_call(const Request& req, std::chrono::milliseconds timeout,
                  std::function<void(std::optional<Response>)> done) {
    const std::string what = service_name();
    return send(encode_cdr(req), timeout, [done = std::move(done), what](const std::vector<uint8_t>* body) {
             if (!body) return done(std::nullopt);
             std::optional<Response> r;
             try {
               r = decode_cdr<Response>(body->data(), body->size(), what);
             } catch (const std::exception&) {
               r.reset();
             }
             done(std::move(r));
           }) >= 0;
  }

  /// Blocking call for threads other than the component's executor (tests, tools): the reply is
  /// delivered on the executor, so calling this from one of its callbacks would wait for itself.
  std::optional<Response> call(const Request& req, std::chrono::milliseconds timeout) {
    struct Slot {
      std::mutex m;
      std::condition_variable cv;
      bool done = false;
      std::optional<Response> r;
    };
    auto slot = std::make_shared<Slot>();
    if (!async_call(req, timeout, [slot](std::optional<Response> r) {
          std::lock_guard<std::mutex> lock(slot->m);
          slot->r = std::move(r);
          slot->done = true;
          slot->cv.notify_all();
        }))
      return std::nullopt;
    std::unique_lock<std::mutex> lock(slot->m);
    // The executor reports the timeout itself; the extra margin only guards against a stopped executor.
    slot->cv.wait_for(lock, timeout + std::chrono::milliseconds(500), [&] { return slot->done; });
    return slot->r;
  }

 private:
  template <class T>
  static std::string dds_name() {
    typename TypeSupportOf<T>::type ts;
    return ts.getName();
  }
};

}  // namespace flexstereo::core
