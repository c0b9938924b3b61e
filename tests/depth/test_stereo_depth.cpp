// StereoDepth on exactly rendered planes: metric depth, pose-aware rectification, invalid handling.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "flexstereo/depth/stamp_decimator.hpp"
#include "flexstereo/depth/stereo_depth.hpp"
#include "synthetic_scene.hpp"

namespace flexstereo::depth {
namespace {

using test::DepthStats;
using test::make_texture;
using test::near_patch_scene;
using test::render_plane;
using test::small_rig;
using test::stats;

DepthOptions test_options() {
  DepthOptions o = test::small_scene_options();
  o.output_point_cloud = true;
  o.output_preview = true;
  return o;
}

const cv::Mat& texture() {
  static const cv::Mat t = make_texture(1600, 1200);
  return t;
}

/// The small rig with camera 2 0.5 m to the right, and both views of the textured plane at depth Z.
struct PlanePair {
  StereoRig rig;
  Pose T_c1_c2;
  cv::Mat left, right;
};
PlanePair plane_pair(double Z) {
  PlanePair p{small_rig(), Pose(Quat::Identity(), Vec3(0.5, 0, 0)), {}, {}};
  p.left = render_plane(texture(), 0.005, Z, p.rig.cam1, Pose());
  p.right = render_plane(texture(), 0.005, Z, p.rig.cam2, p.T_c1_c2);
  return p;
}

TEST(StereoDepth, RectifiedShiftedPlaneGivesMetricDepth) {
  const double Z = 8.0;                                     // d = f b / Z = 25 px
  const auto [rig, T_c1_c2, left, right] = plane_pair(Z);
  StereoDepth stage(rig, test_options());
  const DepthFrame f = stage.process(left, right, T_c1_c2);
  ASSERT_TRUE(f.ok()) << f.message;
  const DepthStats s = stats(f.depth_m, Z);
  EXPECT_GT(s.valid_fraction, 0.5);
  EXPECT_LT(s.mean_rel_err, 0.01);
  EXPECT_EQ(s.zeros_or_negative, 0);
  EXPECT_NEAR(f.disparity_info.t, 0.5, 1e-9);
  EXPECT_FLOAT_EQ(f.disparity_info.delta_d, 1.f / 16.f);
  ASSERT_TRUE(f.obstacle.valid);
  EXPECT_NEAR(f.obstacle.nearest_depth_m, Z, 0.02 * Z);
  EXPECT_NEAR(f.obstacle.median_depth_m, Z, 0.01 * Z);
  EXPECT_LT(std::abs(f.obstacle.azimuth_rad), 0.5);
  // Point cloud: z equals the depth image, x/y back-projected through the left intrinsics.
  const int u = 200, v = 120;
  const float z = f.depth_m.at<float>(v, u);
  ASSERT_TRUE(std::isfinite(z));
  const cv::Vec3f p = f.points_c1.at<cv::Vec3f>(v, u);
  EXPECT_FLOAT_EQ(p[2], z);
  EXPECT_NEAR(p[0], (u - rig.cam1.cx) / rig.cam1.fx * z, 1e-4);
  EXPECT_EQ(f.preview_bgr.type(), CV_8UC3);
}

TEST(StereoDepth, DisparitiesBelowTheOutputLimitHaveNoDepth) {
  const double Z = 8.0;  // d = 25 px
  const auto [rig, T_c1_c2, left, right] = plane_pair(Z);
  DepthOptions o = test_options();
  StereoDepth all(rig, o);
  const DepthFrame f_all = all.process(left, right, T_c1_c2);
  o.min_output_disparity_px = 24.0;  // below the plane's 25 px: nothing changes
  StereoDepth below(rig, o);
  const DepthFrame f_below = below.process(left, right, T_c1_c2);
  o.min_output_disparity_px = 26.5;  // above it: no depth, no disparity, no obstacle
  StereoDepth above(rig, o);
  const DepthFrame f_above = above.process(left, right, T_c1_c2);
  ASSERT_TRUE(f_all.ok() && f_below.ok() && f_above.ok());
  EXPECT_GT(stats(f_all.depth_m, Z).valid_fraction, 0.5);
  EXPECT_EQ(f_all.search.below_min_output, 0u);
  EXPECT_DOUBLE_EQ(stats(f_below.depth_m, Z).valid_fraction, stats(f_all.depth_m, Z).valid_fraction);
  EXPECT_EQ(f_below.search.below_min_output, 0u);
  EXPECT_FLOAT_EQ(f_below.disparity_info.min_disparity, 24.f);  // what a ROS reader checks validity against
  EXPECT_EQ(stats(f_above.depth_m, Z).valid_fraction, 0.0);
  EXPECT_GT(f_above.search.below_min_output, size_t(0.5 * left.total()));
  EXPECT_EQ(cv::countNonZero(f_above.disparity_px >= f_above.disparity_info.min_disparity), 0);
  EXPECT_FALSE(f_above.obstacle.valid);
  o.min_output_disparity_px = -1.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.min_output_disparity_px = o.matcher.min_disparity + o.matcher.num_disparities;  // nothing could pass
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(StereoDepth, WarmUpRunsTheWholeStageAtTheGivenSize) {
  DepthOptions o = test_options();
  o.search.row_binning = 2;
  const cv::Size size(640, 360);
  double ms = -1.0;
  const DepthFrame f = warm_up(o, size, &ms);
  ASSERT_TRUE(f.ok()) << f.message;
  EXPECT_GT(ms, 0.0);
  EXPECT_EQ(f.depth_m.size(), size);
  // The synthetic pair is 8 px apart on the paper's 3 m rig, f scaled with the width: real depth, so the
  // speckle filter, the lookup and the summary ran as on a real pair.
  const double Z = 500.0 * size.width / 720.0 * 3.0 / 8.0;
  const DepthStats s = stats(f.depth_m, Z);
  EXPECT_GT(s.valid_fraction, 0.5);
  EXPECT_LT(s.mean_rel_err, 0.05);  // 0.4 px at 8 px: block matching on noise, not a measurement
  ASSERT_TRUE(f.obstacle.valid);
  EXPECT_NEAR(f.obstacle.median_depth_m, Z, 0.01 * Z);
  EXPECT_THROW(warm_up(o, cv::Size(1, 360)), std::invalid_argument);
}

TEST(StereoDepth, MatcherThresholdsChangeBetweenFrames) {
  const StereoRig rig = small_rig();
  const Pose T_c1_c2(Quat::Identity(), Vec3(0.5, 0, 0));
  const cv::Mat left = render_plane(texture(), 0.005, 8.0, rig.cam1, Pose());
  const cv::Mat right = render_plane(texture(), 0.005, 8.0, rig.cam2, T_c1_c2);
  StereoDepth stage(rig, test_options());
  const double before = stats(stage.process(left, right, T_c1_c2).depth_m, 8.0).valid_fraction;
  MatcherOptions m = stage.options().matcher;
  m.texture_threshold = 100000;  // no block has that much texture: nothing is matched
  stage.set_matcher_thresholds(m);
  EXPECT_EQ(stage.options().matcher.texture_threshold, 100000);
  EXPECT_LT(stats(stage.process(left, right, T_c1_c2).depth_m, 8.0).valid_fraction, 0.1 * before);
  m.texture_threshold = test_options().matcher.texture_threshold;
  stage.set_matcher_thresholds(m);
  EXPECT_NEAR(stats(stage.process(left, right, T_c1_c2).depth_m, 8.0).valid_fraction, before, 1e-9) << "back as it was";
  MatcherOptions bad = m;
  bad.block_size = 13;
  EXPECT_THROW(stage.set_matcher_thresholds(bad), std::invalid_argument) << "needs a new matcher";
  bad = m;
  bad.uniqueness_ratio = -1;
  EXPECT_THROW(stage.set_matcher_thresholds(bad), std::invalid_argument);
  EXPECT_EQ(stage.options().matcher.uniqueness_ratio, m.uniqueness_ratio) << "unchanged after a refusal";
}

// Fraction of the left `cols` columns with a valid depth.
double left_band_valid(const cv::Mat& depth, int cols) {
  return double(cv::countNonZero(depth.colRange(0, cols) == depth.colRange(0, cols))) / (double(cols) * depth.rows);
}

// The left num_disparities columns: invalid with OpenCV's matcher alone, matched with the padding, at
// the same depth.
TEST(StereoDepth, LeftBorderIsMatchedWhenAsked) {
  const double Z = 8.0;  // d = 25 px of 64 searched
  const auto [rig, T_c1_c2, left, right] = plane_pair(Z);
  DepthOptions o = test_options();
  const DepthFrame plain = StereoDepth(rig, o).process(left, right, T_c1_c2);
  o.matcher.match_left_border = true;
  const DepthFrame padded = StereoDepth(rig, o).process(left, right, T_c1_c2);
  ASSERT_TRUE(plain.ok() && padded.ok());
  const int band = o.matcher.num_disparities;
  EXPECT_LT(left_band_valid(plain.depth_m, band), 0.01);
  // Columns whose match (25 px to the left) is inside the right image, less the block's half width.
  const int matchable = band - 25 - o.matcher.block_size / 2;
  EXPECT_GT(left_band_valid(padded.depth_m, band), 0.8 * matchable / band);
  const DepthStats s = stats(padded.depth_m.colRange(0, band), Z);
  EXPECT_LT(s.mean_rel_err, 0.01);
  EXPECT_EQ(s.zeros_or_negative, 0);
}

// The right camera 40 % darker: matching the brightness scales the rectified right image to the
// left's mean over the pixels both show, and depth stays as with equal cameras.
TEST(StereoDepth, BrightnessIsMatchedWhenAsked) {
  const double Z = 8.0;
  const auto [rig, T_c1_c2, left, right] = plane_pair(Z);
  cv::Mat darker;
  right.convertTo(darker, -1, 0.6);
  DepthOptions o = test_options();
  const DepthStats equal = stats(StereoDepth(rig, o).process(left, right, T_c1_c2).depth_m, Z);
  o.matcher.match_brightness = true;
  StereoDepth stage(rig, o);
  const DepthStats matched = stats(stage.process(left, darker, T_c1_c2).depth_m, Z);
  const cv::Mat both = (stage.rectified_left() > 0) & (stage.rectified_right() > 0);
  const double l = cv::mean(stage.rectified_left(), both)[0], r = cv::mean(stage.rectified_right(), both)[0];
  EXPECT_NEAR(r / l, 1.0, 0.01);
  EXPECT_GT(matched.valid_fraction, 0.95 * equal.valid_fraction);
  EXPECT_LT(matched.mean_rel_err, 0.01);
}

// Verged, rolled, offset cameras: only a rectification that uses T_c1_c2 correctly (R, t inverted for
// OpenCV) recovers the plane depth in the ORIGINAL left camera.
TEST(StereoDepth, RectificationUsesThePose) {
  const StereoRig rig = small_rig();
  const Pose T_c1_c2(exp_so3(Vec3(0.02, -0.12, 0.03)), Vec3(0.6, 0.03, -0.05));
  const double Z = 9.0;
  const cv::Mat left = render_plane(texture(), 0.005, Z, rig.cam1, Pose());
  const cv::Mat right = render_plane(texture(), 0.005, Z, rig.cam2, T_c1_c2);
  StereoDepth stage(rig, test_options());
  const DepthFrame f = stage.process(left, right, T_c1_c2);
  ASSERT_TRUE(f.ok()) << f.message;
  const DepthStats s = stats(f.depth_m, Z);
  EXPECT_GT(s.valid_fraction, 0.25);
  std::printf("verged: valid %.3f mean rel err %.4f\n", s.valid_fraction, s.mean_rel_err);
  EXPECT_LT(s.mean_rel_err, 0.015);
  EXPECT_EQ(s.zeros_or_negative, 0);

  // The same images with the pose's rotation ignored: matching mostly fails or depth is wrong.
  StereoDepth wrong(rig, test_options());
  const DepthFrame g = wrong.process(left, right, Pose(Quat::Identity(), T_c1_c2.p));
  ASSERT_TRUE(g.ok());
  const DepthStats sw = stats(g.depth_m, Z);
  std::printf("rotation ignored: valid %.3f mean rel err %.4f\n", sw.valid_fraction, sw.mean_rel_err);
  EXPECT_TRUE(sw.valid_fraction < 0.5 * s.valid_fraction || sw.mean_rel_err > 0.1)
      << sw.valid_fraction << " " << sw.mean_rel_err;
}

TEST(StereoDepth, TexturelessIsNaNNeverZero) {
  const StereoRig rig = small_rig();
  const cv::Mat flat(rig.cam1.height, rig.cam1.width, CV_8UC1, cv::Scalar(128));
  StereoDepth stage(rig, test_options());
  const DepthFrame f = stage.process(flat, flat, Pose(Quat::Identity(), Vec3(0.5, 0, 0)));
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(cv::countNonZero(f.depth_m == f.depth_m), 0);  // NaN != NaN: every pixel invalid
  EXPECT_FALSE(f.obstacle.valid);
  EXPECT_EQ(f.obstacle.valid_fraction_image, 0.0);
  // Invalid disparities follow the ROS convention: below min_disparity.
  double lo = 0, hi = 0;
  cv::minMaxLoc(f.disparity_px, &lo, &hi);
  EXPECT_LT(hi, f.disparity_info.min_disparity);
}

TEST(StereoDepth, BadInputIsReportedAndStateKept) {
  const StereoRig rig = small_rig();
  const Pose T(Quat::Identity(), Vec3(0.5, 0, 0));
  const cv::Mat left = render_plane(texture(), 0.005, 8.0, rig.cam1, Pose());
  const cv::Mat right = render_plane(texture(), 0.005, 8.0, rig.cam2, T);
  StereoDepth stage(rig, test_options());
  ASSERT_TRUE(stage.process(left, right, T).ok());
  EXPECT_EQ(stage.map_rebuilds(), 1);

  cv::Mat small;
  cv::resize(left, small, cv::Size(160, 120));
  DepthFrame f = stage.process(small, right, T);
  EXPECT_EQ(f.status, DepthStatus::kBadInput);
  EXPECT_NE(f.message.find("left image is 160x120"), std::string::npos) << f.message;
  cv::Mat color;
  cv::cvtColor(right, color, cv::COLOR_GRAY2BGR);
  f = stage.process(left, color, T);
  EXPECT_EQ(f.status, DepthStatus::kBadInput);
  EXPECT_NE(f.message.find("right image must be CV_8UC1"), std::string::npos) << f.message;
  f = stage.process(left, right, Pose(Quat::Identity(), Vec3(NAN, 0, 0)));
  EXPECT_EQ(f.status, DepthStatus::kBadPose);
  // Camera 2 to the LEFT: rejected, previous maps kept.
  f = stage.process(left, right, Pose(Quat::Identity(), Vec3(-0.5, 0, 0)));
  EXPECT_EQ(f.status, DepthStatus::kBadGeometry) << f.message;
  f = stage.process(left, right, Pose(Quat::Identity(), Vec3(0, 0.5, 0)));
  EXPECT_EQ(f.status, DepthStatus::kBadGeometry) << f.message;
  EXPECT_EQ(stage.map_rebuilds(), 1);
  f = stage.process(left, right, T);
  EXPECT_TRUE(f.ok());
  EXPECT_FALSE(f.maps_rebuilt);
}

TEST(StereoDepth, MapsRebuiltOnlyWhenThePoseMovedEnough) {
  const StereoRig rig = small_rig();
  const Pose T(Quat::Identity(), Vec3(0.5, 0, 0));
  const cv::Mat left = render_plane(texture(), 0.005, 8.0, rig.cam1, Pose());
  const cv::Mat right = render_plane(texture(), 0.005, 8.0, rig.cam2, T);
  DepthOptions o = test_options();
  o.rebuild_threshold_px = 0.5;
  StereoDepth stage(rig, o);
  stage.process(left, right, T);
  const double f_rect = stage.P1()(0, 0);
  // Rotation of 0.2 px worth: kept; a longer baseline (same direction) never needs new maps.
  const Pose small_turn(exp_so3(Vec3(0, 0.2 / f_rect, 0)), T.p);
  EXPECT_NEAR(stage.induced_shift_px(T, small_turn), 0.2, 1e-6);
  EXPECT_FALSE(stage.process(left, right, small_turn).maps_rebuilt);
  EXPECT_FALSE(stage.process(left, right, Pose(T.q, 1.3 * T.p)).maps_rebuilt);
  const DepthFrame scaled = stage.process(left, right, Pose(T.q, 2.0 * T.p));
  EXPECT_NEAR(scaled.disparity_info.t, 1.0, 1e-9);  // baseline length still taken from the new pose
  EXPECT_EQ(stage.map_rebuilds(), 1);
  const Pose big_turn(exp_so3(Vec3(0, 2.0 / f_rect, 0)), T.p);
  EXPECT_TRUE(stage.process(left, right, big_turn).maps_rebuilt);
  EXPECT_EQ(stage.map_rebuilds(), 2);
}

TEST(StereoDepth, KeptOutputsAreNeverOverwritten) {
  const StereoRig rig = small_rig();
  const Pose T(Quat::Identity(), Vec3(0.5, 0, 0));
  StereoDepth stage(rig, test_options());
  DepthFrame f;
  stage.process(render_plane(texture(), 0.005, 8.0, rig.cam1, Pose()),
                render_plane(texture(), 0.005, 8.0, rig.cam2, T), T, f);
  const cv::Mat kept = f.depth_m;  // shares the buffer
  const cv::Mat copy = kept.clone();
  stage.process(render_plane(texture(), 0.005, 12.0, rig.cam1, Pose()),
                render_plane(texture(), 0.005, 12.0, rig.cam2, T), T, f);
  EXPECT_NE(kept.data, f.depth_m.data);
  EXPECT_EQ(cv::norm(kept, copy, cv::NORM_INF, kept == kept), 0.0);
}

TEST(StereoDepth, SgbmIsSelectable) {
  const StereoRig rig = small_rig();
  const Pose T(Quat::Identity(), Vec3(0.5, 0, 0));
  DepthOptions o = test_options();
  o.matcher.type = MatcherType::kSGBM;
  o.matcher.block_size = 5;
  StereoDepth stage(rig, o);
  const DepthFrame f = stage.process(render_plane(texture(), 0.005, 8.0, rig.cam1, Pose()),
                                     render_plane(texture(), 0.005, 8.0, rig.cam2, T), T);
  ASSERT_TRUE(f.ok());
  const DepthStats s = stats(f.depth_m, 8.0);
  EXPECT_GT(s.valid_fraction, 0.5);
  EXPECT_LT(s.mean_rel_err, 0.01);
}

// Split search: the far range at full resolution, the whole range at half resolution.
DepthOptions split_options() {
  DepthOptions o = test_options();
  o.matcher.match_left_border = true;
  o.search.mode = DisparitySearch::kSplit;
  o.search.split_disparity_px = 32;  // of 64
  return o;
}

// A far plane (d = 12.5 px, below the split): full-resolution depth as in full mode.
TEST(StereoDepth, SplitMatchesTheFarRangeAtFullResolution) {
  const StereoRig rig = small_rig();
  const Pose T_c1_c2(Quat::Identity(), Vec3(0.5, 0, 0));
  const double Z = 16.0;  // d = 400 * 0.5 / 16 = 12.5 px
  const cv::Mat left = render_plane(texture(), 0.01, Z, rig.cam1, Pose());
  const cv::Mat right = render_plane(texture(), 0.01, Z, rig.cam2, T_c1_c2);
  DepthOptions o = split_options();
  o.search.mode = DisparitySearch::kFull;
  const DepthFrame full = StereoDepth(rig, o).process(left, right, T_c1_c2);
  const DepthFrame split = StereoDepth(rig, split_options()).process(left, right, T_c1_c2);
  ASSERT_TRUE(full.ok() && split.ok());
  EXPECT_FALSE(full.search.split);
  EXPECT_TRUE(split.search.split);
  const DepthStats sf = stats(full.depth_m, Z), ss = stats(split.depth_m, Z);
  EXPECT_GT(ss.valid_fraction, 0.98 * sf.valid_fraction);
  EXPECT_LT(ss.mean_rel_err, 0.01);
  EXPECT_EQ(ss.zeros_or_negative, 0);
  int both = 0, same = 0;
  for (int v = 0; v < full.depth_m.rows; ++v) {
    for (int u = 0; u < full.depth_m.cols; ++u) {
      const float a = full.depth_m.at<float>(v, u), b = split.depth_m.at<float>(v, u);
      if (std::isnan(a) || std::isnan(b)) continue;
      ++both;
      same += std::abs(a - b) <= 1e-4f * a;
    }
  }
  ASSERT_GT(both, 0);
  EXPECT_GT(double(same) / both, 0.99);
  EXPECT_LT(double(split.search.near_from_half), 0.01 * both) << "half resolution placed the far plane near";
  // Invalid disparities keep the ROS convention of the whole range (< min_disparity).
  double lo = 0, hi = 0;
  cv::minMaxLoc(split.disparity_px, &lo, &hi);
  EXPECT_LT(lo, split.disparity_info.min_disparity);
  EXPECT_EQ(split.disparity_info.max_disparity, float(o.matcher.min_disparity + o.matcher.num_disparities - 1));
}

// A near obstacle (d = 50 px, beyond the split) over a far plane (d = 12.5 px): the obstacle gets its
// depth from the half-resolution pass and no pixel of it is placed far; the plane keeps full precision.
TEST(StereoDepth, SplitNeverPlacesANearObstacleFar) {
  const StereoRig rig = small_rig();
  const Pose T_c1_c2(Quat::Identity(), Vec3(0.5, 0, 0));
  const double Z_far = 16.0, Z_near = 4.0;
  cv::Mat near_mask;
  const cv::Mat left = near_patch_scene(rig.cam1, Pose(), Z_far, Z_near, &near_mask);
  const cv::Mat right = near_patch_scene(rig.cam2, T_c1_c2, Z_far, Z_near, nullptr);
  const DepthOptions o = split_options();
  const DepthFrame f = StereoDepth(rig, o).process(left, right, T_c1_c2);
  ASSERT_TRUE(f.ok());
  EXPECT_GT(f.search.near_from_half, 0u);
  // Where the full-resolution far pass cannot reach: the obstacle and its half window around it.
  cv::Mat around;
  cv::dilate(near_mask, around, cv::Mat(), cv::Point(-1, -1), o.matcher.block_size);
  cv::Mat interior;
  cv::erode(near_mask, interior, cv::Mat(), cv::Point(-1, -1), o.search.near_window_size);
  const test::PatchScore p = test::score_patch(f.depth_m, interior, Z_near, 0.05);
  ASSERT_GT(p.n, 200);
  EXPECT_GT(double(p.close) / p.n, 0.5);
  EXPECT_EQ(p.too_far, 0);
  // The far plane away from the obstacle: full-resolution precision.
  const DepthStats far = stats(f.depth_m.rowRange(0, 40), Z_far);
  EXPECT_GT(far.valid_fraction, 0.5);
  EXPECT_LT(far.mean_rel_err, 0.01);
}

// A plane just beyond the split (d = 40 px): its depth comes from half resolution, never from a
// full-resolution minimum clamped on the far range's edge.
TEST(StereoDepth, SplitRejectsFarRangeEdgeMinima) {
  const double Z = 5.0;  // d = 40 px
  const auto [rig, T_c1_c2, left, right] = plane_pair(Z);
  const DepthFrame f = StereoDepth(rig, split_options()).process(left, right, T_c1_c2);
  ASSERT_TRUE(f.ok());
  EXPECT_GT(f.search.near_from_half, 0u);
  const DepthStats s = stats(f.depth_m, Z);
  EXPECT_GT(s.valid_fraction, 0.4);
  EXPECT_LT(s.mean_rel_err, 0.03);   // half-resolution precision
  EXPECT_LT(s.max_rel_err, 0.25);    // nothing at the edge (d = 31 px: 29 % too far)
}

// Nothing to match (textureless): both passes give nothing, no depth anywhere.
TEST(StereoDepth, SplitTexturelessIsNaN) {
  const StereoRig rig = small_rig();
  const cv::Mat flat(rig.cam1.height, rig.cam1.width, CV_8UC1, cv::Scalar(90));
  DepthOptions o = split_options();
  o.search.fill_from_half = true;
  const DepthFrame f = StereoDepth(rig, o).process(flat, flat, Pose(Quat::Identity(), Vec3(0.5, 0, 0)));
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(cv::countNonZero(f.depth_m == f.depth_m), 0);
  EXPECT_EQ(f.search.near_from_half + f.search.filled_from_half, 0u);
  // No positive disparity (the black padding's edge matches itself at d = 0 in identical images: no depth).
  double lo = 0, hi = 0;
  cv::minMaxLoc(f.disparity_px, &lo, &hi);
  EXPECT_LE(hi, 0.0);
}

// fill_from_half: holes of the far pass take the half-resolution disparity; coverage only grows.
TEST(StereoDepth, SplitFillFromHalfOnlyAddsPixels) {
  const StereoRig rig = small_rig();
  const Pose T_c1_c2(Quat::Identity(), Vec3(0.5, 0, 0));
  const cv::Mat left = near_patch_scene(rig.cam1, Pose(), 16.0, 4.0, nullptr);
  const cv::Mat right = near_patch_scene(rig.cam2, T_c1_c2, 16.0, 4.0, nullptr);
  DepthOptions o = split_options();
  const DepthFrame a = StereoDepth(rig, o).process(left, right, T_c1_c2);
  o.search.fill_from_half = true;
  const DepthFrame b = StereoDepth(rig, o).process(left, right, T_c1_c2);
  ASSERT_TRUE(a.ok() && b.ok());
  const cv::Mat va = a.depth_m == a.depth_m, vb = b.depth_m == b.depth_m;
  EXPECT_EQ(cv::countNonZero(va & ~vb), 0);
  // Every filled pixel is new, but those whose block leaves a view (dropped after the merge).
  const size_t dropped_filled = b.search.view_edge_rejected - a.search.view_edge_rejected;
  EXPECT_EQ(size_t(cv::countNonZero(vb & ~va)), b.search.filled_from_half - dropped_filled);
}

TEST(DepthOptions, SplitIsValidated) {
  DepthOptions o;
  o.search.mode = DisparitySearch::kSplit;
  EXPECT_NO_THROW(o.validate());
  o.matcher.type = MatcherType::kSGBM;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  for (int bad : {0, 24, 128, 160}) {
    o = DepthOptions();
    o.search.mode = DisparitySearch::kSplit;
    o.search.split_disparity_px = bad;
    EXPECT_THROW(o.validate(), std::invalid_argument) << bad;
  }
  YAML::Node n = YAML::Load("{disparity_search: {mode: everywhere}}");
  try {
    DepthOptions::from_config(ConfigNode::from_node(n, "inline.yaml"));
    FAIL() << "bad mode accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("mode"), std::string::npos) << e.what();
  }
  n = YAML::Load("{disparity_search: {mode: split, split_disparity_px: 40}}");
  try {
    DepthOptions::from_config(ConfigNode::from_node(n, "inline.yaml"));
    FAIL() << "split not a multiple of 16 accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("split_disparity_px"), std::string::npos) << e.what();
  }
  const MatcherOptions h = near_pass_options(MatcherOptions{}, SearchOptions{});
  EXPECT_EQ(h.min_disparity, 0);
  EXPECT_EQ(h.num_disparities, 64);  // 128 halved
  EXPECT_EQ(h.block_size, SearchOptions{}.near_window_size);
  EXPECT_EQ(h.speckle_size, MatcherOptions{}.speckle_size / 4);
  SearchOptions s;
  s.mode = DisparitySearch::kSplit;
  EXPECT_EQ(full_pass_options(MatcherOptions{}, s).num_disparities, s.split_disparity_px);
}

DepthOptions wls_options(int match_scale) {
  DepthOptions o = test_options();
  o.matcher.type = MatcherType::kSGBM;
  o.matcher.sgbm_mode = "3way";
  o.matcher.block_size = 5;
  o.matcher.match_left_border = true;
  o.post_filter = PostFilter::kWls;
  o.wls.match_scale = match_scale;
  return o;
}

// SGBM + WLS on a plane: dense, metric, at full and half matching resolution.
TEST(StereoDepth, WlsPostFilterGivesDenseMetricDepth) {
  if (!wls_available()) GTEST_SKIP() << "built without OpenCV ximgproc";
  const double Z = 8.0;  // d = 25 px
  const auto [rig, T_c1_c2, left, right] = plane_pair(Z);
  for (int scale : {1, 2}) {
    const DepthFrame f = StereoDepth(rig, wls_options(scale)).process(left, right, T_c1_c2);
    ASSERT_TRUE(f.ok()) << f.message;
    const DepthStats s = stats(f.depth_m, Z);
    EXPECT_GT(s.valid_fraction, 0.8) << scale;
    EXPECT_LT(s.mean_rel_err, 0.02) << scale;
    EXPECT_EQ(s.zeros_or_negative, 0) << scale;
  }
}

// Nothing consistent to filter (textureless): no confidence anywhere, so no depth (not interpolated).
TEST(StereoDepth, WlsPostFilterTexturelessIsNaN) {
  if (!wls_available()) GTEST_SKIP() << "built without OpenCV ximgproc";
  const StereoRig rig = small_rig();
  const cv::Mat flat(rig.cam1.height, rig.cam1.width, CV_8UC1, cv::Scalar(90));
  const DepthFrame f = StereoDepth(rig, wls_options(2)).process(flat, flat, Pose(Quat::Identity(), Vec3(0.5, 0, 0)));
  ASSERT_TRUE(f.ok());
  EXPECT_LT(cv::countNonZero(f.depth_m == f.depth_m), int(0.01 * f.depth_m.total()));
}

TEST(DepthOptions, WlsIsValidated) {
  if (!wls_available()) GTEST_SKIP() << "built without OpenCV ximgproc";
  DepthOptions o = wls_options(2);
  EXPECT_NO_THROW(o.validate());
  o.wls.match_scale = 3;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = wls_options(2);
  o.search.mode = DisparitySearch::kSplit;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = wls_options(2);
  o.wls.support_window_px = 4;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  YAML::Node n = YAML::Load("{post_filter: bilateral}");
  try {
    DepthOptions::from_config(ConfigNode::from_node(n, "inline.yaml"));
    FAIL() << "bad post_filter accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("post_filter"), std::string::npos) << e.what();
  }
  // Thresholds the filter owns cannot change while running.
  const StereoRig rig = small_rig();
  StereoDepth stage(rig, wls_options(2));
  MatcherOptions m = stage.options().matcher;
  m.uniqueness_ratio += 5;
  EXPECT_THROW(stage.set_matcher_thresholds(m), std::invalid_argument);
}

TEST(ColorizeDepth, NearIsRedFarIsBlueInvalidIsBlack) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const cv::Mat depth = (cv::Mat_<float>(1, 8) << nan, 5.f, 500.f, 0.f, -1.f, 1e4f, inf, -inf);
  const cv::Mat bgr = colorize_depth(depth, 5.0, 500.0);
  ASSERT_EQ(bgr.type(), CV_8UC3);
  for (int u : {0, 3, 4, 6, 7}) EXPECT_EQ(bgr.at<cv::Vec3b>(0, u), cv::Vec3b(0, 0, 0)) << u;
  const cv::Vec3b near = bgr.at<cv::Vec3b>(0, 1), far = bgr.at<cv::Vec3b>(0, 2), beyond = bgr.at<cv::Vec3b>(0, 5);
  EXPECT_GT(near[2], near[0]);  // red
  EXPECT_GT(far[0], far[2]);    // blue
  EXPECT_EQ(beyond, far);       // clamped to the scale
  EXPECT_NE(far, cv::Vec3b(0, 0, 0));
}

TEST(DepthOptions, LoadsTheShippedYamlAndNamesBadKeys) {
  const std::string path = std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/depth.yaml";
  const ConfigNode c = ConfigNode::load_file(path);
  const DepthOptions o = DepthOptions::from_config(c);
  EXPECT_NO_THROW(c.check_all_used());
  EXPECT_EQ(o.matcher.type, MatcherType::kBM);
  EXPECT_EQ(o.matcher.num_disparities, 128);
  EXPECT_EQ(o.min_output_disparity_px, 0.0);  // the default keeps every disparity (the paper's metrics)
  EXPECT_FALSE(o.summary().empty());
  if (wls_available()) {
    const ConfigNode q = ConfigNode::load_file(std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/depth_quality.yaml");
    const DepthOptions oq = DepthOptions::from_config(q);
    EXPECT_NO_THROW(q.check_all_used());
    EXPECT_EQ(oq.post_filter, PostFilter::kWls);
    EXPECT_EQ(oq.matcher.type, MatcherType::kSGBM);
    EXPECT_GT(oq.min_output_disparity_px, 0.0);
  }

  YAML::Node n = YAML::Load("{disparity_range: 100}");
  try {
    DepthOptions::from_config(ConfigNode::from_node(n, "inline.yaml"));
    FAIL() << "multiple of 16 not enforced";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("disparity_range"), std::string::npos) << e.what();
  }
  n = YAML::Load("{stereo_algorithm: census}");
  EXPECT_THROW(DepthOptions::from_config(ConfigNode::from_node(n, "inline.yaml")), ConfigError);
}

TEST(StampDecimator, KeepsTheMeanRateUnderJitterAndRestartsWhenStampsGoBack) {
  // 20 Hz frames with +-5 ms jitter through a 7 Hz gate: exactly 7 per second, never two in one period.
  StampDecimator gate(7.0);
  std::srand(3);
  int passed = 0;
  int64_t last = -1;
  for (int i = 0; i < 20 * 60; ++i) {
    const int64_t t = 1'000'000'000LL + i * 50'000'000LL + (std::rand() % 10'000'001 - 5'000'000);
    if (!gate.pass(t)) continue;
    ++passed;
    if (last >= 0) {
      EXPECT_GT(t - last, 1'000'000'000LL / 7 - 60'000'000LL);
    }
    last = t;
  }
  EXPECT_NEAR(passed, 7 * 60, 1);
  EXPECT_TRUE(gate.pass(0)) << "a source restarted at an earlier stamp gets a preview at once";
  EXPECT_FALSE(gate.pass(1));
  StampDecimator all;
  for (int64_t t : {5, 5, 3}) {
    EXPECT_TRUE(all.pass(t));
  }
  EXPECT_THROW(StampDecimator(-1.0), std::invalid_argument);
}

}  // namespace
}  // namespace flexstereo::depth
