#include "flexstereo/core/diagnostics.hpp"

#include <sstream>

namespace flexstereo::core {

Diagnostics::Diagnostics(Context& ctx, double period_s) : ctx_(ctx) {
  pub_ = ctx.create_publisher<msg::DiagnosticArray>("/diagnostics", "state");
  ctx.create_timer(std::chrono::nanoseconds(static_cast<int64_t>(period_s * 1e9)), [this] { publish_now(); });
}

void Diagnostics::set(DiagLevel level, const std::string& message) {
  std::lock_guard<std::mutex> lock(m_);
  if (level >= level_) {
    level_ = level;
    message_ = message;
  }
}

void Diagnostics::value(const std::string& key, const std::string& v) {
  std::lock_guard<std::mutex> lock(m_);
  values_[key] = v;
}

void Diagnostics::value(const std::string& key, double v) {
  std::ostringstream os;
  os << v;
  value(key, os.str());
}

void Diagnostics::publish_now() {
  msg::DiagnosticArray arr;
  arr.header().stamp(msg::to_time(ctx_.ros_now_ns()));
  msg::DiagnosticStatus st;
  {
    std::lock_guard<std::mutex> lock(m_);
    st.level(static_cast<uint8_t>(level_));
    st.name(ctx_.fq_name());
    st.message(message_);
    st.hardware_id("flexstereo");
    for (const auto& [k, v] : values_) {
      msg::KeyValue kv;
      kv.key(k);
      kv.value(v);
      st.values().push_back(kv);
    }
    level_ = DiagLevel::kOk;
    message_ = "ok";
  }
  arr.status().push_back(st);
  pub_->publish(arr);
}

}  // namespace flexstereo::core
