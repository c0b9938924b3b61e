// Disparity against lidar depth (lidar_disparity.hpp).
#include "flexstereo/depth/lidar_disparity.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <Eigen/QR>

namespace flexstereo::depth {
namespace {

constexpr double kMadToSigma = 1.4826;  // MAD of a Gaussian -> its sigma
constexpr double kRadToDeg = 180.0 / M_PI;

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  const size_t k = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

}  // namespace

RobustFit robust_least_squares(const Eigen::MatrixXd& A, const Eigen::VectorXd& y, double clip_mads,
                               double clip_floor, int passes) {
  RobustFit f;
  f.x = Eigen::VectorXd::Zero(A.cols());
  if (A.rows() < A.cols()) return f;
  std::vector<double> abs_res(size_t(A.rows()));
  // First pass: around the median of y (matcher blunders must not steer the first solution).
  std::vector<double> ys(y.data(), y.data() + y.size());
  const double y_med = median(ys);
  for (long i = 0; i < A.rows(); ++i) abs_res[size_t(i)] = std::abs(y(i) - y_med);
  Eigen::VectorXd res = y.array() - y_med;
  for (int pass = 0; pass < std::max(1, passes); ++pass) {
    f.residual_sigma = kMadToSigma * median(abs_res);
    const double clip = std::max(clip_mads * f.residual_sigma, clip_floor);
    std::vector<long> keep;
    for (long i = 0; i < A.rows(); ++i)
      if (std::abs(res(i)) <= clip) keep.push_back(i);
    if (keep.size() < size_t(A.cols())) break;
    Eigen::MatrixXd Ak(long(keep.size()), A.cols());
    Eigen::VectorXd yk(long(keep.size()));
    for (size_t k = 0; k < keep.size(); ++k) {
      Ak.row(long(k)) = A.row(keep[k]);
      yk(long(k)) = y(keep[k]);
    }
    f.x = Ak.colPivHouseholderQr().solve(yk);
    f.n_used = keep.size();
    res = y - A * f.x;
    for (long i = 0; i < A.rows(); ++i) abs_res[size_t(i)] = std::abs(res(i));
  }
  f.residual_sigma = kMadToSigma * median(abs_res);
  return f;
}

VerticalPanFit vertical_disparity_pan(const std::vector<cv::Point2f>& left_px, const std::vector<float>& dy_px,
                                      const std::vector<float>& dx_px, const cv::Matx34d& P1,
                                      const LidarDisparityOptions& o) {
  VerticalPanFit v;
  const size_t n = std::min({left_px.size(), dy_px.size(), dx_px.size()});
  const double f = P1(0, 0), fy = P1(1, 1), cx = P1(0, 2), cy = P1(1, 2);
  if (n < size_t(VerticalPanFit::kTerms) || !(f > 0.0)) return v;
  Eigen::MatrixXd A(static_cast<long>(n), VerticalPanFit::kTerms);
  Eigen::VectorXd y(static_cast<long>(n));
  for (size_t i = 0; i < n; ++i) {
    const double X = (left_px[i].x - cx) / f, Y = (left_px[i].y - cy) / fy, d = dx_px[i] / f;
    A.row(long(i)) << 1.0, X, Y, X * Y, d, Y * d;
    y(long(i)) = dy_px[i];
  }
  const RobustFit fit = robust_least_squares(A, y, o.clip_mads, o.clip_floor_px, o.fit_passes);
  v.n_fit = fit.n_used;
  for (int k = 0; k < VerticalPanFit::kTerms; ++k) v.coeff_px[size_t(k)] = fit.x(k);
  v.residual_sigma_px = fit.residual_sigma;
  // A pan ε of camera 2 (estimate - truth, about its y) moves a rectified right row by dy = -ε·X·Y·f.
  v.pan_deg = -std::atan(v.coeff_px[3] / f) * kRadToDeg;
  return v;
}

void LidarDisparityAccumulator::add(const cv::Mat& disparity_px, const cv::Matx33d& R1, const cv::Matx34d& P1,
                                    double baseline_m, const std::vector<Vec3>& points_c1) {
  if (disparity_px.type() != CV_32FC1) throw std::invalid_argument("lidar_disparity: disparity must be CV_32FC1");
  const double f = P1(0, 0), fy = P1(1, 1), cx = P1(0, 2), cy = P1(1, 2);
  if (r_.n_points > 0 && (std::abs(f - r_.f_px) > 1e-6 || std::abs(baseline_m - r_.baseline_m) > 1e-9)) {
    throw std::invalid_argument("lidar_disparity: pooled pairs must share one rectification");
  }
  r_.f_px = f;
  r_.cx_px = cx;
  r_.baseline_m = baseline_m;
  for (const Vec3& x : points_c1) {
    const cv::Vec3d xr = R1 * cv::Vec3d(x.x(), x.y(), x.z());
    if (!(xr[2] >= o_.min_range_m && xr[2] <= o_.max_range_m)) continue;
    const double u = f * xr[0] / xr[2] + cx, v = fy * xr[1] / xr[2] + cy;
    const int iu = int(std::lround(u)), iv = int(std::lround(v));
    if (iu < 0 || iv < 0 || iu >= disparity_px.cols || iv >= disparity_px.rows) continue;
    ++r_.n_points;
    const float d = disparity_px.at<float>(iv, iu);
    if (!(std::isfinite(d) && d > 0.f)) continue;
    ++r_.n_measured;
    u_.push_back(u);
    e_.push_back(double(d) - f * baseline_m / xr[2]);
  }
}

LidarDisparityOffset LidarDisparityAccumulator::result() const {
  LidarDisparityOffset r = r_;
  if (e_.empty()) return r;
  r.median_px = median(e_);
  // offset + slope·(u - cx), robust least squares.
  Eigen::MatrixXd A(e_.size(), 2);
  Eigen::VectorXd y(e_.size());
  for (size_t i = 0; i < e_.size(); ++i) {
    A(long(i), 0) = 1.0;
    A(long(i), 1) = u_[i] - r.cx_px;
    y(long(i)) = e_[i];
  }
  const RobustFit fit = robust_least_squares(A, y, o_.clip_mads, o_.clip_floor_px, o_.fit_passes);
  const double a = fit.x(0), b = fit.x(1), sigma = fit.residual_sigma;
  r.n_fit = fit.n_used;
  r.fit_offset_px = a;
  r.fit_slope_px_per_px = b;
  r.fit_residual_sigma_px = sigma;
  r.median_pan_deg = -std::atan(r.median_px / r.f_px) * kRadToDeg;
  r.fit_pan_deg = -std::atan(r.fit_offset_px / r.f_px) * kRadToDeg;
  return r;
}

LidarDisparityOffset lidar_disparity_offset(StereoDepth& stage, const dataset::RealStereoSequence& seq,
                                            const dataset::RealLidar& lidar, const Pose& T_c1_c2,
                                            const LidarDisparityOptions& o) {
  LidarDisparityAccumulator acc(o);
  for (const dataset::LidarScan& scan : lidar.scans) {
    const auto pair = std::find_if(seq.pairs.begin(), seq.pairs.end(),
                                   [&](const dataset::RealStereoPair& p) { return p.name == scan.pair_name; });
    if (pair == seq.pairs.end()) continue;
    const DepthFrame f = stage.process(pair->left, pair->right, T_c1_c2);
    if (!f.ok()) throw std::runtime_error("lidar_disparity: " + seq.name + "/" + pair->name + ": " + f.message);
    if (f.disparity_px.empty()) throw std::invalid_argument("lidar_disparity: the depth options must output disparity");
    std::vector<Vec3> x_c1;
    x_c1.reserve(scan.points_lidar.size());
    for (const Vec3& p : scan.points_lidar) x_c1.push_back(lidar.T_c1_lidar.transform(p));
    acc.add(f.disparity_px, stage.R1(), stage.P1(), T_c1_c2.p.norm(), x_c1);
  }
  return acc.result();
}

void print_lidar_disparity(const std::string& rectification, const LidarDisparityOffset& l) {
  std::printf("  %-30s | %6zu | %+7.2f px | %+7.2f px %+6.2f px/100 px | %+7.3f deg | %+7.3f deg\n",
              rectification.c_str(), l.n_measured, l.median_px, l.fit_offset_px, 100 * l.fit_slope_px_per_px,
              l.median_pan_deg, l.fit_pan_deg);
}

void print_lidar_disparity_header(double f_px) {
  std::printf("disparity minus f*B/z_lidar (f %.1f px; pan = the rotation about camera 2's y it equals, estimate "
              "minus truth):\n  %-30s | points | median     | fit offset, slope over u - cx  | pan (median) "
              "| pan (fit)\n",
              f_px, "rectified with");
}

}  // namespace flexstereo::depth
