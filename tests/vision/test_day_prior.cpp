// DayMatchedPrior: covariance matching of the calm-day wing prior from vision's own solutions.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>

#include "flexstereo/vision/day_prior.hpp"

namespace flexstereo::vision {
namespace {

// A correlated calm-day model like the simulator's: roll and z tied by the tip's lever arm.
Mat6 calm_model() {
  Vec6 sigma;
  sigma << 0.01, 0.002, 0.003, 0.002, 0.004, 0.015;
  Mat6 corr = Mat6::Identity();
  corr(0, 5) = corr(5, 0) = -0.95;
  return sigma.asDiagonal() * corr * sigma.asDiagonal();
}

struct Flight {
  std::mt19937 rng{7};
  std::normal_distribution<double> n{0.0, 1.0};
  Vec6 draw(const Mat6& S) {
    Vec6 z;
    for (int i = 0; i < 6; ++i) z(i) = n(rng);
    return S.llt().matrixL() * z;
  }
};

constexpr int64_t kPairNs = 50'000'000;  // 20 Hz

// Feeds `seconds` of solutions whose deviations spread as Sigma_true, each with covariance Sigma_v.
void fly(DayMatchedPrior& day, Flight& f, const Mat6& Sigma_true, const Mat6& Sigma_v, double seconds, int64_t& t) {
  for (int i = 0; i < seconds * 1e9 / kPairNs; ++i, t += kPairNs) day.observe(t, f.draw(Sigma_true + Sigma_v), Sigma_v);
}

TEST(DayMatchedPrior, StaysTheCalmDayOnACalmDay) {
  const Mat6 Sc = calm_model();
  DayMatchedPrior day(Sc, DayMatchOptions{});
  EXPECT_NEAR((day.covariance() - Sc).norm(), 0.0, 1e-12 * Sc.norm());
  Flight f;
  int64_t t = 0;
  std::vector<double> scale;
  for (int s = 0; s < 60; ++s) {
    fly(day, f, Sc, 0.05 * Sc, 1.0, t);
    scale.push_back(day.scale());
  }
  std::sort(scale.begin(), scale.end());
  // Never below the calm day; over a calm minute it stays near it (the faster rise biases it up a little).
  EXPECT_GE(scale.front(), 1.0);
  EXPECT_LT(scale[scale.size() / 2], 2.0);
}

TEST(DayMatchedPrior, WidensToAGustierDayWithinSecondsAndNarrowsAfter) {
  const Mat6 Sc = calm_model();
  DayMatchedPrior day(Sc, DayMatchOptions{});
  Flight f;
  int64_t t = 0;
  fly(day, f, 9.0 * Sc, 0.05 * Sc, 10.0, t);  // three times the calm day's sigma
  EXPECT_GT(day.scale(), 9.0 * 0.6);
  EXPECT_LT(day.scale(), 9.0 * 2.0);
  EXPECT_NEAR((day.covariance() - day.scale() * Sc).norm(), 0.0, 1e-12 * Sc.norm());  // the shape is kept
  fly(day, f, Sc, 0.05 * Sc, 20.0, t);  // calm again
  EXPECT_LT(day.scale(), 3.0);
}

TEST(DayMatchedPrior, OneWrongSolutionWidensByOneStepNotToIt) {
  const Mat6 Sc = calm_model();
  DayMatchedPrior day(Sc, DayMatchOptions{});
  Vec6 wrong = Vec6::Zero();
  wrong(0) = 1.0;  // 100 sigma of roll
  day.observe(0, Vec6::Zero(), 0.05 * Sc);
  day.observe(kPairNs, wrong, 0.05 * Sc);
  // One 20 Hz step moves the average by at most dt / attack of the clipped sample.
  const DayMatchOptions o;
  EXPECT_LT(day.scale(), 1.0 + o.sample_clip * kPairNs * 1e-9 / o.attack_time_s + 1e-9);
  EXPECT_LT(day.scale(), 3.0);
  EXPECT_GT(day.scale(), 1.0);
}

TEST(DayMatchedPrior, IgnoresDirectionsASolutionDoesNotResolveAndStampsAlreadySeen) {
  const Mat6 Sc = calm_model();
  DayMatchedPrior day(Sc, DayMatchOptions{});
  Vec6 far = Vec6::Constant(1.0);
  day.observe(0, Vec6::Zero(), 0.05 * Sc);
  day.observe(kPairNs, far, 1e6 * Sc);  // resolves nothing: no direction moves
  EXPECT_NEAR(day.scale(), 1.0, 1e-6);
  day.observe(2 * kPairNs, Vec6::Zero(), 0.05 * Sc);
  day.observe(2 * kPairNs, far, 0.05 * Sc);  // same stamp: no time has passed
  day.observe(kPairNs, far, 0.05 * Sc);      // older: neither
  EXPECT_NEAR(day.scale(), 1.0, 1e-6);
  Vec6 nan = Vec6::Constant(std::nan(""));
  day.observe(3 * kPairNs, nan, 0.05 * Sc);
  EXPECT_NEAR(day.scale(), 1.0, 1e-6);
  EXPECT_TRUE(day.covariance().allFinite());
}

TEST(DayMatchedPrior, OffKeepsTheCalmDay) {
  const Mat6 Sc = calm_model();
  DayMatchOptions o;
  o.time_s = 0.0;
  DayMatchedPrior day(Sc, o);
  Flight f;
  int64_t t = 0;
  fly(day, f, 25.0 * Sc, 0.05 * Sc, 5.0, t);
  EXPECT_DOUBLE_EQ(day.scale(), 1.0);
}

}  // namespace
}  // namespace flexstereo::vision
