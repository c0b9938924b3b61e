#pragma once
// The depth stage on real, already rectified pairs with ground truth: Middlebury 2003 (teddy, cones;
// quarter size: im2 = left, im6 = right, disp2.pgm = disparity of im2 ×4, 0 = unknown).
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "flexstereo/depth/stereo_depth.hpp"

namespace flexstereo::depth {

struct DisparityScore {
  size_t n_gt = 0;            // pixels with known ground truth
  size_t n_valid = 0;         // ... of which the estimate is valid
  size_t n_bad = 0;           // ... of which |d - d_gt| > threshold
  double density = 0.0;       // n_valid / n_gt
  double bad_rate = 0.0;      // n_bad / n_valid (Middlebury "bad pixels" over estimated pixels)
  double bad_rate_all = 0.0;  // (n_bad + n_gt - n_valid) / n_gt (invalid counted as bad)
};

/// disparity_px CV_32FC1 (values < min_valid_px are invalid), gt_px CV_32FC1 (<= 0 unknown).
DisparityScore score_disparity(const cv::Mat& disparity_px, const cv::Mat& gt_px, float min_valid_px,
                               double bad_threshold_px = 1.0);

struct MiddleburyResult {
  std::string scene;
  DisparityScore ours, bare;   // StereoDepth (rectify + match + depth) vs bare cv::StereoMatcher
  double depth_disparity_consistency_px = 0.0;  // max |f·b/z - d| over valid pixels (depth is right)
};

/// Runs StereoDepth on DIR/{im2,im6}.png with an identity-rotation rig (rectification is then the
/// identity) and the bare matcher with the same options; throws std::runtime_error naming missing files.
MiddleburyResult evaluate_middlebury_scene(const std::string& scene_dir, const DepthOptions& options,
                                           double bad_threshold_px = 1.0);

/// Options used for Middlebury unless overridden: the defaults with disparity_range 64 (scene max ≈ 60).
DepthOptions middlebury_default_options();

}  // namespace flexstereo::depth
