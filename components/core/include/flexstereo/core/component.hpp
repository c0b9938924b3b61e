#pragma once
// ROS 2-style components: a Component is constructed with a Context (participant, parameters, logger,
// clock, executor) and registered by type name, so any set of them can share a process or be split
// over processes without changes. Components create their publishers/subscriptions/timers in the
// constructor; callbacks run on the component's own executor thread.
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "flexstereo/common/config.hpp"
#include "flexstereo/core/executor.hpp"
#include "flexstereo/core/frames.hpp"
#include "flexstereo/core/participant.hpp"
#include "flexstereo/core/publisher.hpp"
#include "flexstereo/core/service.hpp"
#include "flexstereo/core/subscription.hpp"

namespace flexstereo::core {

/// Requests process shutdown (SIGINT/SIGTERM do the same); safe from any thread.
void request_shutdown(int exit_code = 0);

class Context {
 public:
  /// `default_use_sim_time`: the launch file's `use_sim_time`, overridden by the parameter of that name.
  Context(std::string name, std::string ns, std::shared_ptr<Participant> participant, ConfigNode params,
          bool default_use_sim_time = false);
  ~Context();

  const std::string& name() const { return name_; }
  const std::string& ns() const { return ns_; }
  /// Fully qualified node name, e.g. `/flexstereo/filter`.
  std::string fq_name() const;
  const ConfigNode& params() const { return params_; }
  spdlog::logger& log() { return *logger_; }
  Participant& participant() { return *participant_; }
  Executor& executor() { return *executor_; }
  /// Wall clock in ns since the Unix epoch: arrival times, waits, stamps of live data.
  static int64_t now_ns();
  /// The node's ROS time, for the stamps a component makes itself (diagnostics, /tf_static, the
  /// prior): with parameter `use_sim_time: true` the newest `/clock` sample (0 until one arrived, as
  /// in ROS 2), else now_ns(). Timers and waits stay on the steady clock: they supervise the process,
  /// and a replay at any rate must still see a silent input.
  int64_t ros_now_ns() const;
  bool use_sim_time() const { return use_sim_time_; }
  /// TF frame ids under the parameter `frame_prefix` (default: the namespace), core/frames.hpp.
  const Frames& frames() const { return frames_; }

  /// A topic or service name as given (absolute), relative to the namespace, or private (`~/x`: under
  /// the node's name, `/flexstereo/filter/x`); a `remap.<name>` parameter wins.
  std::string topic(const std::string& name) const;

  template <class MsgT>
  std::unique_ptr<Publisher<MsgT>> create_publisher(const std::string& name, const std::string& role) {
    auto p = std::make_unique<Publisher<MsgT>>(*participant_, topic(name), role);
    participant_->graph_add_endpoint(fq_name(), p->guid(), true);
    log().debug("publishes {} [{}]", p->ros_topic(), p->role());
    return p;
  }
  template <class MsgT>
  std::unique_ptr<Subscription<MsgT>> create_subscription(const std::string& name, const std::string& role,
                                                          typename Subscription<MsgT>::Callback cb,
                                                          const SubscriptionOptions& options = {}) {
    auto s = std::make_unique<Subscription<MsgT>>(*participant_, *executor_, topic(name), role, std::move(cb), options);
    participant_->graph_add_endpoint(fq_name(), s->guid(), false);
    log().debug("subscribes {} [{}]", s->ros_topic(), s->role());
    return s;
  }
  /// A ROS 2 service server (core/service.hpp; the tags `Srv` are in core/services.hpp): `cb` runs on
  /// this component's executor. `~/reset` is `<node>/reset`.
  template <class Srv>
  std::unique_ptr<ServiceServer<Srv>> create_service(const std::string& name,
                                                     typename ServiceServer<Srv>::Callback cb) {
    return std::make_unique<ServiceServer<Srv>>(*this, name, std::move(cb));
  }
  /// A client of service `name`; replies are delivered on this component's executor.
  template <class Srv>
  std::unique_ptr<ServiceClient<Srv>> create_client(const std::string& name) {
    return std::make_unique<ServiceClient<Srv>>(*this, name);
  }
  uint64_t create_timer(std::chrono::nanoseconds period, std::function<void()> cb) {
    return executor_->add_timer(period, std::move(cb));
  }
  /// Stops the executor (no callback runs after this returns).
  void stop() { executor_->stop(); }

 private:
  std::string name_, ns_;
  std::shared_ptr<Participant> participant_;
  ConfigNode params_;
  std::shared_ptr<spdlog::logger> logger_;
  std::unique_ptr<Executor> executor_;
  std::map<std::string, std::string> remaps_;
  Frames frames_;
  bool use_sim_time_ = false;
  std::atomic<int64_t> sim_now_ns_{0};
  std::unique_ptr<SubscriptionBase> clock_sub_;
};

class Component {
 public:
  explicit Component(Context& ctx) : ctx_(ctx) {}
  virtual ~Component() = default;
  Component(const Component&) = delete;
  Component& operator=(const Component&) = delete;

 protected:
  Context& ctx_;
};

using ComponentFactory = std::function<std::unique_ptr<Component>(Context&)>;

/// Name -> factory table; each stage registers its components explicitly (register_components()).
class ComponentRegistry {
 public:
  static ComponentRegistry& instance();
  void add(const std::string& type, const std::string& description, ComponentFactory f);
  std::unique_ptr<Component> create(const std::string& type, Context& ctx) const;
  bool has(const std::string& type) const { return factories_.count(type) > 0; }
  /// type -> description, sorted.
  std::map<std::string, std::string> list() const;

 private:
  struct Entry {
    std::string description;
    ComponentFactory factory;
  };
  std::map<std::string, Entry> factories_;
};

/// Registers component class T (constructible from a Context&) under `type`.
template <class T>
void register_component(const std::string& type, const std::string& description) {
  ComponentRegistry::instance().add(type, description, [](Context& c) { return std::make_unique<T>(c); });
}

}  // namespace flexstereo::core
