#include "flexstereo/core/lockstep.hpp"

#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDescription.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>

#include <condition_variable>
#include <mutex>
#include <set>
#include <vector>

#include "flexstereo/core/executor.hpp"

namespace flexstereo::core::lockstep {
namespace {

namespace dds = eprosima::fastdds::dds;

struct Registry {
  std::mutex mutex;
  std::condition_variable changed;
  uint64_t generation = 0;  // bumped by notify(): a waiter re-checks
  std::set<const Executor*> executors;
  std::set<dds::Publisher*> publishers;
  std::set<dds::Subscriber*> subscribers;
};

Registry& registry() {
  static Registry* r = new Registry();  // never destroyed: executors may outlive static teardown order
  return *r;
}

// With the registry locked: every reader of every registered participant.
bool readers_drained(Registry& r, std::string* busy) {
  for (dds::Subscriber* s : r.subscribers) {
    std::vector<dds::DataReader*> readers;
    s->get_datareaders(readers);
    for (dds::DataReader* reader : readers) {
      if (reader->get_unread_count() == 0) continue;
      if (busy) *busy = "reader of " + reader->get_topicdescription()->get_name();
      return false;
    }
  }
  return true;
}

}  // namespace

void add_executor(const Executor* e) {
  std::lock_guard<std::mutex> lock(registry().mutex);
  registry().executors.insert(e);
}

void remove_executor(const Executor* e) {
  std::lock_guard<std::mutex> lock(registry().mutex);
  registry().executors.erase(e);
}

void add_participant(dds::Publisher* pub, dds::Subscriber* sub) {
  std::lock_guard<std::mutex> lock(registry().mutex);
  registry().publishers.insert(pub);
  registry().subscribers.insert(sub);
}

void remove_participant(dds::Publisher* pub, dds::Subscriber* sub) {
  std::lock_guard<std::mutex> lock(registry().mutex);
  registry().publishers.erase(pub);
  registry().subscribers.erase(sub);
}

void notify() {
  Registry& r = registry();
  {
    std::lock_guard<std::mutex> lock(r.mutex);
    ++r.generation;
  }
  r.changed.notify_all();
}

bool quiescent(std::string* busy) {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  for (const Executor* e : r.executors) {
    if (e->idle()) continue;
    if (busy) *busy = "executor " + e->name();
    return false;
  }
  return readers_drained(r, busy);
}

bool wait_quiescent(std::chrono::nanoseconds timeout, std::string* busy) {
  // A poll bound as well as the wake-ups: a reader's unread sample has no notification of its own
  // (its listener posts a task, which notifies when it is done).
  constexpr auto kPoll = std::chrono::microseconds(500);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  Registry& r = registry();
  int quiet_checks = 0;
  while (true) {
    uint64_t gen = 0;
    {
      std::lock_guard<std::mutex> lock(r.mutex);
      gen = r.generation;
    }
    // Twice: the second check sees what a callback that ended between the two published.
    quiet_checks = quiescent(busy) ? quiet_checks + 1 : 0;
    if (quiet_checks >= 2) return true;
    if (quiet_checks == 1) continue;
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return false;
    std::unique_lock<std::mutex> lock(r.mutex);
    r.changed.wait_until(lock, std::min(deadline, now + kPoll), [&] { return r.generation != gen; });
  }
}

std::string lockstep_problem() {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  for (dds::Publisher* pub : r.publishers) {
    std::vector<dds::DataWriter*> writers;
    pub->get_datawriters(writers);
    for (dds::DataWriter* w : writers) {
      if (w->get_qos().publish_mode().kind == dds::ASYNCHRONOUS_PUBLISH_MODE)
        return "the writer of " + w->get_topic()->get_name() + " publishes asynchronously";
    }
  }
  return {};
}

}  // namespace flexstereo::core::lockstep
