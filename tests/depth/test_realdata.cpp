// The depth stage on the shared real stereo (KITTI raw, BoofCV Bumblebee2): rectification with the
// recordings' own calibration leaves <= 0.3 px median vertical disparity on BoofCV and no more than KITTI's
// own official rectification on KITTI (whose calibration sets that residual), and on KITTI the best depth
// mode covers at least as many Velodyne points (5-40 m) as bare OpenCV SGBM with at most its median
// relative error, on the same rectified pairs in the same run.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "flexstereo/depth/realdata.hpp"

namespace fs = std::filesystem;

namespace flexstereo::depth {
namespace {

const std::string kData = std::string(FLEXSTEREO_SHARED_DIR) + "/data";
const std::string kParams = std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params";
constexpr double kMaxMedianVerticalDisparityPx = 0.3;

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
