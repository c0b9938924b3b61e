// Pairing policy of the stereo synchronizer: exact and approximate stamps, the tolerance edge,
// out-of-order arrival, late frames, a silent camera (counters, bounded queues).
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "flexstereo/sync/pairing.hpp"

using namespace flexstereo;
using namespace flexstereo::sync;

namespace {
constexpr int64_t kMs = 1000000;

SyncOptions approx(double tol_s, int queue = 8) {
  SyncOptions o;
  o.policy = SyncPolicy::kApproximate;
  o.tolerance_s = tol_s;
  o.queue_size = queue;
  return o;
}
SyncOptions exact(int queue = 8) {
  SyncOptions o;
  o.policy = SyncPolicy::kExact;
  o.queue_size = queue;
  return o;
}
}  // namespace

TEST(StereoPairer, ExactPairsEqualStampsOnly) {
  StereoPairer<int> p(exact());
  EXPECT_FALSE(p.add(Side::kLeft, 100 * kMs, 1));
  EXPECT_FALSE(p.add(Side::kRight, 100 * kMs + 1, 2));  // 1 ns off: no exact pair
  auto pair = p.add(Side::kRight, 100 * kMs, 3);
  ASSERT_TRUE(pair);
  EXPECT_EQ(pair->left.payload, 1);
  EXPECT_EQ(pair->right.payload, 3);
  EXPECT_EQ(pair->left.t_ns, pair->right.t_ns);
  EXPECT_EQ(p.counters().pairs, 1u);
  EXPECT_EQ(p.counters().max_skew_ns, 0);
}

TEST(StereoPairer, ApproximatePairsWithinToleranceAndPicksClosest) {
  StereoPairer<int> p(approx(2e-3));
  EXPECT_FALSE(p.add(Side::kRight, 99 * kMs, 10));
  EXPECT_FALSE(p.add(Side::kRight, 101 * kMs + kMs / 2, 11));
  auto pair = p.add(Side::kLeft, 101 * kMs, 1);  // 99 is 2 ms away, 101.5 is 0.5 ms away
  ASSERT_TRUE(pair);
  EXPECT_EQ(pair->right.payload, 11);
  EXPECT_EQ(p.counters().max_skew_ns, kMs / 2);
  // The 99 ms right frame is older than the pair: it can never pair any more.
  EXPECT_EQ(p.counters().unpaired[1], 1u);
  EXPECT_EQ(p.queued(Side::kRight), 0u);
}

TEST(StereoPairer, ToleranceIsInclusiveAndNotExceeded) {
  StereoPairer<int> p(approx(1e-3));
  EXPECT_FALSE(p.add(Side::kLeft, 0, 1));
  EXPECT_FALSE(p.add(Side::kRight, kMs + 1, 2));  // 1 ms + 1 ns: outside
  auto pair = p.add(Side::kRight, -kMs, 3);         // exactly 1 ms: inside
  ASSERT_TRUE(pair);
  EXPECT_EQ(pair->right.payload, 3);
}

TEST(StereoPairer, OutOfOrderArrivalWithinTheQueueStillPairs) {
  StereoPairer<int> p(approx(1e-3));
  EXPECT_FALSE(p.add(Side::kLeft, 50 * kMs, 2));
  EXPECT_FALSE(p.add(Side::kLeft, 0, 1));  // older frame delivered after a newer one
  auto a = p.add(Side::kRight, 0, 11);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->left.payload, 1);
  auto b = p.add(Side::kRight, 50 * kMs, 12);
  ASSERT_TRUE(b);
  EXPECT_EQ(b->left.payload, 2);
  EXPECT_EQ(p.counters().pairs, 2u);
  EXPECT_EQ(p.counters().unpaired[0] + p.counters().unpaired[1], 0u);
  EXPECT_EQ(p.counters().late[0] + p.counters().late[1], 0u);
}

TEST(StereoPairer, FramesNotNewerThanTheLastPairAreLate) {
  StereoPairer<int> p(approx(1e-3));
  p.add(Side::kLeft, 100 * kMs, 1);
  ASSERT_TRUE(p.add(Side::kRight, 100 * kMs, 2));
  EXPECT_FALSE(p.add(Side::kRight, 50 * kMs, 3));   // older than the pair
  EXPECT_FALSE(p.add(Side::kLeft, 100 * kMs, 4));   // duplicate stamp
  EXPECT_EQ(p.counters().late[1], 1u);
  EXPECT_EQ(p.counters().late[0], 1u);
  EXPECT_EQ(p.queued(Side::kLeft) + p.queued(Side::kRight), 0u);  // late frames are not kept
  // Output stamps strictly increase.
  p.add(Side::kLeft, 150 * kMs, 5);
  auto next = p.add(Side::kRight, 150 * kMs, 6);
  ASSERT_TRUE(next);
  EXPECT_GT(next->left.t_ns, 100 * kMs);
}

