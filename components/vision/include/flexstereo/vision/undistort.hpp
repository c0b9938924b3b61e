#pragma once
// Raw (distorted) pixels -> unit bearing vectors of the ideal pinhole camera, with OpenCV's iterative
// undistortion: cv::undistortPoints for radtan (plumb_bob), cv::fisheye::undistortPoints for equidistant.
#include <vector>

#include <opencv2/core.hpp>

#include "flexstereo/common/camera.hpp"
#include "flexstereo/vision/relative_pose.hpp"

namespace flexstereo::vision {

/// OpenCV's 3×3 camera matrix K (CV_64F) of `cam`.
cv::Mat camera_matrix(const PinholeCamera& cam);

/// Unit bearings of raw pixels of `cam` (no distortion: PinholeCamera::bearing). Never throws for a
/// camera that passed PinholeCamera::validate.
Bearings undistorted_bearings(const PinholeCamera& cam, const std::vector<cv::Point2f>& px);

/// undistorted_bearings of one camera, tabulated once: OpenCV's iterative undistortion costs ~5 us
/// per point (two images' keypoints every pair), a bilinear lookup of the bearing on a grid of
/// kGridPx pixels costs ~50 ns and is within 0.01 px of it (the lens is smooth over a few pixels;
/// each cell is checked when tabulated). Pixels off the grid, or in a cell that fails, take the exact path.
class BearingTable {
 public:
  static constexpr int kGridPx = 4;
  static constexpr double kMaxErrorPx = 5e-3;  // a cell interpolating worse takes the exact path
  explicit BearingTable(const PinholeCamera& cam);
  Bearings operator()(const std::vector<cv::Point2f>& px) const;

 private:
  PinholeCamera cam_;
  int nx_ = 0, ny_ = 0;       // grid nodes; 0 = no table (a pinhole camera needs none)
  std::vector<Vec3> nodes_;   // bearing at pixel (kGridPx i - kGridPx, kGridPx j - kGridPx), row-major
  std::vector<bool> cell_ok_; // the cell interpolates within kMaxErrorPx, row-major (nx_ - 1 per row)
};

/// Angle [rad] between `bearing`, the lens model's ray for raw pixel `px`, and the ray the same model
/// gives with its distortion coefficients zero (radtan: the ideal pinhole; equidistant: r = theta): how far
/// the coefficients bend the ray there (0 for a pinhole camera). An error in them moves a bearing by a
/// share of this angle.
double lens_bend_rad(const PinholeCamera& cam, const cv::Point2f& px, const Vec3& bearing);
/// The same bend as a vector tangent to the unit sphere at `bearing`: its direction is the one the
/// coefficients moved the ray in, its length lens_bend_rad (zero for a pinhole camera).
Vec3 lens_bend(const PinholeCamera& cam, const cv::Point2f& px, const Vec3& bearing);

/// Raw pixel of a point in the camera frame, with the camera's distortion (the inverse of the above;
/// used by tests and to render distorted images).
bool project_distorted(const PinholeCamera& cam, const Vec3& x_c, Eigen::Vector2d& uv);
/// The same for many points. A distorted camera projects every point through its model (callers drop
/// points behind the camera); a pinhole one gives NaN for them.
std::vector<cv::Point2d> project_distorted(const PinholeCamera& cam, const std::vector<Vec3>& x_c);

}  // namespace flexstereo::vision
