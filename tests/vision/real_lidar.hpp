#pragma once
// Which relative pose rectifies KITTI right: the vision stage's estimate over the sequence against the
// calibration, judged by the Velodyne scans (depth::lidar_disparity_offset), and the vision stage on the
// pairs rectified by the calibration (no lens left in the loop). docs/vision.md, docs/real-data.md.
#include <cmath>
#include <string>
#include <vector>

#include "real_pairs.hpp"
#include "vision_eval.hpp"

namespace flexstereo::vision::test {

/// The sequence's median estimate: q = q_ref ⊗ Exp(per-axis median of log(q_ref⁻¹ q_est)), direction the
/// per-component median of the estimated directions (normalised), length |p_ref| (vision has no scale).
/// Pairs without a solution are left out; none: T_ref.
Pose median_estimate(const std::vector<PairOutcome>& v, const Pose& T_ref);

/// KITTI's pairs rectified with its calibration through KITTI's own R_rect_0x / P_rect_0x (every pixel
/// valid, no lens left): pinhole cameras at P_rect, T_c1_c2 = (I, (b, 0, 0)). Throws without them.
RealSequence rectified_by_calibration(const RealSequence& raw, const std::string& kitti_dir);

/// How far apart the rows of the calibration-rectified pairs are, measured without any pose solver:
/// corners of each rectified left image tracked into the right one (pyramidal Lucas-Kanade, forward-
/// backward checked), v_right - v_left. A calibration that is right about the tilt about the baseline
/// leaves 0; a uniform offset is a tilt of atan(offset / f_y).
struct RowOffset {
  int matches = 0;
  double median_px = NAN;                     // over every match of every pair
  double pair_median_p10_px = NAN, pair_median_p90_px = NAN;  // spread of the pairs' own medians
  double tilt_rad = NAN;                      // atan(median / f_y), about the rectified x axis
  std::vector<double> pair_median_px;         // each pair's own median, in the sequence's order
};
RowOffset rectified_row_offset(const RealSequence& rectified);

/// The calibration of `raw` with the rectified pairs' tilt removed: x_r1 = Rx(tilt) x_r2 + b in the
/// rectified frames, i.e. R_c1_c2 = R_rect_00^T Rx(tilt) R_rect_01 (direction unchanged).
Pose tilt_corrected_calibration(const RealSequence& raw, const std::string& kitti_dir, double tilt_rad);

/// Prints (stdout) the best depth mode's disparity minus f·B/z_lidar over KITTI's Velodyne scans with
/// the pair rectified by the calibration and by `T_estimate`. `depth_params`: depth_real.yaml.
void report_lidar_disparity(const std::string& kitti_dir, const Pose& T_estimate, const std::string& depth_params);

}  // namespace flexstereo::vision::test