TEST(StereoPairer, SilentCameraIsCountedAndMemoryStaysBounded) {
  const int queue = 5;
  StereoPairer<std::vector<uint8_t>> p(approx(1e-3, queue));
  const int n = 1000;
  for (int i = 0; i < n; ++i) {
    EXPECT_FALSE(p.add(Side::kLeft, i * 50 * kMs, std::vector<uint8_t>(1000, 1)));
    EXPECT_LE(p.queued(Side::kLeft), size_t(queue));
  }
  EXPECT_EQ(p.counters().pairs, 0u);
  EXPECT_EQ(p.counters().unpaired[0], uint64_t(n - queue));
  // The right camera comes back: pairing resumes with the newest left frames, older ones are unpaired.
  auto pair = p.add(Side::kRight, (n - 1) * 50 * kMs, {});
  ASSERT_TRUE(pair);
  EXPECT_EQ(p.counters().unpaired[0], uint64_t(n - 1));
  EXPECT_EQ(p.queued(Side::kLeft), 0u);
}

TEST(StereoPairer, DroppedFramesOnBothSidesGiveUnpairedCounts) {
  // 20 Hz cameras, right 0.3 ms behind the left; every 7th left and every 11th right frame is lost.
  StereoPairer<int> p(approx(1e-3));
  const int n = 200;
  uint64_t expect_pairs = 0, lost_left = 0, lost_right = 0;
  for (int i = 0; i < n; ++i) {
    const bool left_ok = i % 7 != 3, right_ok = i % 11 != 5;
    const int64_t t = i * 50 * kMs;
    if (left_ok) p.add(Side::kLeft, t, i);
    if (right_ok) {
      auto pair = p.add(Side::kRight, t + 300000, i);
      if (pair) {
        EXPECT_EQ(pair->left.payload, pair->right.payload);
      }
    }
    expect_pairs += left_ok && right_ok;
    lost_left += !left_ok && right_ok;   // the right frame of a lost left one has no partner
    lost_right += left_ok && !right_ok;
  }
  EXPECT_EQ(p.counters().pairs, expect_pairs);
  // The partnerless frames are counted once the next pair is out (the last one may still be queued).
  EXPECT_EQ(p.counters().unpaired[1] + p.queued(Side::kRight), lost_left);
  EXPECT_EQ(p.counters().unpaired[0] + p.queued(Side::kLeft), lost_right);
  EXPECT_EQ(p.counters().late[0] + p.counters().late[1], 0u);
}

TEST(StereoPairer, JitteredStampsPairOneToOne) {
  // Independent +-0.4 ms jitter on both cameras, tolerance 1 ms, random interleaving of arrivals.
  std::mt19937 rng(7);
  std::uniform_int_distribution<int64_t> jitter(-400000, 400000);
  StereoPairer<int> p(approx(1e-3));
  int pairs_ok = 0;
  for (int i = 0; i < 500; ++i) {
    const int64_t t = i * 33 * kMs;
    const bool right_first = rng() % 2;
    for (int k = 0; k < 2; ++k) {
      const bool right = (k == 0) == right_first;
      auto pair = p.add(right ? Side::kRight : Side::kLeft, t + jitter(rng), i);
      if (pair) pairs_ok += pair->left.payload == pair->right.payload;
    }
  }
  EXPECT_EQ(pairs_ok, 500);
  EXPECT_EQ(p.counters().pairs, 500u);
  EXPECT_LE(p.counters().max_skew_ns, 800000);
}

TEST(SyncOptions, ConfigIsValidated) {
  auto c = ConfigNode::load_string("policy: approximate\ntolerance_s: 0.002\nqueue_size: 4\n", "test");
  const SyncOptions o = SyncOptions::from_config(c);
  EXPECT_EQ(o.policy, SyncPolicy::kApproximate);
  EXPECT_EQ(o.tolerance_ns(), 2000000);
  EXPECT_EQ(o.queue_size, 4);
  EXPECT_EQ(SyncOptions::from_config(ConfigNode::load_string("policy: exact\n", "t")).tolerance_ns(), 0);
  EXPECT_THROW(SyncOptions::from_config(ConfigNode::load_string("policy: nearest\n", "t")), std::exception);
  EXPECT_THROW(SyncOptions::from_config(ConfigNode::load_string("tolerance_s: 0\n", "t")), std::exception);
  EXPECT_THROW(SyncOptions::from_config(ConfigNode::load_string("tolerance_s: -1\n", "t")), std::exception);
  EXPECT_THROW(SyncOptions::from_config(ConfigNode::load_string("queue_size: 0\n", "t")), std::exception);
  try {
    SyncOptions::from_config(ConfigNode::load_string("policy: nearest\n", "sync.yaml"));
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("nearest"), std::string::npos) << e.what();
  }
}
