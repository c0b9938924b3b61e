// StereoDepth on exactly rendered planes: metric depth, pose-aware rectification, invalid handling.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "flexstereo/depth/stamp_decimator.hpp"
#include "flexstereo/depth/stereo_depth.hpp"
#include "synthetic_scene.hpp"

namespace flexstereo::depth {
namespace {

using test::make_texture;
using test::render_plane;
using test::small_camera;

StereoRig small_rig() {
  StereoRig rig;
  rig.cam1 = rig.cam2 = small_camera();
  return rig;
}

DepthOptions test_options() {
  DepthOptions o;
  o.matcher.num_disparities = 64;
  o.matcher.block_size = 11;
  o.matcher.texture_threshold = 10;  // stereo_image_proc's values: the small synthetic scenes need density
  o.matcher.uniqueness_ratio = 15;
  o.output_point_cloud = true;
  o.output_preview = true;
  return o;
}

struct DepthStats {
  double valid_fraction = 0, mean_rel_err = 0, max_rel_err = 0;
  int zeros_or_negative = 0;
};

DepthStats stats(const cv::Mat& depth, double truth_m) {
  DepthStats s;
  int n = 0;
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const float z = depth.at<float>(v, u);
      if (std::isnan(z)) continue;
      if (!(z > 0.f)) ++s.zeros_or_negative;
      const double e = std::abs(z - truth_m) / truth_m;
      s.mean_rel_err += e;
      s.max_rel_err = std::max(s.max_rel_err, e);
      ++n;
    }
  }
  s.valid_fraction = double(n) / depth.total();
  if (n) s.mean_rel_err /= n;
  return s;
}

const cv::Mat& texture() {
  static const cv::Mat t = make_texture(1600, 1200);
  return t;
}

TEST(StereoDepth, RectifiedShiftedPlaneGivesMetricDepth) {
  const StereoRig rig = small_rig();
  const Pose T_c1_c2(Quat::Identity(), Vec3(0.5, 0, 0));  // camera 2 0.5 m to the right
  const double Z = 8.0;                                     // d = f b / Z = 25 px
  const cv::Mat left = render_plane(texture(), 0.005, Z, rig.cam1, Pose());
  const cv::Mat right = render_plane(texture(), 0.005, Z, rig.cam2, T_c1_c2);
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
  const StereoRig rig = small_rig();
  const Pose T_c1_c2(Quat::Identity(), Vec3(0.5, 0, 0));
  const double Z = 8.0;  // d = 25 px of 64 searched
  const cv::Mat left = render_plane(texture(), 0.005, Z, rig.cam1, Pose());
  const cv::Mat right = render_plane(texture(), 0.005, Z, rig.cam2, T_c1_c2);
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
  const StereoRig rig = small_rig();
  const Pose T_c1_c2(Quat::Identity(), Vec3(0.5, 0, 0));
  const double Z = 8.0;
  const cv::Mat left = render_plane(texture(), 0.005, Z, rig.cam1, Pose());
  const cv::Mat right = render_plane(texture(), 0.005, Z, rig.cam2, T_c1_c2);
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

TEST(DepthOptions, LoadsTheShippedYamlAndNamesBadKeys) {
  const std::string path = std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/depth.yaml";
  const ConfigNode c = ConfigNode::load_file(path);
  const DepthOptions o = DepthOptions::from_config(c);
  EXPECT_NO_THROW(c.check_all_used());
  EXPECT_EQ(o.matcher.type, MatcherType::kBM);
  EXPECT_EQ(o.matcher.num_disparities, 128);
  EXPECT_FALSE(o.summary().empty());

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
