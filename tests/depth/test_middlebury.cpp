// The depth stage on Middlebury teddy/cones: sensible bad-pixel rate and density, equal to bare OpenCV.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "flexstereo/depth/middlebury.hpp"

namespace flexstereo::depth {
namespace {

TEST(Middlebury, DepthStageMatchesBareOpenCvAndGroundTruth) {
  const std::string root = std::string(FLEXSTEREO_SHARED_DIR) + "/data/middlebury";
  if (!std::filesystem::exists(root + "/teddy/im2.png")) GTEST_SKIP() << "no Middlebury data at " << root;
  for (const char* scene : {"teddy", "cones"}) {
    const MiddleburyResult r = evaluate_middlebury_scene(root + "/" + scene, middlebury_default_options());
    SCOPED_TRACE(scene);
    std::printf("%s: ours bad %.2f %% dense %.2f %% | bare bad %.2f %% dense %.2f %%\n", scene,
                100 * r.ours.bad_rate, 100 * r.ours.density, 100 * r.bare.bad_rate, 100 * r.bare.density);
    EXPECT_GT(r.ours.n_gt, 100000u);
    EXPECT_GT(r.ours.density, 0.5);
    EXPECT_LT(r.ours.bad_rate, 0.1);
    // Identity rectification: our pipeline must not lose anything against the bare matcher.
    EXPECT_NEAR(r.ours.bad_rate, r.bare.bad_rate, 0.005);
    EXPECT_NEAR(r.ours.density, r.bare.density, 0.005);
    EXPECT_LT(r.depth_disparity_consistency_px, 1e-3);
  }
}

TEST(Middlebury, ScoreCountsByDefinition) {
  cv::Mat gt = (cv::Mat_<float>(1, 4) << 10, 20, 0, 30);
  cv::Mat d = (cv::Mat_<float>(1, 4) << 10.5, 22, 5, -1);
  const DisparityScore s = score_disparity(d, gt, 0.f, 1.0);
  EXPECT_EQ(s.n_gt, 3u);
  EXPECT_EQ(s.n_valid, 2u);
  EXPECT_EQ(s.n_bad, 1u);
  EXPECT_DOUBLE_EQ(s.bad_rate, 0.5);
  EXPECT_DOUBLE_EQ(s.density, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.bad_rate_all, 2.0 / 3.0);
}

}  // namespace
}  // namespace flexstereo::depth
