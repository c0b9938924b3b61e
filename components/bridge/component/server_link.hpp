#pragma once
// How the bridge's executor-side parts (services, parameters) answer a client: through the server,
// which the component destroys before its executor stops. close() (called first) turns every later
// answer into a no-op, so an answer still on its way never touches a freed server.
#include <mutex>

#include "flexstereo/bridge/server.hpp"

namespace flexstereo::bridge {

class ServerLink {
 public:
  explicit ServerLink(Server& server) : server_(server) {}
  void close() {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }
  /// f(server) unless closed; the lock is held while it runs.
  template <class F>
  void answer(F&& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!closed_) f(server_);
  }
  /// For the executor's discovery updates and the io thread's callbacks, which run while it lives.
  Server& server() { return server_; }

 private:
  Server& server_;
  std::mutex mutex_;
  bool closed_ = false;
};

}  // namespace flexstereo::bridge
