#pragma once
// Descriptor matching guided by the prior's epipolar geometry: every keypoint of image 1 is compared
// only with the keypoints of image 2 that lie in a band around its epipolar line under the prior mean,
// on the finite-depth side of its point at infinity. A spatial grid over image 2's normalised
// coordinates makes this a few hundred descriptor comparisons per keypoint instead of all of them.
#include <limits>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "flexstereo/vision/relative_pose.hpp"

namespace flexstereo::vision {

struct BandMatchOptions {
  double ratio = 0.8;       // Lowe ratio between the best and second-best candidate in the band
  bool cross_check = true;  // keep (i, j) only if i is also j's best among the keypoints whose band holds j
  double cell_rad = 0.03;   // grid cell size in normalised image-2 coordinates
  double max_parallax_rad = std::numeric_limits<double>::infinity();  // band length from infinity, as an angle
};

/// `f1`, `f2`: undistorted unit bearings of the keypoints (rows of `d1`, `d2`); `half_width_rad[i]`: the
/// band half-width of keypoint i of image 1, as an angle of image 2's bearing off the epipolar plane. `norm`: cv::NORM_HAMMING or cv::NORM_L2.
/// Returns DMatch(queryIdx = index in 1, trainIdx = index in 2, distance).
std::vector<cv::DMatch> match_in_epipolar_band(const cv::Mat& d1, const cv::Mat& d2, const Bearings& f1,
                                               const Bearings& f2, const CameraRelativePose& prior,
                                               const std::vector<double>& half_width_rad, int norm,
                                               const BandMatchOptions& options);

}  // namespace flexstereo::vision
