// Pose and depth metrics of the paper's evaluation (docs/evaluation.md).
#include "flexstereo/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace flexstereo::eval {

PoseErrorSeries pose_errors(const std::vector<StampedPose>& truth, const std::vector<StampedPose>& estimates) {
  PoseErrorSeries s;
  s.t_ns.reserve(estimates.size());
  s.delta.reserve(estimates.size());
  for (const StampedPose& e : estimates) {
    const auto T_true = dataset::interpolate_pose(truth, e.t_ns);
    if (!T_true) continue;
    s.t_ns.push_back(e.t_ns);
    s.delta.push_back(pose_error(*T_true, e.T));
  }
  return s;
}

Vec6 rmse_per_axis(const std::vector<Vec6>& delta) {
  if (delta.empty()) throw std::invalid_argument("rmse_per_axis: empty error series");
  Vec6 acc = Vec6::Zero();
  for (const Vec6& d : delta) acc += d.cwiseAbs2();
  return (acc / double(delta.size())).cwiseSqrt();
}

Pose mean_pose(const std::vector<StampedPose>& poses) {
  if (poses.empty()) throw std::invalid_argument("mean_pose: empty pose series");
  std::vector<Quat> qs;
  Vec3 p = Vec3::Zero();
  for (const StampedPose& s : poses) {
    qs.push_back(s.T.q);
    p += s.T.p;
  }
  return Pose(mean_quaternion(qs), p / double(poses.size()));
}

Vec6 deviation_sigma(const std::vector<StampedPose>& truth, const Pose& T_mu) {
  if (truth.size() < 2) throw std::invalid_argument("deviation_sigma: need at least two poses");
  Vec6 sum = Vec6::Zero(), sum2 = Vec6::Zero();
  for (const StampedPose& s : truth) {
    const Vec6 d = pose_error(T_mu, s.T);
    sum += d;
    sum2 += d.cwiseAbs2();
  }
  const double n = double(truth.size());
  const Vec6 mu = sum / n;
  return ((sum2 / n - mu.cwiseAbs2()).cwiseMax(0.0) * (n / (n - 1.0))).cwiseSqrt();
}

std::vector<double> normalised_errors(const std::vector<Vec6>& delta, const Vec6& sigma) {
  if (!(sigma.array() > 0.0).all() || !sigma.allFinite()) {
    throw std::invalid_argument("normalised_errors: every sigma must be finite and > 0");
  }
  std::vector<double> e;
  e.reserve(delta.size());
  for (const Vec6& d : delta) e.push_back(d.cwiseQuotient(sigma).norm() / std::sqrt(6.0));
  return e;
}

DepthComparison compare_depth(const cv::Mat& D_ref, const cv::Mat& D_est) {
  if (D_ref.type() != CV_32FC1 || D_est.type() != CV_32FC1 || D_ref.size() != D_est.size()) {
    throw std::invalid_argument("compare_depth: need two CV_32FC1 depth maps of the same size");
  }
  DepthComparison c;
  double sq = 0.0;
  for (int v = 0; v < D_ref.rows; ++v) {
    const float* a = D_ref.ptr<float>(v);
    const float* b = D_est.ptr<float>(v);
    for (int u = 0; u < D_ref.cols; ++u) {
      if (!(std::isfinite(a[u]) && a[u] > 0.f)) continue;  // paper: only pixels valid in D count
      ++c.n_ref_valid;
      if (std::isfinite(b[u]) && b[u] > 0.f) {
        ++c.n_both_valid;
        const double d = double(a[u]) - double(b[u]);
        sq += d * d;
      } else {
        ++c.n_missing;
      }
    }
  }
  if (c.n_ref_valid) c.incomplete = double(c.n_missing) / double(c.n_ref_valid);
  if (c.n_both_valid) c.dz_rms_m = std::sqrt(sq / double(c.n_both_valid));
  return c;
}

StereoVisibility::StereoVisibility(const PinholeCamera& cam1, const PinholeCamera& cam2)
    : cam1_(cam1), cam2_(cam2), bearings1_(cam1) {}

