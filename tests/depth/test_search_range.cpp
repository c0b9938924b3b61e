// Which disparities the depth stage searches and keeps: blocks at the edge of a camera's view, and the
// adaptive range (a coarse pass over the whole range, the full-resolution pass only as far as the scene).
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "flexstereo/depth/stereo_depth.hpp"
#include "synthetic_scene.hpp"

namespace flexstereo::depth {
namespace {

using namespace test;  // the synthetic scenes

DepthOptions search_options(DisparitySearch mode) {
  DepthOptions o = small_scene_options();
  o.matcher.match_left_border = true;
  o.search.mode = mode;
  return o;
}

const cv::Mat& far_texture() {
  static const cv::Mat t = make_texture(2400, 1800, 5);
  return t;
}

const Pose kHalfMetreBaseline(Quat::Identity(), Vec3(0.5, 0, 0));  // f b = 200 px m

// Share of the pixels valid in both where the two depth maps agree to 1e-4 (relative).
double share_agreeing(const cv::Mat& a, const cv::Mat& b, int* both_out = nullptr) {
  int both = 0, same = 0;
  for (int v = 0; v < a.rows; ++v) {
    for (int u = 0; u < a.cols; ++u) {
      const float x = a.at<float>(v, u), y = b.at<float>(v, u);
      if (std::isnan(x) || std::isnan(y)) continue;
      ++both;
      same += std::abs(x - y) <= 1e-4f * x;
    }
  }
  if (both_out) *both_out = both;
  return both ? double(same) / both : 0.0;
}

// Camera 2 turned by 8° about the vertical with 1° of relative roll: the rectification turns each image
// by about 4°, so the left rectified image has a slanted black band on its left (65 columns wide) and
// the right one hardly any there. The step
// from that band to the image matched the padding's step in the right image (d ≈ the band's width,
// three times the plane's disparity here): no block that reaches outside a view may give a disparity.
TEST(ViewEdges, BlackBorderStepsAreNeverMatched) {
  const StereoRig rig = small_rig();
  const Quat toe(Eigen::AngleAxisd(-8.0 * M_PI / 180.0, Vec3::UnitY()) * Eigen::AngleAxisd(M_PI / 180.0, Vec3::UnitZ()));
  const Pose T_c1_c2(toe, Vec3(0.5, 0, 0));
  const double Z = 20.0;
  const cv::Mat left = render_plane(far_texture(), 0.01, Z, rig.cam1, Pose());
  const cv::Mat right = render_plane(far_texture(), 0.01, Z, rig.cam2, T_c1_c2);
  for (const DisparitySearch mode : {DisparitySearch::kFull, DisparitySearch::kAdaptive}) {
    DepthOptions o = search_options(mode);
    o.rectify_alpha = 1.0;  // keep the whole view: wide black bands
    const DepthFrame f = StereoDepth(rig, o).process(left, right, T_c1_c2);
    ASSERT_TRUE(f.ok()) << f.message;
    EXPECT_GT(f.search.view_edge_rejected, 0u);
    const DepthStats s = stats(f.depth_m, Z);
    EXPECT_GT(s.valid_fraction, 0.3);
    EXPECT_LT(s.max_rel_err, 0.2) << "a block on a view's edge gave a phantom depth";  // 86 % without the rule
  }
}

// A far plane (d = 10 px of 64): the coarse pass finds it, the full-resolution pass searches the minimum
// range, and the depth is full mode's.
TEST(AdaptiveSearch, FarPlaneSearchesOnlyItsDisparities) {
  const StereoRig rig = small_rig();
  const double Z = 20.0;
  const cv::Mat left = render_plane(far_texture(), 0.01, Z, rig.cam1, Pose());
  const cv::Mat right = render_plane(far_texture(), 0.01, Z, rig.cam2, kHalfMetreBaseline);
  const DepthFrame full = StereoDepth(rig, search_options(DisparitySearch::kFull)).process(left, right, kHalfMetreBaseline);
  const DepthOptions o = search_options(DisparitySearch::kAdaptive);
  const DepthFrame ad = StereoDepth(rig, o).process(left, right, kHalfMetreBaseline);
  ASSERT_TRUE(full.ok() && ad.ok());
  EXPECT_EQ(full.search.searched_disparities, 64);
  EXPECT_EQ(ad.search.searched_disparities, o.search.min_range_px);
  EXPECT_GE(ad.search.coarse_max_px, 10);  // the upper edge of the coarse pixel holding the support
  EXPECT_LE(ad.search.coarse_max_px, 10 + 2 * o.search.coarse_scale);
  EXPECT_FLOAT_EQ(ad.disparity_info.max_disparity, float(o.search.min_range_px - 1));
  const DepthStats sf = stats(full.depth_m, Z), sa = stats(ad.depth_m, Z);
  EXPECT_GT(sa.valid_fraction, 0.98 * sf.valid_fraction);
  EXPECT_LT(sa.mean_rel_err, 0.01);
  EXPECT_GT(share_agreeing(full.depth_m, ad.depth_m), 0.99);
}

// A near obstacle (d = 50 px) in front of the far plane: the coarse pass sees it, the range covers it,
// and no pixel of it is placed far.
TEST(AdaptiveSearch, NearObstacleWidensTheRange) {
  const StereoRig rig = small_rig();
  const double Z_far = 16.0, Z_near = 4.0;
  cv::Mat near_mask;
  const cv::Mat left = near_patch_scene(rig.cam1, Pose(), Z_far, Z_near, &near_mask);
  const cv::Mat right = near_patch_scene(rig.cam2, kHalfMetreBaseline, Z_far, Z_near, nullptr);
  const DepthOptions o = search_options(DisparitySearch::kAdaptive);
  const DepthFrame f = StereoDepth(rig, o).process(left, right, kHalfMetreBaseline);
  ASSERT_TRUE(f.ok());
  EXPECT_GE(f.search.coarse_max_px, 50 - o.search.coarse_scale);
  EXPECT_EQ(f.search.searched_disparities, 64);
  cv::Mat interior;
  cv::erode(near_mask, interior, cv::Mat(), cv::Point(-1, -1), o.matcher.block_size);
  const PatchScore p = score_patch(f.depth_m, interior, Z_near, 0.02);  // full resolution
  ASSERT_GT(p.n, 200);
  EXPECT_GT(double(p.close) / p.n, 0.5);
  EXPECT_EQ(p.too_far, 0);
}

// When the range chosen is the whole range, the result is full mode's bit for bit (the padded buffers
// are the same, only viewed differently).
TEST(AdaptiveSearch, WholeRangeIsFullMode) {
  const StereoRig rig = small_rig();
  const double Z = 3.6;  // d = 55.6 px: + margin beyond 48
  const cv::Mat left = render_plane(far_texture(), 0.002, Z, rig.cam1, Pose());
  const cv::Mat right = render_plane(far_texture(), 0.002, Z, rig.cam2, kHalfMetreBaseline);
  const DepthFrame full = StereoDepth(rig, search_options(DisparitySearch::kFull)).process(left, right, kHalfMetreBaseline);
  const DepthFrame ad = StereoDepth(rig, search_options(DisparitySearch::kAdaptive)).process(left, right, kHalfMetreBaseline);
  ASSERT_TRUE(full.ok() && ad.ok());
  EXPECT_EQ(ad.search.searched_disparities, 64);
  EXPECT_EQ(cv::countNonZero(full.disparity_px != ad.disparity_px), 0);
}

// A range that ends in the scene's last disparity (the coarse pass told to need more support than it
// has, the matcher's own filters off): BM puts those pixels on the range's upper edge, where it has no
// sub-pixel estimate and the true minimum may lie beyond; they are dropped, never kept short.
TEST(AdaptiveSearch, RangeEdgeMinimaAreDropped) {
  const StereoRig rig = small_rig();
  const double Z = 6.4;  // d = 31.25 px, in the last disparity of the minimum range of 32
  const cv::Mat left = render_plane(far_texture(), 0.002, Z, rig.cam1, Pose());
  const cv::Mat right = render_plane(far_texture(), 0.002, Z, rig.cam2, kHalfMetreBaseline);
  DepthOptions o = search_options(DisparitySearch::kAdaptive);
  o.search.coarse_min_pixels = 1 << 20;
  o.matcher.uniqueness_ratio = 0;
  o.matcher.disp12_max_diff = -1;
  const DepthFrame f = StereoDepth(rig, o).process(left, right, kHalfMetreBaseline);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f.search.coarse_max_px, -1);
  EXPECT_EQ(f.search.searched_disparities, 32);
  EXPECT_GT(f.search.range_edge_rejected, size_t(0.3 * f.disparity_px.total()));
  double lo = 0, hi = 0;
  cv::minMaxLoc(f.disparity_px, &lo, &hi);
  EXPECT_LT(hi, 31.0);
}

TEST(AdaptiveSearch, TexturelessIsNaN) {
  const StereoRig rig = small_rig();
  const cv::Mat flat(rig.cam1.height, rig.cam1.width, CV_8UC1, cv::Scalar(90));
  const DepthOptions o = search_options(DisparitySearch::kAdaptive);
  const DepthFrame f = StereoDepth(rig, o).process(flat, flat, kHalfMetreBaseline);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(cv::countNonZero(f.depth_m == f.depth_m), 0);
  EXPECT_EQ(f.search.searched_disparities, o.search.min_range_px);
}

TEST(DepthOptions, AdaptiveIsValidated) {
  const auto rejects = [](auto change) {
    DepthOptions o = search_options(DisparitySearch::kAdaptive);
    change(o.search);
    EXPECT_THROW(o.validate(), std::invalid_argument);
  };
  EXPECT_NO_THROW(search_options(DisparitySearch::kAdaptive).validate());
  rejects([](SearchOptions& s) { s.coarse_scale = 1; });
  rejects([](SearchOptions& s) { s.coarse_window_size = 6; });
  rejects([](SearchOptions& s) { s.coarse_min_pixels = 0; });
  rejects([](SearchOptions& s) { s.range_margin_px = -1; });
  rejects([](SearchOptions& s) { s.min_range_px = 24; });
  // A coarse image smaller than its block (320x240 / 16 = 20x15 px against 17): refused at construction.
  DepthOptions o = search_options(DisparitySearch::kAdaptive);
  o.search.coarse_scale = 16;
  o.search.coarse_window_size = 17;
  EXPECT_THROW(StereoDepth(small_rig(), o), std::invalid_argument);
  o.search.coarse_window_size = 7;
  StereoDepth stage(small_rig(), o);
  const cv::Mat plane = render_plane(far_texture(), 0.01, 20.0, small_rig().cam1, Pose());
  EXPECT_TRUE(stage.process(plane, plane, kHalfMetreBaseline).ok());
}

}  // namespace
}  // namespace flexstereo::depth
