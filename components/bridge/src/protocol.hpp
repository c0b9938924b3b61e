#pragma once
// Foxglove WebSocket protocol v1 messages (the spec: github.com/foxglove/ws-protocol docs/spec.md):
// server JSON text, the binary message-data frame, and validation of client requests.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "flexstereo/bridge/server.hpp"

namespace flexstereo::bridge::protocol {

inline constexpr const char* kSubprotocolV1 = "foxglove.websocket.v1";
inline constexpr const char* kSubprotocolSdk = "foxglove.sdk.v1";  // newer clients offer this one
inline constexpr uint8_t kOpMessageData = 0x01;
inline constexpr uint8_t kOpTime = 0x02;
inline constexpr uint8_t kOpServiceCallResponse = 0x03;  // server -> client
inline constexpr uint8_t kOpServiceCallRequest = 0x02;   // client -> server (client opcodes are their own)
inline constexpr std::size_t kMessageHeaderBytes = 1 + 4 + 8;
enum StatusLevel { kInfo = 0, kWarning = 1, kError = 2 };

std::string server_info(const std::string& name, const std::map<std::string, std::string>& metadata,
                        const std::string& session_id, const std::vector<std::string>& capabilities);
std::string advertise(const std::vector<std::pair<uint32_t, const ChannelInfo*>>& channels);
std::string unadvertise(const std::vector<uint32_t>& channel_ids);
std::string status(int level, const std::string& message);
/// 0x01 | u32 subscription id LE | u64 timestamp ns LE | payload.
std::string message_data(uint32_t subscription_id, uint64_t timestamp_ns, const uint8_t* data, std::size_t size);

/// 0x02 | u64 timestamp ns LE: the server's time (capability `time`, the data's /clock).
std::string time(uint64_t timestamp_ns);

/// Capability services: the services clients may call, and their withdrawal.
std::string advertise_services(const std::vector<std::pair<uint32_t, const ServiceInfo*>>& services);
std::string unadvertise_services(const std::vector<uint32_t>& service_ids);
/// 0x03 | u32 service id LE | u32 call id LE | u32 encoding length LE | encoding | payload.
std::string service_call_response(const ServiceCall& call, const uint8_t* data, std::size_t size);
std::string service_call_failure(uint32_t service_id, uint32_t call_id, const std::string& message);

/// A client's service call frame: 0x02 | u32 service id | u32 call id | u32 encoding length | encoding |
/// payload (little endian). False if malformed; `call.payload` is copied out.
bool parse_service_call(const std::string& frame, ServiceCall& call);

/// parameterValues: `parameters` a JSON array of {name, value[, type]}.
std::string parameter_values(const nlohmann::json& parameters, const std::string& id);

/// Capability connectionGraph: the whole graph (a first update) or what changed against `before`.
std::string connection_graph_update(const ConnectionGraph& now, const ConnectionGraph* before);

/// One channel a client advertises for publishing (capability clientPublish).
struct ClientAdvertisement {
  uint32_t id = 0;
  std::string topic, encoding, schema_name;
};

/// A client request, validated; `errors` lists what was wrong with it (each becomes a status message).
struct Request {
  enum Op {
    kNone, kSubscribe, kUnsubscribe, kAdvertise, kUnadvertise, kSubscribeGraph, kUnsubscribeGraph,
    kGetParameters, kSetParameters, kSubscribeParameters, kUnsubscribeParameters
  } op = kNone;
  std::vector<std::pair<uint32_t, uint32_t>> subscriptions;  // (subscription id, channel id)
  std::vector<uint32_t> subscription_ids;                    // unsubscribe
  std::vector<ClientAdvertisement> advertised;               // advertise
  std::vector<uint32_t> channel_ids;                         // unadvertise
  std::vector<std::string> parameter_names;                  // get, (un)subscribe; set: each one's name
  nlohmann::json parameters = nlohmann::json::array();       // setParameters: [{name, value[, type]}]
  std::string request_id;                                    // get/setParameters `id` ("" if none)
  std::vector<std::string> errors;
};

/// A client's binary message-data frame: 0x01 | u32 client channel id LE | payload. False if malformed.
bool parse_client_message(const std::string& frame, uint32_t& channel_id, const uint8_t*& data, std::size_t& size);
/// Never throws: malformed JSON, a missing or unknown op and bad fields come back as errors.
Request parse_request(const std::string& text);

}  // namespace flexstereo::bridge::protocol
