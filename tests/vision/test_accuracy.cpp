// Accuracy on data the parameters were not tuned on: a held-out simulated flight (seed 11; tuning used
// seeds >= 100) and the real calibrated rigs of ../shared/data (skipped when absent).
#include <gtest/gtest.h>

#include <cstdio>

#include "real_lidar.hpp"
#include "test_helpers.hpp"
#include "vision_eval.hpp"

namespace flexstereo::vision::test {
namespace {

constexpr double kChi2MedianDof5 = 4.35;

VisionOptions shipped_options() {
  VisionOptions o = VisionOptions::load(std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/vision.yaml");
  o.seed = 42;
  return o;
}

TEST(VisionAccuracy, HeldOutSimulatedFlight) {
  SimEvalOptions e;
  e.seed = 11;
  e.pairs = 20;
  e.stride = 5;  // the first 100 pairs, every 5th
  e.reference = false;
  const Summary s = summarize("sim seed 11", eval_sim(shipped_options(), sim_prior(7), e));
  std::printf("%s", format_table({s}).c_str());
  // The visual + prior goals (docs/vision.md). Measured: 100 % contributing (10 % rotation only),
  // fused roll 0.035 deg, z 3.6 mm, NEES / dof 0.67.
  EXPECT_GE(s.contributing_fraction, 0.95);
  EXPECT_LT(s.rot_med_contrib, 0.3);          // total angle, dominated by the weakly observed yaw
  EXPECT_LT(s.roll_rmse_fused_deg, 0.15);     // the prior alone: ~2 deg
  EXPECT_LT(s.z_rmse_fused_mm, 25.0);         // the prior alone: ~50 mm
  EXPECT_GT(s.nees_med_over_dof, 0.5 / 2.0);  // the 0.5-2x target, with slack for 20 pairs
  EXPECT_LT(s.nees_med_over_dof, 2.0 * 2.0);
}

TEST(VisionAccuracy, RealRigs) {
  const std::string shared = shared_data_dir();
  if (shared.empty()) GTEST_SKIP() << "../shared/data absent: real-data accuracy not checked";
  RealEvalOptions e;
  e.reference = false;  // bench_vision compares with OpenCV; SIFT is too slow for a unit test
  {
    const RealSequence seq = load_real_sequence(shared + "/boofcv_bumblebee2", 8);
    const Summary s = summarize(seq.name, eval_real(shipped_options(), seq, e));
    std::printf("%s", format_table({s}).c_str());
    EXPECT_GE(s.contributing_fraction, 0.85);
    EXPECT_LT(s.rot_med, 0.2);  // bare OpenCV on the same pairs: 0.41; equal weights (no lens-model error): 0.24
    // Consistent against the calibration (chi^2_5 median 4.35; measured 5.3, 29 without the systematic
    // lens-model covariance).
    EXPECT_GT(s.nees_med, 0.5 * kChi2MedianDof5);
    EXPECT_LT(s.nees_med, 2.0 * kChi2MedianDof5);
  }
  {
    // KITTI: the lens model's error at the image's edges puts every frame off the calibration about the
    // camera y axis (docs/vision.md); weighing the edges by it leaves ~0.2 deg of that offset, and the
    // estimates scatter around it as their covariance says.
    const RealSequence seq = load_real_sequence(shared + "/kitti_2011_09_26_raw", 6);
    const Summary s = summarize(seq.name, eval_real(shipped_options(), seq, e));
    std::printf("%s", format_table({s}).c_str());
    EXPECT_GE(s.contributing_fraction, 0.85);
    EXPECT_LT(s.rot_med, 0.45);  // bare OpenCV on all 60 pairs: 0.74; equal weights: 0.59
    EXPECT_LT(s.rot_scatter_med_deg, 0.25);
    EXPECT_LT(s.nees_rot_debiased_med, 2.0 * 2.37);
  }
  {
    // The calibration's rows: rectified by it, the right image sits 0.43 px above the left (the pairs'
    // own medians -0.53 to -0.34 px), a tilt the calibration has wrong. Against the calibration without
    // that tilt the estimates are consistent (measured: NEES median 3.6; 56 against the calibration).
    const std::string dir = shared + "/kitti_2011_09_26_raw";
    const RealSequence seq = load_real_sequence(dir, 60);
    const RowOffset rows = rectified_row_offset(rectified_by_calibration(seq, dir));
    EXPECT_LT(rows.median_px, -0.25);
    EXPECT_GT(rows.median_px, -0.65);
    RealSequence corrected = seq;
    corrected.T_c1_c2 = tilt_corrected_calibration(seq, dir, rows.tilt_rad);
    const Summary c = summarize(seq.name + " vs calibration + rows' tilt", eval_real(shipped_options(), corrected, e));
    std::printf("row offset %.3f px; %s", rows.median_px, format_table({c}).c_str());
    EXPECT_GT(c.nees_med, 0.5 * kChi2MedianDof5);
    EXPECT_LT(c.nees_med, 2.0 * kChi2MedianDof5);
  }
}

}  // namespace
}  // namespace flexstereo::vision::test
