#include "flexstereo/core/component.hpp"

#include "flexstereo/core/messages.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <chrono>
#include <stdexcept>

namespace flexstereo::core {

Context::Context(std::string name, std::string ns, std::shared_ptr<Participant> participant, ConfigNode params,
                 bool default_use_sim_time)
    : name_(std::move(name)), ns_(std::move(ns)), participant_(std::move(participant)), params_(std::move(params)) {
  if (name_.empty()) throw std::invalid_argument("component name must not be empty");
  logger_ = spdlog::get(name_);
  if (!logger_) logger_ = spdlog::stderr_color_mt(name_);
  executor_ = std::make_unique<Executor>(name_);
  executor_->set_error_handler([this](const std::string& what) { logger_->error("callback failed: {}", what); });
  const ConfigNode remap = params_.child("remap");
  for (const std::string& from : remap.keys()) {
    remaps_[from] = remap.require<std::string>(from);
  }
  participant_->graph_add_node(fq_name(), ns_.empty() ? "/" : ns_, name_);
  if (params_.has("frame_prefix")) {
    const std::string prefix = params_.require<std::string>("frame_prefix");
    frames_ = Frames::make(ns_, &prefix);
  } else {
    frames_ = Frames::make(ns_);
  }
  use_sim_time_ = params_.get<bool>("use_sim_time", default_use_sim_time);
  if (use_sim_time_) {
    clock_sub_ = create_subscription<msg::Clock>("/clock", "clock", [this](const msg::Clock& m, const MessageInfo&) {
      sim_now_ns_.store(msg::to_ns(m.clock()), std::memory_order_relaxed);
    });
  }
}

Context::~Context() {
  executor_->stop();
  participant_->graph_remove_node(fq_name());
}

std::string Context::fq_name() const { return resolve_topic(ns_, name_); }

int64_t Context::now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

int64_t Context::ros_now_ns() const {
  return use_sim_time_ ? sim_now_ns_.load(std::memory_order_relaxed) : now_ns();
}

Frames Frames::make(const std::string& ns, const std::string* frame_prefix) {
  std::string p = frame_prefix ? *frame_prefix : (ns.size() > 1 ? ns.substr(1) : std::string());
  if (!p.empty() && p.back() != '/') p += '/';
  if (!p.empty() && p.front() == '/') throw std::invalid_argument("frame_prefix '" + p + "': TF frame ids must not start with '/'");
  if (p.find_first_of(" \t\n") != std::string::npos) throw std::invalid_argument("frame_prefix '" + p + "' contains white space");
  return Frames{p};
}

std::string Context::topic(const std::string& name) const {
  const auto it = remaps_.find(name);
  std::string n = it == remaps_.end() ? name : it->second;
  if (n == "~" || n.rfind("~/", 0) == 0) n = fq_name() + n.substr(1);  // private name: under the node
  const std::string resolved = resolve_topic(ns_, n);
  to_dds_topic(resolved);  // validates, throws with the name
  return resolved;
}

ComponentRegistry& ComponentRegistry::instance() {
  static ComponentRegistry r;
  return r;
}

void ComponentRegistry::add(const std::string& type, const std::string& description, ComponentFactory f) {
  factories_[type] = Entry{description, std::move(f)};
}

std::unique_ptr<Component> ComponentRegistry::create(const std::string& type, Context& ctx) const {
  const auto it = factories_.find(type);
  if (it == factories_.end()) {
    std::string known;
    for (const auto& kv : factories_) known += (known.empty() ? "" : ", ") + kv.first;
    throw std::invalid_argument("unknown component type '" + type + "' (known: " + known + ")");
  }
  return it->second.factory(ctx);
}

std::map<std::string, std::string> ComponentRegistry::list() const {
  std::map<std::string, std::string> out;
  for (const auto& kv : factories_) out[kv.first] = kv.second.description;
  return out;
}

}  // namespace flexstereo::core
