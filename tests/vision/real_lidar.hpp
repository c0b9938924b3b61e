#pragma once
// Which relative pose rectifies KITTI right: the vision stage's estimate over the sequence against the
// calibration, judged by the Velodyne scans (depth::lidar_disparity_offset), and the vision stage on the
// pairs rectified by the calibration (no lens left in the loop). docs/vision.md, docs/real-data.md.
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

/// Prints (stdout) the best depth mode's disparity minus f·B/z_lidar over KITTI's Velodyne scans with
/// the pair rectified by the calibration and by `T_estimate`. `depth_params`: depth_real.yaml.
void report_lidar_disparity(const std::string& kitti_dir, const Pose& T_estimate, const std::string& depth_params);

}  // namespace flexstereo::vision::test
