#pragma once
// A single-threaded executor per component, like rclcpp's: DDS listener threads only post work here, so
// a component's callbacks never run concurrently with each other and never block DDS reception.
// Timers are kept in a deadline queue; the thread sleeps on a condition variable (no busy waiting).
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace flexstereo::core {

class Executor {
 public:
  using Clock = std::chrono::steady_clock;
  explicit Executor(std::string name);
  ~Executor();
  Executor(const Executor&) = delete;
  Executor& operator=(const Executor&) = delete;

  /// Queues a task; safe from any thread.
  void post(std::function<void()> task);
  /// Lowers the executor thread's scheduling priority to nice value `nice` (0..19; raising it back needs
  /// privilege): queued like a task, so it holds from the next callback on. A failure is reported
  /// through the error handler.
  void set_nice(int nice);
  /// Calls `cb` every `period` (fixed-rate, no drift accumulation; overruns skip missed ticks).
  /// Returns an id for cancel_timer.
  uint64_t add_timer(std::chrono::nanoseconds period, std::function<void()> cb);
  void cancel_timer(uint64_t id);
  /// Stops the thread after the task running now; pending tasks are dropped.
  void stop();
  /// Nothing queued and nothing running (timers waiting for their tick do not count): what lockstep
  /// replay waits for (core/lockstep.hpp).
  bool idle() const;
  const std::string& name() const { return name_; }
  /// Number of exceptions thrown by callbacks (each is logged by the handler, never fatal).
  uint64_t callback_errors() const { return callback_errors_; }
  void set_error_handler(std::function<void(const std::string&)> h) { on_error_ = std::move(h); }

 private:
  struct Timer {
    std::chrono::nanoseconds period;
    Clock::time_point next;
    std::function<void()> cb;
  };
  void run();
  void invoke(const std::function<void()>& f);
  /// Runs `f` with the lock released, marked running; `lock` is held again on return.
  void run_unlocked(std::unique_lock<std::mutex>& lock, const std::function<void()>& f);

  std::string name_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> tasks_;
  std::map<uint64_t, Timer> timers_;
  uint64_t next_timer_id_ = 1;
  bool stopping_ = false;
  bool running_ = false;  // a task or timer callback is executing
  uint64_t callback_errors_ = 0;
  std::function<void(const std::string&)> on_error_;
  std::thread thread_;
};

/// For an object that posts work about itself to an executor and may be destroyed from another thread
/// (a subscription, a service): work wrapped here runs under a lock, and not at all once stop() returned;
/// stop() waits for a piece that is running. Call stop() first thing in the most-derived destructor,
/// before any member the work uses is gone. The lock is recursive: stop() from inside the object's own
/// work does not deadlock (the work must then not touch the object afterwards).
class TaskGuard {
 public:
  template <class F>
  std::function<void()> wrap(F f) const {
    return [s = state_, f = std::move(f)]() mutable {
      std::lock_guard<std::recursive_mutex> lock(s->mutex);
      if (s->alive) f();
    };
  }
  void stop() {
    std::lock_guard<std::recursive_mutex> lock(state_->mutex);
    state_->alive = false;
  }

 private:
  struct State {
    std::recursive_mutex mutex;
    bool alive = true;
  };
  std::shared_ptr<State> state_ = std::make_shared<State>();
};

}  // namespace flexstereo::core
