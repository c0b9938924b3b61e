// disparity_search.row_binning: matching rows averaged in pairs keeps metric depth, keeps the output
// grids full size, and its rectified images are the full rectification's rows averaged.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "flexstereo/depth/stereo_depth.hpp"
#include "synthetic_scene.hpp"

namespace flexstereo::depth {
namespace {

DepthOptions options(int row_binning) {
  DepthOptions o = test::small_scene_options();
  o.search.row_binning = row_binning;
  return o;
}

struct Scene {
  StereoRig rig;
  Pose T_c1_c2;
  double z_m = 8.0;  // d = f b / z = 25 px
  cv::Mat left, right;
  explicit Scene(double roll_rad) {
    rig.cam1 = rig.cam2 = test::small_camera();
    // Camera 2 0.5 m to the right, rolled about its optical axis: the rectification rotates both views.
    T_c1_c2 = Pose(Quat(Eigen::AngleAxisd(roll_rad, Vec3::UnitZ())), Vec3(0.5, 0, 0));
    static const cv::Mat tex = test::make_texture(1600, 1200);
    left = test::render_plane(tex, 0.005, z_m, rig.cam1, Pose());
    right = test::render_plane(tex, 0.005, z_m, rig.cam2, T_c1_c2);
  }
};

TEST(RowBinning, KeepsMetricDepthAndFullSizeOutputs) {
  for (const double roll : {0.0, 0.02}) {
    SCOPED_TRACE("roll " + std::to_string(roll));
    const Scene s(roll);
    const DepthFrame rows = StereoDepth(s.rig, options(1)).process(s.left, s.right, s.T_c1_c2);
    StereoDepth stage(s.rig, options(2));
    const DepthFrame binned = stage.process(s.left, s.right, s.T_c1_c2);
    ASSERT_TRUE(rows.ok() && binned.ok()) << binned.message;
    const test::DepthStats a = test::stats(rows.depth_m, s.z_m), b = test::stats(binned.depth_m, s.z_m);
    EXPECT_GT(b.valid_fraction, 0.9 * a.valid_fraction);
    EXPECT_LT(b.mean_rel_err, 0.01);
    EXPECT_EQ(b.zeros_or_negative, 0);
    EXPECT_EQ(binned.depth_m.size(), rows.depth_m.size());
    EXPECT_EQ(binned.disparity_px.size(), rows.disparity_px.size());
    // The matched grid: half the rows, and its projection says so.
    EXPECT_EQ(stage.rectified_left().rows, s.rig.cam1.height / 2);
    const cv::Matx34d P = stage.P1(), Pb = stage.rectified_P1();
    EXPECT_DOUBLE_EQ(Pb(0, 0), P(0, 0));
    EXPECT_DOUBLE_EQ(Pb(1, 1), 0.5 * P(1, 1));
    EXPECT_DOUBLE_EQ(Pb(1, 2), 0.5 * (P(1, 2) - 0.5));
  }
}

// Binned row k samples the centre of image rows 2k, 2k+1 after a vertical [1 2 1]/4: close to the
// mean of the full rectification's two rows (a half-row offset would show as a vertical gradient).
TEST(RowBinning, RectifiedRowsAreTheFullRectificationsRowPairs) {
  const Scene s(0.02);
  StereoDepth full(s.rig, options(1)), binned(s.rig, options(2));
  ASSERT_TRUE(full.process(s.left, s.right, s.T_c1_c2).ok());
  ASSERT_TRUE(binned.process(s.left, s.right, s.T_c1_c2).ok());
  cv::Mat pairs;
  cv::resize(full.rectified_left(), pairs, binned.rectified_left().size(), 0, 0, cv::INTER_AREA);
  cv::Mat both = (pairs > 0) & (binned.rectified_left() > 0);
  cv::erode(both, both, cv::Mat());  // the black border's edge
  cv::Mat diff;
  cv::absdiff(pairs, binned.rectified_left(), diff);
  EXPECT_LT(cv::mean(diff, both)[0], 3.0) << "grey levels";
  // The same comparison one binned row off is much worse: the test sees a row offset.
  cv::Mat shifted;
  cv::absdiff(pairs.rowRange(1, pairs.rows), binned.rectified_left().rowRange(0, pairs.rows - 1), shifted);
  EXPECT_GT(cv::mean(shifted, both.rowRange(1, both.rows))[0], 2.0 * cv::mean(diff, both)[0]);
}

TEST(RowBinning, IsValidated) {
  DepthOptions o = options(3);
  EXPECT_THROW(o.validate(), std::invalid_argument);
  const YAML::Node n = YAML::Load("{disparity_search: {row_binning: 4}}");
  try {
    DepthOptions::from_config(ConfigNode::from_node(n, "inline.yaml"));
    FAIL() << "row_binning 4 accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("row_binning"), std::string::npos) << e.what();
  }
}

// near_ground: the adaptive search's coarse pass tells how fast the disparity grows down the image;
// above enter_spread_px across the binned block the next pairs match every row, below leave_spread_px
// they bin again. Each grid's disparities are the plain stage's of that grid, bit for bit.
DepthOptions near_ground_options(int row_binning, bool near_ground) {
  DepthOptions o = options(row_binning);
  o.search.mode = DisparitySearch::kAdaptive;
  o.search.near_ground.enabled = near_ground;
  o.search.near_ground.window_size = 13;
  o.search.near_ground.uniqueness_ratio = 20;
  return o;
}

// The plane through z = 6 m on the optical axis whose normal leans by `lean_rad` towards camera y:
// disparity f b (n . x / z) / c grows down the image by b tan(lean) / 6 m px per row (0.15 at 61 deg).
struct LeaningPlane {
  StereoRig rig;
  Pose T_c1_c2{Quat::Identity(), Vec3(0.5, 0, 0)};
  cv::Mat left, right;
  explicit LeaningPlane(double lean_rad) {
    rig.cam1 = rig.cam2 = test::small_camera();
    static const cv::Mat tex = test::make_texture(1600, 1600, 3);
    const Vec3 origin(0, 0, 6.0), e1 = Vec3::UnitX(), e2(0, std::cos(lean_rad), -std::sin(lean_rad));
    left = test::render_plane_spanned(tex, 0.006, origin, e1, e2, rig.cam1, Pose());
    right = test::render_plane_spanned(tex, 0.006, origin, e1, e2, rig.cam2, T_c1_c2);
  }
};

TEST(NearGround, MatchesEveryRowWhileTheDisparityChangesFastDownTheImage) {
  const LeaningPlane near(61.0 * M_PI / 180.0), far(0.0);
  StereoDepth stage(near.rig, near_ground_options(2, true));
  StereoDepth binned(near.rig, near_ground_options(2, false));
  DepthOptions every_row_grid = near_ground_options(1, false);  // the plain every-row stage, near_ground's block
  every_row_grid.matcher.block_size = 13;
  every_row_grid.matcher.uniqueness_ratio = 20;
  StereoDepth every_row(near.rig, every_row_grid);
  const std::vector<std::pair<const LeaningPlane*, int>> sequence = {{&near, 2}, {&near, 1}, {&near, 1}, {&far, 1}, {&far, 2}};
  int binned_near_valid = 0;
  for (size_t k = 0; k < sequence.size(); ++k) {
    SCOPED_TRACE("pair " + std::to_string(k));
    const LeaningPlane& p = *sequence[k].first;
    const DepthFrame f = stage.process(p.left, p.right, p.T_c1_c2);
    ASSERT_TRUE(f.ok()) << f.message;
    EXPECT_EQ(f.search.row_binning, sequence[k].second);  // chosen from the pair before
    if (&p == &near) {
      EXPECT_GT(f.search.coarse_row_gradient_px, 0.12);  // 0.15 px per row
    } else {
      EXPECT_LT(std::abs(f.search.coarse_row_gradient_px), 0.02);
    }
    const DepthFrame ref = (f.search.row_binning == 1 ? every_row : binned).process(p.left, p.right, p.T_c1_c2);
    ASSERT_EQ(f.disparity_px.size(), ref.disparity_px.size());
    EXPECT_EQ(cv::norm(f.disparity_px, ref.disparity_px, cv::NORM_INF), 0.0);
    const int valid = cv::countNonZero(f.disparity_px > 0);
    if (k == 0) {
      binned_near_valid = valid;  // the binned block spans 22 rows, over which the disparity changes by 3.3 px
    } else {
      EXPECT_GT(valid, int(f.disparity_px.total() / 3));
    }
  }
  const int pixels = near.rig.cam1.width * near.rig.cam1.height;
  std::printf("leaning plane, binned: %.1f %% of the pixels with a disparity\n", 100.0 * binned_near_valid / pixels);
  EXPECT_LT(binned_near_valid, pixels / 10);
}

TEST(NearGround, IsValidated) {
  for (const char* yaml : {"{disparity_search: {mode: adaptive, row_binning: 2, near_ground: {enabled: true, "
                           "enter_spread_px: 1.0, leave_spread_px: 2.0}}}",
                           "{disparity_search: {mode: adaptive, row_binning: 2, near_ground: {enabled: true, window_size: 14}}}"}) {
    SCOPED_TRACE(yaml);
    try {
      DepthOptions::from_config(ConfigNode::from_node(YAML::Load(yaml), "inline.yaml")).validate();
      FAIL() << "accepted";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find("near_ground"), std::string::npos) << e.what();
    }
  }
  // Only the adaptive search's binned BM pass has a choice: elsewhere it is inactive, and says so.
  const auto load = [](const char* yaml) { return DepthOptions::from_config(ConfigNode::from_node(YAML::Load(yaml), "inline.yaml")); };
  const DepthOptions on = load("{disparity_search: {mode: adaptive, row_binning: 2, near_ground: {enabled: true}}}");
  EXPECT_NO_THROW(on.validate());
  EXPECT_TRUE(on.near_ground_active());
  for (const char* yaml : {"{disparity_search: {mode: full, row_binning: 2, near_ground: {enabled: true}}}",
                           "{disparity_search: {mode: adaptive, row_binning: 1, near_ground: {enabled: true}}}"}) {
    SCOPED_TRACE(yaml);
    const DepthOptions o = load(yaml);
    EXPECT_NO_THROW(o.validate());
    EXPECT_FALSE(o.near_ground_active());
    EXPECT_NE(o.summary().find("near_ground=inactive"), std::string::npos);
  }
}

}  // namespace
}  // namespace flexstereo::depth