cv::Mat StereoVisibility::mask(const cv::Mat& rendered_left, const Pose& T_c1_c2, double occlusion_tolerance) const {
  const PinholeCamera &cam1 = cam1_, &cam2 = cam2_;
  if (rendered_left.type() != CV_32FC1 || rendered_left.cols != cam1.width || rendered_left.rows != cam1.height) {
    throw std::invalid_argument("StereoVisibility: need a CV_32FC1 depth map of camera 1's size");
  }
  std::vector<cv::Point2f> px;
  std::vector<float> z1;
  for (int v = 0; v < rendered_left.rows; ++v) {
    const float* d = rendered_left.ptr<float>(v);
    for (int u = 0; u < rendered_left.cols; ++u) {
      if (std::isfinite(d[u]) && d[u] > 0.f) {
        px.emplace_back(static_cast<float>(u), static_cast<float>(v));
        z1.push_back(d[u]);
      }
    }
  }
  const vision::Bearings f1 = bearings1_(px);
  const Pose T_c2_c1 = T_c1_c2.inverse();
  std::vector<Vec3> X2(px.size());
  for (size_t k = 0; k < px.size(); ++k) X2[k] = T_c2_c1.transform(f1[k] * (z1[k] / f1[k].z()));
  const std::vector<cv::Point2d> uv2 = vision::project_distorted(cam2, X2);
  // Nearest-pixel z-buffer of the right view, then the visibility test of every left point.
  cv::Mat zbuf(cam2.height, cam2.width, CV_32FC1, cv::Scalar(std::numeric_limits<float>::infinity()));
  std::vector<int> at(X2.size(), -1);
  for (size_t k = 0; k < X2.size(); ++k) {
    if (!(X2[k].z() > 0.0 && std::isfinite(uv2[k].x) && std::isfinite(uv2[k].y))) continue;
    const int u = static_cast<int>(std::lround(uv2[k].x)), v = static_cast<int>(std::lround(uv2[k].y));
    if (u < 0 || v < 0 || u >= cam2.width || v >= cam2.height) continue;
    at[k] = v * cam2.width + u;
    float& z = zbuf.at<float>(v, u);
    z = std::min(z, static_cast<float>(X2[k].z()));
  }
  cv::Mat mask(rendered_left.size(), CV_8UC1, cv::Scalar(0));
  for (size_t k = 0; k < X2.size(); ++k) {
    if (at[k] < 0) continue;
    const float zn = zbuf.ptr<float>()[at[k]];
    if (X2[k].z() <= zn * (1.0 + occlusion_tolerance)) {
      mask.at<uchar>(static_cast<int>(px[k].y), static_cast<int>(px[k].x)) = 255;
    }
  }
  return mask;
}

DepthCoverage depth_coverage(const cv::Mat& rendered_left, const cv::Mat& visible, const cv::Mat& D_est,
                             const std::vector<double>& band_edges_m) {
  if (rendered_left.type() != CV_32FC1 || D_est.type() != CV_32FC1 || visible.type() != CV_8UC1 ||
      rendered_left.size() != D_est.size() || visible.size() != D_est.size()) {
    throw std::invalid_argument("depth_coverage: need CV_32FC1 rendered and estimated depth and a CV_8UC1 mask of one size");
  }
  DepthCoverage c;
  c.band_edges_m = band_edges_m;
  c.can.assign(band_edges_m.size() + 1, 0);
  c.covered.assign(band_edges_m.size() + 1, 0);
  double sq = 0.0, abs_sum = 0.0, rel_sum = 0.0;
  for (int v = 0; v < D_est.rows; ++v) {
    const float* r = rendered_left.ptr<float>(v);
    const float* e = D_est.ptr<float>(v);
    const uchar* m = visible.ptr<uchar>(v);
    for (int u = 0; u < D_est.cols; ++u) {
      if (!m[u]) continue;
      const size_t band = static_cast<size_t>(
          std::upper_bound(band_edges_m.begin(), band_edges_m.end(), static_cast<double>(r[u])) - band_edges_m.begin());
      ++c.can[band];
      ++c.can_all;
      if (std::isfinite(e[u]) && e[u] > 0.f) {
        ++c.covered[band];
        ++c.covered_all;
        const double dz = std::abs(double(r[u]) - double(e[u]));
        sq += dz * dz;
        abs_sum += dz;
        rel_sum += dz / double(r[u]);
      }
    }
  }
  if (c.covered_all) {
    c.dz_rms_m = std::sqrt(sq / double(c.covered_all));
    c.dz_abs_mean_m = abs_sum / double(c.covered_all);
    c.dz_rel_mean = rel_sum / double(c.covered_all);
  }
  return c;
}

double mean_valid_depth(const cv::Mat& depth_m, size_t* n) {
  if (depth_m.type() != CV_32FC1) throw std::invalid_argument("mean_valid_depth: need CV_32FC1");
  double s = 0;
  size_t k = 0;
  for (int v = 0; v < depth_m.rows; ++v) {
    const float* z = depth_m.ptr<float>(v);
    for (int u = 0; u < depth_m.cols; ++u) {
      if (std::isfinite(z[u]) && z[u] > 0.f) {
        s += z[u];
        ++k;
      }
    }
  }
  if (n) *n = k;
  return k ? s / double(k) : NAN;
}

}  // namespace flexstereo::eval
