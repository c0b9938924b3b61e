// disparity_search.row_binning: matching rows averaged in pairs keeps metric depth, keeps the output
// grids full size, and its rectified images are the full rectification's rows averaged.
#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace flexstereo::depth
