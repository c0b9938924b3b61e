// PairMatcher / EstimateMatcher: which baseline estimate rectifies each pair, and when
// (depth/estimate_matcher.hpp). Stamps and clock in nanoseconds; the payload is the pair's index.
#include <gtest/gtest.h>

#include <vector>

#include "flexstereo/depth/estimate_matcher.hpp"

namespace flexstereo::depth {
namespace {

constexpr int64_t kMs = 1000000;

Pose roll_pose(double roll_rad) { return {Quat(Eigen::AngleAxisd(roll_rad, Vec3::UnitX())), Vec3(0, -3, 0)}; }

struct Decision {
  int pair;
  PairMatch match;
};

struct Fixture : ::testing::Test {
  EstimateMatchOptions opt;  // the component's defaults: 3 s history, 0.1 s gap, 0.5 s wait
  const Pose T_prior = roll_pose(0.5);
  std::vector<Decision> decided;

  void poll(PairMatcher<int>& m, int64_t now_ns) {
    m.poll(now_ns, T_prior, [&](int& pair, const PairMatch& r) { decided.push_back({pair, r}); });
  }
  // Estimates every 5 ms (the filter's 200 Hz) over [from, to], roll proportional to the stamp.
  static void feed(PairMatcher<int>& m, int64_t from_ns, int64_t to_ns) {
    for (int64_t t = from_ns; t <= to_ns; t += 5 * kMs) m.add_estimate(t, roll_pose(1e-9 * double(t)));
  }
};

TEST_F(Fixture, PairBeforeItsEstimateWaitsThenSkips) {
  PairMatcher<int> m(opt);
  feed(m, 0, 100 * kMs);
  m.add_pair(150 * kMs, 0, 7);
  poll(m, 499 * kMs);  // waited 0.499 s < 0.5 s
  EXPECT_TRUE(decided.empty());
  EXPECT_EQ(m.pending(), 1u);
  poll(m, 500 * kMs);
  ASSERT_EQ(decided.size(), 1u);
  EXPECT_EQ(decided[0].pair, 7);
  EXPECT_EQ(decided[0].match.source, PairSource::kSkipped);
  EXPECT_EQ(decided[0].match.lookup, StampLookup::kNotYet);
  EXPECT_EQ(m.skipped(), 1u);
  EXPECT_EQ(m.pending(), 0u);
}

TEST_F(Fixture, PairBeforeItsEstimateWaitsThenFallsBackToThePrior) {
  opt.fallback_to_prior = true;
  PairMatcher<int> m(opt);
  m.add_pair(150 * kMs, 0, 1);  // no estimate at all yet: waits too
  poll(m, 100 * kMs);
  EXPECT_TRUE(decided.empty());
  poll(m, 600 * kMs);
  ASSERT_EQ(decided.size(), 1u);
  EXPECT_EQ(decided[0].match.source, PairSource::kPrior);
  EXPECT_EQ(decided[0].match.lookup, StampLookup::kEmpty);
  EXPECT_EQ(decided[0].match.T_c1_c2.q.coeffs(), T_prior.q.coeffs());
  EXPECT_EQ(m.skipped(), 0u);
}

TEST_F(Fixture, PairWaitingForTheFilterGetsTheEstimateWhenItArrives) {
  PairMatcher<int> m(opt);
  feed(m, 0, 100 * kMs);
  m.add_pair(152 * kMs, 0, 3);
  poll(m, 10 * kMs);
  EXPECT_TRUE(decided.empty());
  feed(m, 105 * kMs, 160 * kMs);
  poll(m, 20 * kMs);
  ASSERT_EQ(decided.size(), 1u);
  EXPECT_EQ(decided[0].match.source, PairSource::kEstimate);
  EXPECT_NEAR(pose_error(roll_pose(0.152), decided[0].match.T_c1_c2).norm(), 0.0, 1e-12);
}

TEST_F(Fixture, PairInsideTheHistoryInterpolatesOrTakesTheEstimateAtItsStamp) {
  PairMatcher<int> m(opt);
  feed(m, 0, 100 * kMs);
  m.add_pair(42500000, 0, 0);  // between the estimates at 40 and 45 ms
  m.add_pair(60 * kMs, 0, 1);  // an estimate's own stamp
  poll(m, 0);
  ASSERT_EQ(decided.size(), 2u);
  EXPECT_EQ(decided[0].match.source, PairSource::kEstimate);
  EXPECT_NEAR(Eigen::AngleAxisd(decided[0].match.T_c1_c2.q).angle(), 0.0425, 1e-12);
  EXPECT_EQ(decided[1].match.T_c1_c2.q.coeffs(), roll_pose(1e-9 * double(60 * kMs)).q.coeffs());  // itself
}

TEST_F(Fixture, GapLargerThanTheMaximumSkipsWithoutWaiting) {
  PairMatcher<int> m(opt);
  m.add_estimate(0, roll_pose(0.0));
  m.add_estimate(200 * kMs, roll_pose(0.2));  // 0.2 s apart > max_estimate_gap_s 0.1
  m.add_pair(100 * kMs, 0, 0);
  poll(m, 0);
  ASSERT_EQ(decided.size(), 1u);
  EXPECT_EQ(decided[0].match.source, PairSource::kSkipped);
  EXPECT_EQ(decided[0].match.lookup, StampLookup::kGap);

  m.matcher().set_fallback_to_prior(true);  // live parameter
  m.add_pair(150 * kMs, 0, 1);
  poll(m, 0);
  ASSERT_EQ(decided.size(), 2u);
  EXPECT_EQ(decided[1].match.source, PairSource::kPrior);
}

TEST_F(Fixture, PairOlderThanTheHistorySkipsWithoutWaiting) {
  opt.history_s = 1.0;
  PairMatcher<int> m(opt);
  feed(m, 0, 3000 * kMs);
  EXPECT_EQ(m.matcher().estimates().oldest().t_ns, 2000 * kMs);  // 1 s kept
  const size_t capacity = m.matcher().estimates().capacity();
  feed(m, 3005 * kMs, 9000 * kMs);
  EXPECT_EQ(m.matcher().estimates().capacity(), capacity);  // preallocated, never grown
  m.add_pair(7500 * kMs, 0, 0);
  m.add_pair(8500 * kMs, 0, 1);
  poll(m, 0);
  ASSERT_EQ(decided.size(), 2u);
  EXPECT_EQ(decided[0].match.source, PairSource::kSkipped);
  EXPECT_EQ(decided[0].match.lookup, StampLookup::kTooOld);
  EXPECT_EQ(decided[1].match.source, PairSource::kEstimate);
}

TEST_F(Fixture, AWaitingPairHoldsLaterOnesAndTheBacklogDropsTheOldest) {
  opt.max_pending = 2;
  PairMatcher<int> m(opt);
  feed(m, 0, 100 * kMs);
  m.add_pair(200 * kMs, 0, 0);  // waits
  m.add_pair(50 * kMs, 0, 1);   // could be decided, but arrived later
  poll(m, 0);
  EXPECT_TRUE(decided.empty());
  m.add_pair(60 * kMs, 0, 2);  // a third: the oldest (0) is dropped
  EXPECT_EQ(m.dropped(), 1u);
  poll(m, 0);
  ASSERT_EQ(decided.size(), 2u);
  EXPECT_EQ(decided[0].pair, 1);
  EXPECT_EQ(decided[1].pair, 2);
}

TEST_F(Fixture, StaleEstimatesAreIgnoredAndOptionsChecked) {
  PairMatcher<int> m(opt);
  EXPECT_TRUE(m.add_estimate(10 * kMs, roll_pose(0.1)));
  EXPECT_FALSE(m.add_estimate(10 * kMs, roll_pose(0.9)));
  EXPECT_FALSE(m.add_estimate(5 * kMs, roll_pose(0.9)));
  EXPECT_EQ(m.matcher().estimates().size(), 1u);
  EXPECT_THROW(m.matcher().set_max_wait_s(-1.0), std::invalid_argument);
  EXPECT_EQ(m.matcher().options().max_wait_s, 0.5);
  m.matcher().set_max_wait_s(0.0);  // no wait: decided at once
  m.add_pair(20 * kMs, 0, 0);
  poll(m, 0);
  ASSERT_EQ(decided.size(), 1u);
  EXPECT_EQ(decided[0].match.lookup, StampLookup::kNotYet);
  EstimateMatchOptions bad = opt;
  bad.max_gap_s = 0.0;
  EXPECT_THROW(EstimateMatcher{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace flexstereo::depth
