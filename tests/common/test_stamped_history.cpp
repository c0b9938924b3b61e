// StampedHistory and bracket_stamp: the one "value at a stamp" rule (common/stamped_history.hpp).
#include <gtest/gtest.h>

#include <cmath>

#include "flexstereo/common/stamped_history.hpp"

namespace flexstereo {
namespace {

constexpr int64_t kMs = 1000000;

Pose yaw_pose(double yaw_rad, const Vec3& p) { return {Quat(Eigen::AngleAxisd(yaw_rad, Vec3::UnitZ())), p}; }

TEST(StampedHistory, ExactStampReturnsTheSampleItself) {
  StampedHistory<Pose> h(8);
  const Pose a = yaw_pose(0.1, {1, 2, 3}), b = yaw_pose(0.3, {2, 2, 3});
  ASSERT_TRUE(h.push(10 * kMs, a));
  ASSERT_TRUE(h.push(20 * kMs, b));
  for (const auto& [t, T] : {std::pair{10 * kMs, a}, std::pair{20 * kMs, b}}) {
    const StampBracket br = h.bracket(t);
    EXPECT_TRUE(br.exact());
    EXPECT_EQ(br.s, 0.0);
    const AtStamp<Pose> at = h.at(t);
    ASSERT_TRUE(at.ok());
    EXPECT_EQ(at.value.q.coeffs(), T.q.coeffs());  // bit for bit
    EXPECT_EQ(at.value.p, T.p);
  }
}

TEST(StampedHistory, MidpointSlerpsTheRotationAndInterpolatesThePosition) {
  StampedHistory<Pose> h(8);
  // 0.2 rad -> 0.6 rad about z: the midpoint is 0.4 rad about z (slerp), the position the mean.
  h.push(0, yaw_pose(0.2, {0, -3, 0}));
  h.push(10 * kMs, yaw_pose(0.6, {0.02, -3, 0.04}));
  const AtStamp<Pose> at = h.at(5 * kMs);
  ASSERT_TRUE(at.ok());
  EXPECT_NEAR(pose_error(yaw_pose(0.4, {0.01, -3, 0.02}), at.value).norm(), 0.0, 1e-12);
  // A quarter of the way: 0.3 rad.
  const AtStamp<Pose> q = h.at(2500000);
  ASSERT_TRUE(q.ok());
  EXPECT_NEAR(Eigen::AngleAxisd(q.value.q).angle(), 0.3, 1e-12);
  EXPECT_NEAR(q.value.p.x(), 0.005, 1e-15);
}

TEST(StampedHistory, SaysWhyThereIsNoAnswer) {
  StampedHistory<Pose> h(8);
  EXPECT_EQ(h.at(0).status, StampLookup::kEmpty);
  h.push(100 * kMs, Pose());
  h.push(110 * kMs, Pose());
  h.push(200 * kMs, Pose());
  EXPECT_EQ(h.bracket(201 * kMs).status, StampLookup::kNotYet);
  EXPECT_EQ(h.bracket(99 * kMs).status, StampLookup::kTooOld);
  EXPECT_EQ(h.bracket(105 * kMs).status, StampLookup::kOk);
  // 110 -> 200 ms is a 90 ms gap: beyond a 50 ms limit, inside a 90 ms one.
  const StampBracket gap = h.bracket(150 * kMs, 50 * kMs);
  EXPECT_EQ(gap.status, StampLookup::kGap);
  EXPECT_EQ(gap.before, 1u);
  EXPECT_EQ(gap.after, 2u);
  EXPECT_FALSE(h.at(150 * kMs, 50 * kMs).ok());
  EXPECT_EQ(h.bracket(150 * kMs, 90 * kMs).status, StampLookup::kOk);
  // An exact stamp after a gap is the sample itself: no pair to bracket, so no gap.
  EXPECT_TRUE(h.bracket(200 * kMs, 50 * kMs).exact());
  EXPECT_STREQ(to_string(StampLookup::kNotYet), "not yet");
}

TEST(StampedHistory, NonIncreasingPushIsRefusedAndChangesNothing) {
  StampedHistory<Pose> h(4);
  const Pose a = yaw_pose(0.1, {1, 0, 0});
  ASSERT_TRUE(h.push(10 * kMs, a));
  EXPECT_FALSE(h.push(10 * kMs, yaw_pose(0.5, {9, 9, 9})));  // duplicate stamp
  EXPECT_FALSE(h.push(5 * kMs, yaw_pose(0.5, {9, 9, 9})));   // older
  EXPECT_EQ(h.size(), 1u);
  EXPECT_EQ(h.newest().value.p, a.p);
}

TEST(StampedHistory, BoundedByCapacityAndBySpanWithoutAllocating) {
  StampedHistory<Pose> by_count(3);
  for (int k = 0; k < 10; ++k) by_count.push(k * kMs, yaw_pose(0.0, {double(k), 0, 0}));
  EXPECT_EQ(by_count.size(), 3u);
  EXPECT_EQ(by_count.oldest().t_ns, 7 * kMs);
  EXPECT_EQ(by_count.newest().t_ns, 9 * kMs);
  EXPECT_EQ(by_count.bracket(6 * kMs).status, StampLookup::kTooOld);
  EXPECT_EQ(by_count.at(8 * kMs).value.p.x(), 8.0);

  // 100 ms span at 10 ms steps: 11 samples kept; the ring is never re-sized and never moves.
  StampedHistory<Pose> by_span(64, 100 * kMs);
  for (int k = 0; k < 1000; ++k) by_span.push(k * 10 * kMs, Pose());
  EXPECT_EQ(by_span.size(), 11u);
  EXPECT_EQ(by_span.newest().t_ns - by_span.oldest().t_ns, 100 * kMs);
  EXPECT_EQ(by_span.capacity(), 64u);  // the preallocated ring, never re-sized by a push

  // The newest sample stays however far it is from the previous one.
  by_span.push(int64_t(1e12), Pose());
  EXPECT_EQ(by_span.size(), 1u);
  by_span.clear();
  EXPECT_TRUE(by_span.empty());
  EXPECT_THROW(StampedHistory<Pose>(0), std::invalid_argument);
}

TEST(BracketStamp, EqualStampsResolveToTheLastSampleAtThatStamp) {
  const std::vector<int64_t> t = {0, 10, 10, 20, 20, 30};
  auto at = [&](size_t i) { return t[i]; };
  const StampBracket b10 = bracket_stamp(t.size(), 10, kNoGapLimit, at);
  EXPECT_TRUE(b10.exact());
  EXPECT_EQ(b10.before, 2u);
  const StampBracket b15 = bracket_stamp(t.size(), 15, kNoGapLimit, at);
  EXPECT_EQ(b15.before, 2u);
  EXPECT_EQ(b15.after, 3u);
  EXPECT_DOUBLE_EQ(b15.s, 0.5);
  EXPECT_EQ(bracket_stamp(t.size(), 30, kNoGapLimit, at).before, 5u);
  EXPECT_EQ(bracket_stamp(1, 0, kNoGapLimit, at).status, StampLookup::kOk);
}

TEST(WindowNs, SecondsToNanosecondWindows) {
  EXPECT_EQ(window_ns(0.1), 100 * kMs);
  EXPECT_EQ(window_ns(3.0), 3000 * kMs);
  EXPECT_EQ(window_ns(INFINITY), kNoGapLimit);
  EXPECT_EQ(window_ns(1e12), kNoGapLimit);
}

}  // namespace
}  // namespace flexstereo
