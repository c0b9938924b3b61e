#pragma once
// The remap tables that undistort and rectify one camera of a pair, rebuilt whenever the estimated
// baseline moves (on a flexing wing, most pairs). OpenCV's initUndistortRectifyMap evaluates the lens at
// every pixel; the map is smooth, so here it is evaluated exactly on a grid of nodes and interpolated
// between them, on a grid fine enough that the interpolation's error stays below a tolerance.
#include <opencv2/core.hpp>

namespace flexstereo::depth {

struct RectifyMapStats {
  int node_step_px = 1;        // grid step the map was interpolated on (1: exact at every pixel)
  double max_error_px = 0.0;   // largest interpolation error found at the cells' centres
};

/// Tables for cv::remap (CV_16SC2 + CV_16UC1) giving, for each pixel of the rectified image of `size`,
/// the raw image's pixel it samples: camera K with distortion D (radtan / none as
/// cv::initUndistortRectifyMap takes them, or equidistant with `fisheye`), turned by R, projected by
/// the left 3x3 of P; `raw_size`: the raw image's. tolerance_px > 0: nodes every 16 px, halved until
/// bilinear interpolation between them is within tolerance_px of the exact map at the centre of every
/// cell that samples the raw image (the tables' own step is 1/32 px); 0: the exact map at every pixel.
RectifyMapStats rectify_map(const cv::Matx33d& K, const cv::Mat& D, bool fisheye, const cv::Matx33d& R,
                            const cv::Matx34d& P, cv::Size size, cv::Size raw_size, double tolerance_px,
                            cv::Mat& map1, cv::Mat& map2);

}  // namespace flexstereo::depth
