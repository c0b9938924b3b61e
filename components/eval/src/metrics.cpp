// Pose and depth metrics of the paper's evaluation (docs/evaluation.md).
#include "flexstereo/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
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

namespace {
std::vector<double> finite_only(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  return v;
}
}  // namespace

double mean(const std::vector<double>& v_in) {
  const std::vector<double> v = finite_only(v_in);
  if (v.empty()) return NAN;
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}

double percentile(std::vector<double> v, double q) {
  v = finite_only(std::move(v));
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(q, 0.0, 1.0) * double(v.size() - 1);
  const size_t i = size_t(pos);
  const double f = pos - double(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

double median(std::vector<double> v) { return percentile(std::move(v), 0.5); }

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
