#pragma once
// The DDS side of the bridge's clientPublish capability (docs/bridge.md): the server's io thread checks
// a client's advertisement (type support) and only enqueues its messages, with a bound; the writers live
// on the component's executor, one per (topic, type), while some client channel uses it. Payloads are
// validated by deserializing them before they are written.
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "flexstereo/bridge/server.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/raw_topic.hpp"

namespace flexstereo::bridge {

class PublishBridge {
 public:
  /// `role`: the writers' QoS role; `max_pending`: messages queued for the executor at once (more are
  /// dropped and counted); `note_action`: logs and counts a client action.
  PublishBridge(core::Context& ctx, std::string role, int max_pending, std::function<void(const std::string&)> note_action);
  ~PublishBridge();

  // From the io thread.
  bool on_advertise(const ClientChannel& c, std::string& why);
  void on_message(const ClientChannel& c, const uint8_t* data, std::size_t size);
  void on_unadvertise(const ClientChannel& c);

  uint64_t published() const { return published_; }
  uint64_t dropped_queue_full() const { return dropped_; }
  uint64_t invalid() const { return invalid_; }

 private:
  struct Writer {
    std::unique_ptr<core::RawPublisher> pub;
    std::set<std::pair<uint64_t, uint32_t>> users;  // (client, client channel id)
  };
  using Key = std::pair<std::string, std::string>;  // (ros topic, ros type)
  void publish(const ClientChannel& c, const std::vector<uint8_t>& payload);  // executor
  void release(const ClientChannel& c);                                       // executor

  core::Context& ctx_;
  std::string role_;
  int max_pending_;
  std::function<void(const std::string&)> note_action_;
  std::atomic<int> pending_{0};
  std::atomic<uint64_t> dropped_{0}, published_{0}, invalid_{0};
  std::map<Key, Writer> writers_;  // executor only
};

}  // namespace flexstereo::bridge
