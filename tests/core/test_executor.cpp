#include <gtest/gtest.h>

#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <future>
#include <thread>

#include "flexstereo/core/executor.hpp"

using namespace flexstereo::core;
using namespace std::chrono_literals;

TEST(Executor, RunsPostedTasksInOrderOnOneThread) {
  Executor ex("t");
  std::vector<int> order;
  std::promise<void> done;
  std::thread::id first;
  bool same_thread = true;
  for (int i = 0; i < 100; ++i) {
    ex.post([&, i] {
      if (i == 0) first = std::this_thread::get_id();
      same_thread = same_thread && std::this_thread::get_id() == first;
      order.push_back(i);
      if (i == 99) done.set_value();
    });
  }
  ASSERT_EQ(done.get_future().wait_for(5s), std::future_status::ready);
  EXPECT_TRUE(same_thread);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(order[i], i);
}

TEST(Executor, TimerFiresAtItsRate) {
  Executor ex("t");
  std::atomic<int> ticks{0};
  ex.add_timer(10ms, [&] { ++ticks; });
  std::this_thread::sleep_for(205ms);
  ex.stop();
  // 20 ticks expected; a loaded CI machine may delay some, never add any.
  EXPECT_GE(ticks.load(), 8);
  EXPECT_LE(ticks.load(), 21);
}

TEST(Executor, CallbackExceptionIsCountedNotFatal) {
  Executor ex("t");
  std::promise<std::string> msg;
  ex.set_error_handler([&](const std::string& m) { msg.set_value(m); });
  ex.post([] { throw std::runtime_error("boom"); });
  auto f = msg.get_future();
  ASSERT_EQ(f.wait_for(5s), std::future_status::ready);
  EXPECT_EQ(f.get(), "boom");
  std::promise<void> after;
  ex.post([&] { after.set_value(); });
  EXPECT_EQ(after.get_future().wait_for(5s), std::future_status::ready);
  EXPECT_EQ(ex.callback_errors(), 1u);
}

TEST(Executor, NiceLowersOnlyItsOwnThread) {
  Executor ex("t");
  const int caller = getpriority(PRIO_PROCESS, 0);
  ex.set_nice(std::min(19, caller + 7));
  std::promise<int> seen;
  ex.post([&] { seen.set_value(getpriority(PRIO_PROCESS, 0)); });
  auto f = seen.get_future();
  ASSERT_EQ(f.wait_for(5s), std::future_status::ready);
  EXPECT_EQ(f.get(), std::min(19, caller + 7));
  EXPECT_EQ(getpriority(PRIO_PROCESS, 0), caller);  // the caller's thread is untouched
  EXPECT_THROW(ex.set_nice(-1), std::invalid_argument);
  EXPECT_THROW(ex.set_nice(20), std::invalid_argument);
}
