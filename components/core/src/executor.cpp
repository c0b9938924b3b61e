#include "flexstereo/core/executor.hpp"

#include <sys/resource.h>

#include <cerrno>
#include <cstring>
#include <exception>
#include <stdexcept>

#include "flexstereo/core/lockstep.hpp"

namespace flexstereo::core {

Executor::Executor(std::string name) : name_(std::move(name)), thread_([this] { run(); }) {
  lockstep::add_executor(this);
}

Executor::~Executor() {
  lockstep::remove_executor(this);
  stop();
}

bool Executor::idle() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stopping_ || (tasks_.empty() && !running_);
}

void Executor::post(std::function<void()> task) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) return;
    tasks_.push_back(std::move(task));
  }
  cv_.notify_one();
}

void Executor::set_nice(int nice) {
  if (nice < 0 || nice > 19) throw std::invalid_argument("Executor::set_nice: nice must be in 0..19");
  post([nice] {
    // Linux: PRIO_PROCESS with who = 0 is the calling thread's own nice value.
    if (setpriority(PRIO_PROCESS, 0, nice) != 0)
      throw std::runtime_error("setpriority(" + std::to_string(nice) + "): " + std::strerror(errno));
  });
}

uint64_t Executor::add_timer(std::chrono::nanoseconds period, std::function<void()> cb) {
  std::lock_guard<std::mutex> lock(mutex_);
  const uint64_t id = next_timer_id_++;
  timers_[id] = Timer{period, Clock::now() + period, std::move(cb)};
  cv_.notify_one();
  return id;
}

void Executor::cancel_timer(uint64_t id) {
  std::lock_guard<std::mutex> lock(mutex_);
  timers_.erase(id);
}

void Executor::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    tasks_.clear();
    timers_.clear();
  }
  cv_.notify_all();
  if (thread_.joinable() && thread_.get_id() != std::this_thread::get_id()) thread_.join();
}

void Executor::invoke(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    ++callback_errors_;
    if (on_error_) on_error_(e.what());
  } catch (...) {
    ++callback_errors_;
    if (on_error_) on_error_("unknown exception");
  }
}

void Executor::run_unlocked(std::unique_lock<std::mutex>& lock, const std::function<void()>& f) {
  running_ = true;
  lock.unlock();
  invoke(f);
  lock.lock();
  running_ = false;
  if (tasks_.empty()) {  // went idle: a lockstep source may go on (core/lockstep.hpp)
    lock.unlock();
    lockstep::notify();
    lock.lock();
  }
}

void Executor::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    if (!tasks_.empty()) {
      auto task = std::move(tasks_.front());
      tasks_.pop_front();
      run_unlocked(lock, task);
      continue;
    }
    // Earliest due timer, if any.
    auto due = timers_.end();
    for (auto it = timers_.begin(); it != timers_.end(); ++it) {
      if (due == timers_.end() || it->second.next < due->second.next) due = it;
    }
    if (due == timers_.end()) {
      cv_.wait(lock);
      continue;
    }
    if (Clock::now() < due->second.next) {
      // By value: wait_until reads its deadline again after waking, when the timer may be gone
      // (cancel_timer/stop erase it while the lock is released; found by ASan).
      const Clock::time_point next = due->second.next;
      cv_.wait_until(lock, next);
      continue;
    }
    Timer& t = due->second;
    const auto now = Clock::now();
    t.next += t.period;
    if (t.next < now) t.next = now + t.period;  // overrun: skip the missed ticks
    auto cb = t.cb;
    run_unlocked(lock, cb);
  }
}

}  // namespace flexstereo::core
