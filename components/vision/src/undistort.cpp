#include "flexstereo/vision/undistort.hpp"

#include <opencv2/calib3d.hpp>

namespace flexstereo::vision {
namespace {

cv::Mat camera_matrix(const PinholeCamera& cam) {
  return (cv::Mat_<double>(3, 3) << cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0);
}

}  // namespace

Bearings undistorted_bearings(const PinholeCamera& cam, const std::vector<cv::Point2f>& px) {
  Bearings out;
  out.reserve(px.size());
  if (!cam.has_distortion() || px.empty()) {
    for (const cv::Point2f& p : px) out.push_back(cam.bearing(Eigen::Vector2d(p.x, p.y)));
    return out;
  }
  const cv::Mat K = camera_matrix(cam);
  const cv::Mat D(cam.distortion, true);
  std::vector<cv::Point2d> src(px.begin(), px.end()), dst;
  if (cam.distortion_model == DistortionModel::kEquidistant) {
    cv::fisheye::undistortPoints(src, dst, K, D);
  } else {
    // OpenCV's default 5 fixed-point iterations leave ~0.1 px in the corners of strong lenses
    // (KITTI's k1 = -0.37): iterate to convergence instead.
    cv::undistortPoints(src, dst, K, D, cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  }
  for (const cv::Point2d& p : dst) out.push_back(Vec3(p.x, p.y, 1.0).normalized());
  return out;
}

bool project_distorted(const PinholeCamera& cam, const Vec3& x_c, Eigen::Vector2d& uv) {
  if (x_c.z() <= 0.0) return false;
  if (!cam.has_distortion()) return cam.project(x_c, uv);
  const std::vector<cv::Point3d> obj{{x_c.x(), x_c.y(), x_c.z()}};
  std::vector<cv::Point2d> img;
  const cv::Mat K = camera_matrix(cam), D(cam.distortion, true), zero = cv::Mat::zeros(3, 1, CV_64F);
  if (cam.distortion_model == DistortionModel::kEquidistant) {
    cv::fisheye::projectPoints(obj, img, zero, zero, K, D);
  } else {
    cv::projectPoints(obj, zero, zero, K, D, img);
  }
  uv = Eigen::Vector2d(img[0].x, img[0].y);
  return true;
}

}  // namespace flexstereo::vision
