#include "flexstereo/vision/derotation.hpp"

#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

namespace flexstereo::vision {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Raw pixels of `cam` of the points `x` (any scale), NaN for a point not in front of it.
std::vector<cv::Point2f> project_in_front(const PinholeCamera& cam, const std::vector<Vec3>& x) {
  const std::vector<cv::Point2d> uv = project_distorted(cam, x);
  std::vector<cv::Point2f> out(x.size(), cv::Point2f(kNaN, kNaN));
  for (size_t i = 0; i < x.size(); ++i)
    if (x[i].z() > 0.0 && std::isfinite(uv[i].x) && std::isfinite(uv[i].y)) out[i] = cv::Point2f(uv[i]);
  return out;
}

// R applied to every bearing of `px` (NaN pixels stay NaN).
std::vector<Vec3> rotated(const BearingTable& bearings, const std::vector<cv::Point2f>& px, const Mat3& R) {
  std::vector<Vec3> x = bearings(px);
  for (size_t i = 0; i < x.size(); ++i)
    x[i] = std::isfinite(px[i].x) && std::isfinite(px[i].y) ? Vec3(R * x[i]) : Vec3(0, 0, -1);
  return x;
}

}  // namespace

Derotation::Derotation(const PinholeCamera& cam1, const BearingTable& bearings1, const PinholeCamera& cam2,
                       const Mat3& R_c1_c2)
    : cam1_(cam1), cam2_(cam2), R_c1_c2_(R_c1_c2) {
  std::vector<cv::Point2f> grid;
  grid.reserve(size_t(cam1.width) * cam1.height);
  for (int v = 0; v < cam1.height; ++v)
    for (int u = 0; u < cam1.width; ++u) grid.emplace_back(float(u), float(v));
  // x_c2 = R^T x_c1 for a point at infinity along the left pixel's ray.
  const std::vector<cv::Point2f> px2 = project_in_front(cam2, rotated(bearings1, grid, R_c1_c2.transpose()));
  cv::Mat map(cam1.height, cam1.width, CV_32FC2);
  for (int v = 0; v < cam1.height; ++v) {
    auto* row = map.ptr<cv::Point2f>(v);
    for (int u = 0; u < cam1.width; ++u) {
      const cv::Point2f p = px2[size_t(v) * cam1.width + u];
      row[u] = std::isfinite(p.x) ? p : cv::Point2f(-1e4f, -1e4f);  // outside: the border colour
    }
  }
  cv::convertMaps(map, cv::Mat(), map_xy_, map_fraction_, CV_16SC2);
}

void Derotation::warp(const cv::Mat& right, cv::Mat& out) const {
  cv::remap(right, out, map_xy_, map_fraction_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
}

std::vector<cv::Point2f> Derotation::to_warped(const BearingTable& bearings2, const std::vector<cv::Point2f>& px2) const {
  return project_in_front(cam1_, rotated(bearings2, px2, R_c1_c2_));
}

std::vector<cv::Point2f> Derotation::from_warped(const BearingTable& bearings1, const std::vector<cv::Point2f>& w) const {
  return project_in_front(cam2_, rotated(bearings1, w, R_c1_c2_.transpose()));
}

}  // namespace flexstereo::vision
