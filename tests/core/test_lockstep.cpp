// Lockstep replay's quiescence over real intra-process DDS, and the subscriptions' one-sample-per-task
// fairness that keeps two backlogged topics interleaved.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <thread>
#include <vector>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/lockstep.hpp"
#include "flexstereo/core/messages.hpp"
#include "dds_participant.hpp"

using namespace flexstereo;
using namespace std::chrono_literals;

namespace {


msg::Imu imu_at(int64_t t_ns) {
  msg::Imu m;
  m.header().stamp(msg::to_time(t_ns));
  return m;
}

}  // namespace

// A chain source -> slow stage -> sink in one process: after each sample, wait_quiescent() returns only
// once the sink has what the slow stage made of it; while the stage works, the process is not quiescent.
TEST(Lockstep, QuiescentOnlyWhenEveryConsequenceOfASampleIsHandled) {
  auto participant = test::test_participant(test::test_domain(100, 100), "lockstep_test");
  core::Context source("source", "/lockstep_test", participant, ConfigNode());
  core::Context stage("stage", "/lockstep_test", participant, ConfigNode());
  core::Context sink("sink", "/lockstep_test", participant, ConfigNode());
  auto out = stage.create_publisher<msg::Imu>("out", "state");
  std::atomic<bool> in_stage{false};
  auto stage_sub = stage.create_subscription<msg::Imu>("in", "sensor", [&](const msg::Imu& m, const core::MessageInfo&) {
    in_stage = true;
    std::this_thread::sleep_for(20ms);  // a stage that takes its time
    out->publish(m);
    in_stage = false;
  });
  std::atomic<int> received{0};
  auto sink_sub = sink.create_subscription<msg::Imu>("out", "state", [&](const msg::Imu&, const core::MessageInfo&) {
    std::this_thread::sleep_for(5ms);
    ++received;
  });
  auto in = source.create_publisher<msg::Imu>("in", "sensor");
  ASSERT_TRUE(in->wait_for_matched(1, 5s));
  ASSERT_TRUE(out->wait_for_matched(1, 5s));
  EXPECT_EQ(core::lockstep::lockstep_problem(), "") << "every shipped writer profile publishes synchronously";
  ASSERT_TRUE(core::lockstep::wait_quiescent(5s));
  for (int i = 1; i <= 10; ++i) {
    ASSERT_TRUE(in->publish(imu_at(i)));
    std::string busy;
    EXPECT_FALSE(core::lockstep::quiescent(&busy)) << "the sample is queued or running";
    EXPECT_FALSE(busy.empty());
    ASSERT_TRUE(core::lockstep::wait_quiescent(5s, &busy)) << busy;
    EXPECT_EQ(received.load(), i) << "quiescent before the sink had sample " << i;
    EXPECT_FALSE(in_stage.load());
  }
}

TEST(Lockstep, TimeoutNamesWhatIsStillBusy) {
  auto participant = test::test_participant(test::test_domain(100, 100), "lockstep_busy");
  core::Context ctx("stuck", "/lockstep_test", participant, ConfigNode());
  std::atomic<bool> release{false};
  ctx.executor().post([&] {
    while (!release) std::this_thread::sleep_for(1ms);
  });
  std::string busy;
  EXPECT_FALSE(core::lockstep::wait_quiescent(50ms, &busy));
  EXPECT_NE(busy.find("stuck"), std::string::npos) << busy;
  release = true;
  EXPECT_TRUE(core::lockstep::wait_quiescent(5s, &busy)) << busy;
}

// Two topics backlogged while their component's executor was held up are handled interleaved in
// arrival order, not one topic's whole burst first (what the filter's two-IMU merge relies on).
TEST(Lockstep, BackloggedTopicsAreHandledInterleaved) {
  auto participant = test::test_participant(test::test_domain(100, 100), "fairness_test");
  core::Context source("source", "/fair_test", participant, ConfigNode());
  core::Context filter("filter", "/fair_test", participant, ConfigNode());
  std::mutex m;
  std::vector<int> order;  // +t for imu1, -t for imu2
  auto s1 = filter.create_subscription<msg::Imu>("imu1", "sensor", [&](const msg::Imu& x, const core::MessageInfo&) {
    std::lock_guard<std::mutex> l(m);
    order.push_back(static_cast<int>(msg::to_ns(x.header().stamp())));
  });
  auto s2 = filter.create_subscription<msg::Imu>("imu2", "sensor", [&](const msg::Imu& x, const core::MessageInfo&) {
    std::lock_guard<std::mutex> l(m);
    order.push_back(-static_cast<int>(msg::to_ns(x.header().stamp())));
  });
  auto p1 = source.create_publisher<msg::Imu>("imu1", "sensor");
  auto p2 = source.create_publisher<msg::Imu>("imu2", "sensor");
  ASSERT_TRUE(p1->wait_for_matched(1, 5s));
  ASSERT_TRUE(p2->wait_for_matched(1, 5s));
  std::atomic<bool> release{false};
  filter.executor().post([&] {  // the executor held up while both topics fill
    while (!release) std::this_thread::sleep_for(1ms);
  });
  constexpr int kN = 20;
  for (int t = 1; t <= kN; ++t) {
    p1->publish(imu_at(t));
    p2->publish(imu_at(t));
  }
  release = true;
  ASSERT_TRUE(core::lockstep::wait_quiescent(5s));
  std::lock_guard<std::mutex> l(m);
  ASSERT_EQ(order.size(), 2u * kN);
  // Each topic in order, and neither ever more than one sample ahead of the other.
  int seen1 = 0, seen2 = 0;
  for (int v : order) {
    (v > 0 ? seen1 : seen2)++;
    EXPECT_EQ(v > 0 ? v : -v, v > 0 ? seen1 : seen2);
    EXPECT_LE(std::abs(seen1 - seen2), 1) << "one topic's burst ran ahead";
  }
}
