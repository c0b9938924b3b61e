#include "flexstereo/vision/undistort.hpp"

#include <cmath>
#include <limits>

#include <opencv2/calib3d.hpp>

namespace flexstereo::vision {

cv::Mat camera_matrix(const PinholeCamera& cam) {
  return (cv::Mat_<double>(3, 3) << cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0);
}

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

BearingTable::BearingTable(const PinholeCamera& cam) : cam_(cam) {
  if (!cam.has_distortion()) return;
  // One node beyond each edge, so every pixel of the image (and a sub-pixel step past it) interpolates.
  nx_ = cam.width / kGridPx + 3;
  ny_ = cam.height / kGridPx + 3;
  std::vector<cv::Point2f> px;
  px.reserve(static_cast<size_t>(nx_) * ny_);
  for (int j = 0; j < ny_; ++j) {
    for (int i = 0; i < nx_; ++i) px.emplace_back(static_cast<float>(kGridPx * (i - 1)), static_cast<float>(kGridPx * (j - 1)));
  }
  nodes_ = undistorted_bearings(cam, px);
  // Each cell is used only where its bilinear bearing at the centre is within kMaxErrorPx of the exact
  // one, and its corners reproject to their pixels. Near where a strong lens folds over (its outer rim
  // has no ray) the undistortion grows steep, then has no preimage: those cells take the exact path.
  const std::vector<cv::Point2d> back = project_distorted(cam, nodes_);
  std::vector<bool> node_ok(nodes_.size());
  for (size_t k = 0; k < nodes_.size(); ++k) {
    node_ok[k] = nodes_[k].allFinite() && std::hypot(back[k].x - px[k].x, back[k].y - px[k].y) < kMaxErrorPx;
  }
  std::vector<cv::Point2f> centres;
  centres.reserve(static_cast<size_t>(nx_ - 1) * (ny_ - 1));
  for (int j = 0; j + 1 < ny_; ++j) {
    for (int i = 0; i + 1 < nx_; ++i) centres.push_back(px[static_cast<size_t>(j) * nx_ + i] + cv::Point2f(0.5f, 0.5f) * kGridPx);
  }
  const Bearings exact = undistorted_bearings(cam, centres);
  cell_ok_.resize(centres.size());
  for (int j = 0; j + 1 < ny_; ++j) {
    for (int i = 0; i + 1 < nx_; ++i) {
      const size_t c = static_cast<size_t>(j) * nx_ + i, cell = static_cast<size_t>(j) * (nx_ - 1) + i;
      const Vec3 mid = (nodes_[c] + nodes_[c + 1] + nodes_[c + nx_] + nodes_[c + nx_ + 1]).normalized();
      cell_ok_[cell] = node_ok[c] && node_ok[c + 1] && node_ok[c + nx_] && node_ok[c + nx_ + 1] &&
                       (mid - exact[cell]).norm() * cam.fx < kMaxErrorPx;
    }
  }
}

Bearings BearingTable::operator()(const std::vector<cv::Point2f>& px) const {
  if (nx_ == 0) return undistorted_bearings(cam_, px);
  Bearings out(px.size());
  std::vector<cv::Point2f> off_grid;
  std::vector<size_t> off_index;
  for (size_t k = 0; k < px.size(); ++k) {
    const double u = px[k].x / kGridPx + 1.0, v = px[k].y / kGridPx + 1.0;
    const int i = static_cast<int>(std::floor(u)), j = static_cast<int>(std::floor(v));
    if (!(i >= 0 && j >= 0 && i + 1 < nx_ && j + 1 < ny_) || !cell_ok_[static_cast<size_t>(j) * (nx_ - 1) + i]) {
      off_grid.push_back(px[k]);
      off_index.push_back(k);
      continue;
    }
    const double a = u - i, b = v - j;
    const Vec3* n = &nodes_[static_cast<size_t>(j) * nx_ + i];
    out[k] = ((1 - b) * ((1 - a) * n[0] + a * n[1]) + b * ((1 - a) * n[nx_] + a * n[nx_ + 1])).normalized();
  }
  if (!off_grid.empty()) {
    const Bearings exact = undistorted_bearings(cam_, off_grid);
    for (size_t k = 0; k < exact.size(); ++k) out[off_index[k]] = exact[k];
  }
  return out;
}

std::vector<cv::Point2d> project_distorted(const PinholeCamera& cam, const std::vector<Vec3>& x_c) {
  std::vector<cv::Point2d> img;
  if (x_c.empty()) return img;
  if (!cam.has_distortion()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    img.reserve(x_c.size());
    for (const Vec3& x : x_c) {
      Eigen::Vector2d uv;
      img.push_back(cam.project(x, uv) ? cv::Point2d(uv.x(), uv.y()) : cv::Point2d(nan, nan));
    }
    return img;
  }
  std::vector<cv::Point3d> obj;
  obj.reserve(x_c.size());
  for (const Vec3& x : x_c) obj.emplace_back(x.x(), x.y(), x.z());
  const cv::Mat K = camera_matrix(cam), D(cam.distortion, true), zero = cv::Mat::zeros(3, 1, CV_64F);
  if (cam.distortion_model == DistortionModel::kEquidistant) {
    cv::fisheye::projectPoints(obj, img, zero, zero, K, D);
  } else {
    cv::projectPoints(obj, zero, zero, K, D, img);
  }
  return img;
}

namespace {
// The ray of the same model with its coefficients zero: the pinhole's for radtan, r = theta for
// equidistant (a fisheye's own projection is not a correction, only its k1..k4 are).
Vec3 unbent_ray(const PinholeCamera& cam, const cv::Point2f& px) {
  Vec3 base = cam.bearing(Eigen::Vector2d(px.x, px.y));
  if (cam.distortion_model == DistortionModel::kEquidistant) {
    const double mx = (px.x - cam.cx) / cam.fx, my = (px.y - cam.cy) / cam.fy, theta = std::hypot(mx, my);
    if (theta > 0.0) base = Vec3(std::sin(theta) * mx / theta, std::sin(theta) * my / theta, std::cos(theta));
  }
  return base;
}
}  // namespace

double lens_bend_rad(const PinholeCamera& cam, const cv::Point2f& px, const Vec3& bearing) {
  if (!cam.has_distortion()) return 0.0;
  const Vec3 base = unbent_ray(cam, px);
  return std::atan2(base.cross(bearing).norm(), base.dot(bearing));
}

Vec3 lens_bend(const PinholeCamera& cam, const cv::Point2f& px, const Vec3& bearing) {
  if (!cam.has_distortion()) return Vec3::Zero();
  const Vec3 base = unbent_ray(cam, px);
  // Tangent at `bearing`, pointing away from the unbent ray, as long as the angle between them.
  const Vec3 away = bearing * bearing.dot(base) - base;
  const double n = away.norm();
  if (!(n > 1e-15)) return Vec3::Zero();
  return away / n * std::atan2(base.cross(bearing).norm(), base.dot(bearing));
}

bool project_distorted(const PinholeCamera& cam, const Vec3& x_c, Eigen::Vector2d& uv) {
  if (x_c.z() <= 0.0) return false;
  if (!cam.has_distortion()) return cam.project(x_c, uv);
  const cv::Point2d p = project_distorted(cam, std::vector<Vec3>{x_c})[0];
  uv = Eigen::Vector2d(p.x, p.y);
  return true;
}

}  // namespace flexstereo::vision
