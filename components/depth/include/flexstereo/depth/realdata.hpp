#pragma once
// The depth stage on real, unrectified and distorted stereo recordings (dataset::RealStereoSequence):
// rectification quality (vertical disparity of matched features), depth maps, and for KITTI the depth
// against Velodyne points, next to bare OpenCV matchers on the same rectified pairs (docs/real-data.md).
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "flexstereo/dataset/real_stereo.hpp"
#include "flexstereo/depth/lidar_disparity.hpp"
#include "flexstereo/depth/stereo_depth.hpp"

namespace flexstereo::depth {

/// |v_left - v_right| [px] of SIFT matches (Lowe ratio test, horizontal disparity in [0, max_disparity_px]),
/// each refined by Lucas-Kanade patch alignment (21 px window) and kept if tracking back returns to
/// within 0.1 px of the left point.
struct VerticalDisparity {
  std::vector<float> abs_dy_px;
  std::vector<float> dy_px;          // signed v_right - v_left
  std::vector<cv::Point2f> left_px;  // where (left image)
  std::vector<float> dx_px;          // horizontal disparity
  double median_px = NAN, p90_px = NAN;
};
VerticalDisparity vertical_disparity(const cv::Mat& left, const cv::Mat& right, double ratio, double max_disparity_px);

/// Depth against lidar points at [min_range_m, max_range_m] that fall inside the rectified left view.
struct LidarScore {
  size_t n_points = 0;           // lidar points in range and in view
  size_t n_covered = 0;          // ... where the method has a depth
  double coverage = 0.0;         // n_covered / n_points
  double median_rel_error = NAN; // median |z - z_lidar| / z_lidar over covered points
  double median_signed_error_m = NAN;  // median z - z_lidar (a time offset shows as a bias)
};

/// A bare OpenCV matcher as a user would set it up (no flexstereo options).
struct BareMatcher {
  std::string name;  // "sgbm" / "bm"
  cv::Ptr<cv::StereoMatcher> matcher;
};
/// OpenCV's stereo_match sample settings: SGBM block 5 (P1 = 8·5², P2 = 32·5², preFilterCap 63,
/// uniqueness 10, speckle 100/32, disp12MaxDiff 1); BM block 15 (preFilterCap 31, texture 10, uniqueness 15,
/// speckle 100/32, disp12MaxDiff 1); both with `num_disparities`.
std::vector<BareMatcher> bare_opencv_matchers(int num_disparities);

struct RealDataOptions {
  DepthOptions default_mode;   // bringup/params/depth.yaml
  DepthOptions best_mode;      // bringup/params/depth_real.yaml
  double match_ratio = 0.75;   // Lowe ratio for the vertical-disparity features
  double lidar_min_range_m = 5.0, lidar_max_range_m = 40.0;
  std::string figures_dir;     // PNG figures go here ("" = none)
  int figure_pair = -1;        // pair index shown in the figures (-1: the first pair with a lidar scan, else 0)
  int pair_stride = 1;         // evaluate every Nth pair (pairs with a lidar scan always)
};

struct MethodLidarResult {
  std::string method;  // "flexstereo best", "flexstereo default", "bare sgbm", "bare bm"
  LidarScore score;    // all scans pooled
};

struct SequenceResult {
  std::string name;
  size_t n_pairs = 0;          // pairs evaluated
  VerticalDisparity rectified;  // all pairs pooled, after flexstereo rectification with the calibration
  VerticalDisparity raw;        // the same matcher on the raw images (no undistortion, no rectification)
  VerticalDisparity official;   // KITTI only: with KITTI's own rectification (R_rect_0x, P_rect_0x)
  double f_rect_px = 0.0;       // rectified focal length of flexstereo's rectification
  double f_official_px = 0.0;   // ... of the official one (KITTI)
  std::vector<std::pair<std::string, double>> per_pair_median_dy_px;
  double best_valid_fraction = 0.0, default_valid_fraction = 0.0;  // of the left image, mean over pairs
  std::vector<MethodLidarResult> lidar;  // empty without lidar
  // Best mode's disparity minus f·B/z_lidar with the calibration's rectification (n_points = 0 without
  // lidar): the calibration's own pan (convergence) error, lidar_disparity.hpp.
  LidarDisparityOffset lidar_disparity;
  // The shape of `rectified`'s signed vertical disparity (lidar_disparity.hpp): its X·Y term is the pan a
  // pose estimator would put on the calibration.
  VerticalPanFit rectified_pan;
  size_t n_lidar_scans = 0;
  std::vector<std::string> figures;
};

/// Runs everything on one sequence (lidar from dataset::read_kitti_velodyne(dir) when present).
SequenceResult evaluate_real_sequence(const std::string& dir, const RealDataOptions& options);

}  // namespace flexstereo::depth
