#pragma once
// diagnostic_msgs/DiagnosticArray on /diagnostics, as ROS's diagnostic_updater does: a component keeps
// its status (level, message, counters) up to date and this publishes it periodically.
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/messages.hpp"

namespace flexstereo::core {

enum class DiagLevel : uint8_t { kOk = 0, kWarn = 1, kError = 2, kStale = 3 };

class Diagnostics {
 public:
  /// Publishes every `period_s` on the executor of `ctx`.
  Diagnostics(Context& ctx, double period_s = 1.0);
  /// Sets the summary (the worst level set since the last publish wins, so short faults are seen).
  void set(DiagLevel level, const std::string& message);
  void value(const std::string& key, const std::string& v);
  void value(const std::string& key, double v);
  void count(const std::string& key, uint64_t n) { value(key, std::to_string(n)); }
  void publish_now();

 private:
  Context& ctx_;
  std::unique_ptr<Publisher<msg::DiagnosticArray>> pub_;
  std::mutex m_;
  DiagLevel level_ = DiagLevel::kOk;
  std::string message_ = "ok";
  std::map<std::string, std::string> values_;
};

}  // namespace flexstereo::core
