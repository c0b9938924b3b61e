// The evaluation metrics on hand-computable inputs.
#include <gtest/gtest.h>

#include <cmath>

#include "flexstereo/eval/metrics.hpp"
#include "flexstereo/eval/runner.hpp"

namespace flexstereo::eval {
namespace {

TEST(Metrics, RmsePerAxis) {
  std::vector<Vec6> d(2, Vec6::Zero());
  d[0] << 1, 0, 0, 3, 0, 0;
  d[1] << -1, 2, 0, 4, 0, 0;
  const Vec6 r = rmse_per_axis(d);
  EXPECT_DOUBLE_EQ(r[0], 1.0);
  EXPECT_DOUBLE_EQ(r[1], std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(r[3], std::sqrt(12.5));
  EXPECT_THROW(rmse_per_axis({}), std::invalid_argument);
}

TEST(Metrics, PoseErrorsInterpolateTheTruthAtEstimateStamps) {
  const std::vector<StampedPose> truth = {{0, Pose(Quat::Identity(), Vec3(0, -3, 0))},
                                          {100, Pose(exp_so3(Vec3(0.02, 0, 0)), Vec3(0, -3, 0.1))}};
  const std::vector<StampedPose> est = {{-5, Pose()}, {50, Pose(exp_so3(Vec3(0.01, 0, 0)), Vec3(0, -3, 0.05))},
                                        {200, Pose()}};
  const PoseErrorSeries e = pose_errors(truth, est);
  ASSERT_EQ(e.delta.size(), 1u);  // outside the truth range: skipped
  EXPECT_EQ(e.t_ns[0], 50);
  EXPECT_LT(e.delta[0].norm(), 1e-9);
}

TEST(Metrics, FixedBaselineHasUnitMeanSquaredNormalisedError) {
  std::vector<StampedPose> truth;
  for (int i = 0; i < 2000; ++i) {
    const double t = i * 0.01;
    truth.push_back({int64_t(t * 1e9), Pose(exp_so3(Vec3(0.03 * std::sin(9.4 * t), 1e-4 * std::cos(3 * t), 2e-4 * std::sin(7 * t))),
                                            Vec3(3e-4 * std::sin(5 * t), -3 + 3e-3 * std::cos(2 * t), 0.05 * std::sin(9.4 * t)))});
  }
  const Pose T_mu = mean_pose(truth);
  const Vec6 sigma = deviation_sigma(truth, T_mu);
  EXPECT_NEAR(sigma[0], 0.03 / std::sqrt(2.0), 1e-3);
  EXPECT_NEAR(sigma[5], 0.05 / std::sqrt(2.0), 1e-3);
  std::vector<StampedPose> fixed;
  for (const auto& s : truth) fixed.push_back({s.t_ns, T_mu});
  const std::vector<double> e = normalised_errors(pose_errors(truth, fixed).delta, sigma);
  double ms = 0;
  for (double x : e) ms += x * x;
  EXPECT_NEAR(ms / e.size(), 1.0, 0.01);
  // Perfect estimates: zero error.
  EXPECT_NEAR(median(normalised_errors(pose_errors(truth, truth).delta, sigma)), 0.0, 1e-9);
  EXPECT_THROW(normalised_errors(e.empty() ? std::vector<Vec6>{} : std::vector<Vec6>{Vec6::Zero()}, Vec6::Zero()),
               std::invalid_argument);
}

TEST(Metrics, MedianMeanPercentileSkipNaN) {
  EXPECT_DOUBLE_EQ(median({3, 1, NAN, 2}), 2.0);
  EXPECT_DOUBLE_EQ(mean({1, NAN, 3}), 2.0);
  EXPECT_DOUBLE_EQ(percentile({0, 10}, 0.25), 2.5);
  EXPECT_TRUE(std::isnan(median({})));
}

TEST(Metrics, DepthAccuracyAndCompletenessByDefinition) {
  const float n = NAN;
  // D valid at 4 pixels; D̂ misses one of them, has one extra (ignored), errors 1 and 3 and 0.
  const cv::Mat D = (cv::Mat_<float>(1, 6) << 10, 20, 30, 40, n, n);
  const cv::Mat Dh = (cv::Mat_<float>(1, 6) << 11, 23, 30, n, 50, n);
  const DepthComparison c = compare_depth(D, Dh);
  EXPECT_EQ(c.n_ref_valid, 4u);
  EXPECT_EQ(c.n_both_valid, 3u);
  EXPECT_DOUBLE_EQ(c.incomplete, 0.25);
  EXPECT_DOUBLE_EQ(c.dz_rms_m, std::sqrt((1.0 + 9.0) / 3.0));
  EXPECT_DOUBLE_EQ(mean_valid_depth(D), 25.0);
  const DepthComparison none = compare_depth(Dh * 0 + n, Dh);
  EXPECT_TRUE(std::isnan(none.incomplete));
  EXPECT_THROW(compare_depth(D, cv::Mat(1, 5, CV_32FC1)), std::invalid_argument);
}

// A wall at 20 m with a box at 5 m in front of it, seen by a rig with a 1.1 m baseline (f = 50 px): the
// right camera sees the box shifted 11 px left and the wall 2.75 px (splatted to the nearest pixel), so
// the 8 wall columns 32-39 are hidden behind the box, and the 3 leftmost columns fall out of its view.
TEST(Metrics, PixelsThatCanHaveDepthExcludeOcclusionsTheRightViewAndSky) {
  PinholeCamera cam;
  cam.width = 100;
  cam.height = 20;
  cam.fx = cam.fy = 50.0;
  cam.cx = 49.5;
  cam.cy = 9.5;
  cv::Mat rendered(cam.height, cam.width, CV_32FC1, cv::Scalar(20.f));
  rendered(cv::Rect(40, 0, 10, cam.height)).setTo(5.f);
  rendered.row(0).setTo(NAN);  // sky
  const Pose T_c1_c2{Quat::Identity(), Vec3(1.1, 0.0, 0.0)};
  const cv::Mat visible = StereoVisibility(cam, cam).mask(rendered, T_c1_c2, 0.01);
  EXPECT_EQ(cv::countNonZero(visible.row(0)), 0);
  const cv::Mat row = visible.row(5);
  for (int u = 0; u < cam.width; ++u) {
    const bool out_of_view = u < 3, hidden = u >= 32 && u < 40;
    EXPECT_EQ(row.at<uchar>(u) != 0, !out_of_view && !hidden) << "column " << u;
  }
  // An estimate on the box and on every other visible wall column: 1/2 of the wall band, all of the near.
  cv::Mat est(rendered.size(), CV_32FC1, cv::Scalar(NAN));
  rendered(cv::Rect(40, 0, 10, cam.height)).copyTo(est(cv::Rect(40, 0, 10, cam.height)));
  for (int u = 50; u < cam.width; u += 2) est.col(u).setTo(21.f);
  const DepthCoverage c = depth_coverage(rendered, visible, est, {10.0, 15.0});
  ASSERT_EQ(c.can.size(), 3u);
  EXPECT_DOUBLE_EQ(c.coverage(0), 1.0);
  EXPECT_TRUE(std::isnan(c.coverage(1)));
  EXPECT_EQ(c.can[2], size_t(19 * (100 - 3 - 8 - 10)));
  EXPECT_EQ(c.covered[2], size_t(19 * 25));
  EXPECT_NEAR(c.dz_rms_m, std::sqrt(25.0 / 35.0), 1e-9);
  EXPECT_NEAR(c.dz_abs_mean_m, 25.0 / 35.0, 1e-9);  // the box's pixels exact, the wall's 1 m off
  EXPECT_NEAR(c.dz_rel_mean, 25.0 / 35.0 / 20.0, 1e-9);  // ... at 20 m
  EXPECT_THROW(depth_coverage(rendered, visible, est.colRange(0, 10), {10.0, 15.0}), std::invalid_argument);
}

TEST(EvalOptions, ShippedYamlLoadsWithItsDepthParameters) {
  const EvalOptions o = load_eval_options(std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/eval.yaml");
  EXPECT_EQ(o.frames_step, 10);
  EXPECT_EQ(o.depth.matcher.num_disparities, 128);
  EXPECT_EQ(o.depth_configs.size(), 4u);
  const ConfigNode bad = ConfigNode::from_node(YAML::Load("{depth_configs: [fixed, magic]}"), "inline.yaml");
  EXPECT_THROW(EvalOptions::from_config(bad), ConfigError);
}

}  // namespace
}  // namespace flexstereo::eval
