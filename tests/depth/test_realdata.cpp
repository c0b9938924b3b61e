// The depth stage on the shared real stereo (KITTI raw, BoofCV Bumblebee2): rectification with the
// recordings' own calibration leaves <= 0.3 px median vertical disparity on BoofCV and no more than KITTI's
// own official rectification on KITTI (whose calibration sets that residual), and on KITTI the best depth
// mode covers at least as many Velodyne points (5-40 m) as bare OpenCV SGBM with at most its median
// relative error, on the same rectified pairs in the same run. On KITTI the calibration's rectification
// puts the best mode's disparity on f·B/z_lidar: its pan (convergence) is right to well under the 0.57°
// both pose estimators put on it, which the same measurement sees when the pose carries that pan.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "flexstereo/depth/lidar_disparity.hpp"
#include "flexstereo/depth/realdata.hpp"

namespace fs = std::filesystem;

namespace flexstereo::depth {
namespace {

const std::string kData = std::string(FLEXSTEREO_SHARED_DIR) + "/data";
const std::string kParams = std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params";
constexpr double kMaxMedianVerticalDisparityPx = 0.3;
// The pan (rotation about camera 2's y) that the vision stage and bare OpenCV put on KITTI's calibration
// (docs/vision.md): -0.57°, i.e. 8.5 px of disparity at the best mode's rectified f ≈ 855 px.
constexpr double kEstimatorsPanDeg = -0.57;
// The calibration's own pan, as the lidar sees it, must be below a quarter of that (0.14°, 2.1 px). The
// two scans are only nearest in time to their frames, and their medians differ by ~2 px from each other
// (docs/real-data.md), so a floor much tighter than this would test the scans' timing, not the pan.
constexpr double kMaxCalibrationPanDeg = 0.25 * std::abs(kEstimatorsPanDeg);
// The measurement must see a pan put on the pose: the shift of the median disparity within 20 % of f·δ.
constexpr double kPanSensitivityTolerance = 0.2;

DepthOptions load(const std::string& file) {
  const ConfigNode c = ConfigNode::load_file(kParams + "/" + file);
  DepthOptions o = DepthOptions::from_config(c);
  c.check_all_used();
  return o;
}

RealDataOptions options(int stride) {
  RealDataOptions o;
  o.default_mode = load("depth.yaml");
  o.best_mode = load("depth_real.yaml");
  o.pair_stride = stride;
  return o;
}

const MethodLidarResult& method(const SequenceResult& r, const std::string& name) {
  for (const auto& m : r.lidar)
    if (m.method == name) return m;
  throw std::runtime_error("no method " + name);
}

}  // namespace

TEST(RealData, KittiRectifiedAndDepthAgainstVelodyne) {
  const std::string dir = kData + "/kitti_2011_09_26_raw";
  if (!fs::exists(dir + "/calib/calib_cam_to_cam.txt")) GTEST_SKIP() << "no KITTI data at " << dir;
  const SequenceResult r = evaluate_real_sequence(dir, options(100));  // pairs 24 (first), 27 and 31 (the scans)
  std::printf("KITTI: %zu pairs, rectified |dy| median %.3f px (%zu matches), raw %.3f px\n", r.n_pairs,
              r.rectified.median_px, r.rectified.abs_dy_px.size(), r.raw.median_px);
  EXPECT_GT(r.rectified.abs_dy_px.size(), 500u);
  // KITTI's calibration itself leaves ~0.5 px (a vertical scale term no rigid pose removes, see
  // docs/real-data.md): its own official rectification of the same images does no better. The 0.3 px
  // floor is asserted on BoofCV; here the rectification must be at least as good as KITTI's own.
  ASSERT_FALSE(r.official.abs_dy_px.empty());
  const double official_scaled = r.official.median_px * r.f_rect_px / r.f_official_px;
  std::printf("KITTI official rectification: %.3f px at f %.1f = %.3f px at our f %.1f\n", r.official.median_px,
              r.f_official_px, official_scaled, r.f_rect_px);
  EXPECT_LE(r.rectified.median_px, official_scaled);
  EXPECT_LT(r.rectified.median_px, 0.1 * r.raw.median_px);
  ASSERT_EQ(r.n_lidar_scans, 2u);
  for (const auto& m : r.lidar) {
    std::printf("  %-20s covered %.1f %% median rel err %.2f %% (%zu points)\n", m.method.c_str(),
                100 * m.score.coverage, 100 * m.score.median_rel_error, m.score.n_points);
  }
  const auto& best = method(r, "flexstereo best");
  const auto& sgbm = method(r, "bare sgbm");
  EXPECT_GT(best.score.n_points, 10000u);
  EXPECT_GE(best.score.coverage, sgbm.score.coverage);
  EXPECT_LE(best.score.median_rel_error, sgbm.score.median_rel_error);
}

TEST(RealData, KittiCalibrationPanAgainstVelodyne) {
  const std::string dir = kData + "/kitti_2011_09_26_raw";
  if (!fs::exists(dir + "/calib/calib_cam_to_cam.txt")) GTEST_SKIP() << "no KITTI data at " << dir;
  const dataset::RealStereoSequence seq = dataset::RealStereoSequence::open(dir);
  const dataset::RealLidar lidar = dataset::read_kitti_velodyne(dir);
  ASSERT_EQ(lidar.scans.size(), 2u);
  StereoDepth best(dataset::to_stereo_rig(seq), load("depth_real.yaml"));
  const LidarDisparityOffset cal = lidar_disparity_offset(best, seq, lidar, seq.T_c1_c2);
  const Pose panned(seq.T_c1_c2.q * exp_so3(Vec3(0, kEstimatorsPanDeg * M_PI / 180, 0)), seq.T_c1_c2.p);
  const LidarDisparityOffset pan = lidar_disparity_offset(best, seq, lidar, panned);
  print_lidar_disparity_header(cal.f_px);
  print_lidar_disparity("the calibration", cal);
  print_lidar_disparity("calibration + pan -0.57 deg", pan);
  EXPECT_GT(cal.n_measured, 10000u);
  EXPECT_LT(std::abs(cal.median_pan_deg), kMaxCalibrationPanDeg);
  EXPECT_LT(std::abs(cal.fit_pan_deg), kMaxCalibrationPanDeg);
  const double expected_shift_px = -cal.f_px * std::tan(kEstimatorsPanDeg * M_PI / 180);
  EXPECT_NEAR(pan.median_px - cal.median_px, expected_shift_px, kPanSensitivityTolerance * std::abs(expected_shift_px));
}

TEST(RealData, BoofcvRectified) {
  const std::string dir = kData + "/boofcv_bumblebee2";
  if (!fs::exists(dir + "/calibration/stereo.yaml")) GTEST_SKIP() << "no BoofCV data at " << dir;
  const SequenceResult r = evaluate_real_sequence(dir, options(1));
  std::printf("BoofCV: %zu pairs, rectified |dy| median %.3f px (%zu matches), raw %.3f px\n", r.n_pairs,
              r.rectified.median_px, r.rectified.abs_dy_px.size(), r.raw.median_px);
  EXPECT_EQ(r.n_pairs, 8u);
  EXPECT_GT(r.rectified.abs_dy_px.size(), 500u);
  EXPECT_LE(r.rectified.median_px, kMaxMedianVerticalDisparityPx);
  EXPECT_GT(r.best_valid_fraction, 0.3);
}

}  // namespace flexstereo::depth
