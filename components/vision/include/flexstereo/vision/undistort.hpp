#pragma once
// Raw (distorted) pixels -> unit bearing vectors of the ideal pinhole camera, with OpenCV's iterative
// undistortion: cv::undistortPoints for radtan (plumb_bob), cv::fisheye::undistortPoints for equidistant.
#include <vector>

#include <opencv2/core.hpp>

#include "flexstereo/common/camera.hpp"
#include "flexstereo/vision/relative_pose.hpp"

namespace flexstereo::vision {

/// Unit bearings of raw pixels of `cam` (no distortion: PinholeCamera::bearing). Never throws for a
/// camera that passed PinholeCamera::validate.
Bearings undistorted_bearings(const PinholeCamera& cam, const std::vector<cv::Point2f>& px);

/// Raw pixel of a point in the camera frame, with the camera's distortion (the inverse of the above;
/// used by tests and to render distorted images).
bool project_distorted(const PinholeCamera& cam, const Vec3& x_c, Eigen::Vector2d& uv);

}  // namespace flexstereo::vision
