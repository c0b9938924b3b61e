#include "flexstereo/depth/rectify_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace flexstereo::depth {
namespace {

constexpr int kFirstStepPx = 16;

void exact_map(const cv::Matx33d& K, const cv::Mat& D, bool fisheye, const cv::Matx33d& R, const cv::Matx33d& P,
               cv::Size size, int type, cv::Mat& m1, cv::Mat& m2) {
  if (fisheye) {
    cv::fisheye::initUndistortRectifyMap(K, D, R, P, size, type, m1, m2);
  } else {
    cv::initUndistortRectifyMap(K, D, R, P, size, type, m1, m2);
  }
}

// P seen from a grid whose pixel (i, j) is the image's pixel (step i + offset, step j + offset).
cv::Matx33d on_grid(const cv::Matx34d& P, double step, double offset) {
  const cv::Matx33d S(1.0 / step, 0.0, -offset / step, 0.0, 1.0 / step, -offset / step, 0.0, 0.0, 1.0);
  return S * P.get_minor<3, 3>(0, 0);
}

// The tables, by bilinear interpolation of the node maps gx, gy (node (i, j) at pixel (step i, step j)):
// row by row, each row in float, then to OpenCV's fixed point by cv::convertMaps.
void interpolate(const cv::Mat& gx, const cv::Mat& gy, int step, cv::Size size, cv::Mat& map1, cv::Mat& map2) {
  map1.create(size, CV_16SC2);
  map2.create(size, CV_16UC1);
  const int nx = gx.cols;
  std::vector<float> rx(nx), ry(nx), ox(size.width), oy(size.width);
  const float inv_step = 1.0f / static_cast<float>(step);
  for (int v = 0; v < size.height; ++v) {
    const int j = std::min(v / step, gx.rows - 2);
    const float t = static_cast<float>(v - j * step) * inv_step;
    const float *x0 = gx.ptr<float>(j), *x1 = gx.ptr<float>(j + 1);
    const float *y0 = gy.ptr<float>(j), *y1 = gy.ptr<float>(j + 1);
    for (int i = 0; i < nx; ++i) {
      rx[i] = x0[i] + t * (x1[i] - x0[i]);
      ry[i] = y0[i] + t * (y1[i] - y0[i]);
    }
    for (int i = 0; i + 1 < nx; ++i) {
      const int u0 = i * step, n = std::min(step, size.width - u0);
      const float dx = (rx[i + 1] - rx[i]) * inv_step, dy = (ry[i + 1] - ry[i]) * inv_step;
      for (int k = 0; k < n; ++k) {
        ox[u0 + k] = rx[i] + static_cast<float>(k) * dx;
        oy[u0 + k] = ry[i] + static_cast<float>(k) * dy;
      }
    }
    if ((nx - 1) * step < size.width) {  // the last pixel sits on the last node
      ox[size.width - 1] = rx[nx - 1];
      oy[size.width - 1] = ry[nx - 1];
    }
    cv::Mat row1 = map1.row(v), row2 = map2.row(v);
    cv::convertMaps(cv::Mat(1, size.width, CV_32FC1, ox.data()), cv::Mat(1, size.width, CV_32FC1, oy.data()), row1,
                    row2, CV_16SC2);
  }
}

// Largest distance between the exact map at the cells' centres and the mean of their four nodes (what
// bilinear interpolation gives there), over the cells that sample the raw image: where a rectified view
// reaches beyond the lens's field, a radtan polynomial folds over, and those pixels are black anyway.
double centre_error(const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& cx, const cv::Mat& cy, cv::Size raw) {
  // A bilinear sample at x reads pixels floor(x) and floor(x) + 1, so it touches the image for x in
  // (-1, width); one pixel of margin beyond that.
  auto inside = [&](float x, float y) { return x > -2.0f && y > -2.0f && x < raw.width + 1.0f && y < raw.height + 1.0f; };
  double worst = 0.0;
  for (int j = 0; j < cx.rows; ++j) {
    for (int i = 0; i < cx.cols; ++i) {
      if (!(inside(cx.at<float>(j, i), cy.at<float>(j, i)) || inside(gx.at<float>(j, i), gy.at<float>(j, i)) ||
            inside(gx.at<float>(j, i + 1), gy.at<float>(j, i + 1)) ||
            inside(gx.at<float>(j + 1, i), gy.at<float>(j + 1, i)) ||
            inside(gx.at<float>(j + 1, i + 1), gy.at<float>(j + 1, i + 1)))) {
        continue;
      }
      const float ix = 0.25f * (gx.at<float>(j, i) + gx.at<float>(j, i + 1) + gx.at<float>(j + 1, i) +
                                gx.at<float>(j + 1, i + 1));
      const float iy = 0.25f * (gy.at<float>(j, i) + gy.at<float>(j, i + 1) + gy.at<float>(j + 1, i) +
                                gy.at<float>(j + 1, i + 1));
      const double e = std::hypot(ix - cx.at<float>(j, i), iy - cy.at<float>(j, i));
      worst = std::isfinite(e) ? std::max(worst, e) : std::numeric_limits<double>::infinity();
    }
  }
  return worst;
}

}  // namespace

RectifyMapStats rectify_map(const cv::Matx33d& K, const cv::Mat& D, bool fisheye, const cv::Matx33d& R,
                            const cv::Matx34d& P, cv::Size size, cv::Size raw_size, double tolerance_px,
                            cv::Mat& map1, cv::Mat& map2) {
  RectifyMapStats stats;
  if (tolerance_px > 0.0) {
    for (int step = std::min(kFirstStepPx, std::max(size.width, size.height) / 2); step >= 2; step /= 2) {
      const cv::Size nodes((size.width - 1 + step - 1) / step + 1, (size.height - 1 + step - 1) / step + 1);
      if (nodes.width < 2 || nodes.height < 2) continue;
      cv::Mat gx, gy, cx, cy;
      exact_map(K, D, fisheye, R, on_grid(P, step, 0.0), nodes, CV_32FC1, gx, gy);
      exact_map(K, D, fisheye, R, on_grid(P, step, 0.5 * step), cv::Size(nodes.width - 1, nodes.height - 1),
                CV_32FC1, cx, cy);
      const double err = centre_error(gx, gy, cx, cy, raw_size);
      if (err > tolerance_px) continue;
      interpolate(gx, gy, step, size, map1, map2);
      stats.node_step_px = step;
      stats.max_error_px = err;
      return stats;
    }
  }
  exact_map(K, D, fisheye, R, P.get_minor<3, 3>(0, 0), size, CV_16SC2, map1, map2);
  return stats;
}

}  // namespace flexstereo::depth
