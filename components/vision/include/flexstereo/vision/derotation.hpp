#pragma once
// The right image turned into the left camera's orientation: every pixel of camera 1's raw grid shows
// what camera 2 sees along the same ray rotated by R_c1_c2 (the infinite homography K2 R^T K1^-1, with
// both lenses). A far point then sits at the same pixel in both, a nearer one is shifted by its
// disparity, and the window around a feature looks as in the left image. Lucas-Kanade's translation-
// only model assumes exactly that; on the paper's rig (cameras toed in by 8 degrees each) the raw right
// window is rotated, sheared and scaled against the left one, and refining in it biases the match.
#include <vector>

#include <opencv2/core.hpp>

#include "flexstereo/common/camera.hpp"
#include "flexstereo/vision/undistort.hpp"

namespace flexstereo::vision {

class Derotation {
 public:
  Derotation() = default;
  /// Tabulates the warp (one lookup per pixel of camera 1; built when the prior changes, not per pair).
  Derotation(const PinholeCamera& cam1, const BearingTable& bearings1, const PinholeCamera& cam2, const Mat3& R_c1_c2);
  bool empty() const { return map_xy_.empty(); }
  /// `right` (camera 2's raw image) on camera 1's grid, bilinear; black where camera 2 does not see.
  void warp(const cv::Mat& right, cv::Mat& out) const;
  /// Raw pixels of camera 2 -> the warped image's pixels, and back. NaN where a point does not map
  /// (behind the other camera).
  std::vector<cv::Point2f> to_warped(const BearingTable& bearings2, const std::vector<cv::Point2f>& px2) const;
  std::vector<cv::Point2f> from_warped(const BearingTable& bearings1, const std::vector<cv::Point2f>& w) const;

 private:
  PinholeCamera cam1_, cam2_;
  Mat3 R_c1_c2_ = Mat3::Identity();
  cv::Mat map_xy_, map_fraction_;  // cv::convertMaps fixed-point form (CV_16SC2 + CV_16UC1): the fast remap
};

}  // namespace flexstereo::vision
