#include "flexstereo/vision/relative_pose.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opengv/relative_pose/CentralRelativeAdapter.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac_problems/relative_pose/CentralRelativePoseSacProblem.hpp>

namespace flexstereo::vision {
namespace {

using opengv::sac_problems::relative_pose::CentralRelativePoseSacProblem;

// OpenGV seeds its generator from the clock in the base constructor (and std::bind copies it), so a
// fixed seed has to re-create the bound generator.
class SeededRelativePoseProblem : public CentralRelativePoseSacProblem {
 public:
  SeededRelativePoseProblem(adapter_t& adapter, algorithm_t algorithm, int64_t seed)
      : CentralRelativePoseSacProblem(adapter, algorithm, seed < 0) {
    if (seed >= 0) {
      rng_alg_.seed(static_cast<std::mt19937::result_type>(seed));
      rng_gen_ = std::make_shared<std::function<int()>>(std::bind(*rng_dist_, rng_alg_));
    }
  }
};

RansacResult ransac_opengv(const Bearings& f1, const Bearings& f2, const VisionOptions& o) {
  opengv::bearingVectors_t b1(f1.begin(), f1.end()), b2(f2.begin(), f2.end());
  opengv::relative_pose::CentralRelativeAdapter adapter(b1, b2);
  opengv::sac::Ransac<CentralRelativePoseSacProblem> ransac;
  ransac.sac_model_ =
      std::make_shared<SeededRelativePoseProblem>(adapter, CentralRelativePoseSacProblem::NISTER, o.seed);
  // OpenGV scores (1 - cos) of the reprojection angle in each view, summed over both views.
  ransac.threshold_ = 2.0 * (1.0 - std::cos(o.ransac_threshold_rad));
  ransac.max_iterations_ = o.ransac_max_iterations;
  ransac.probability_ = o.ransac_confidence;
  RansacResult r;
  if (!ransac.computeModel()) return r;
  const opengv::transformation_t& T = ransac.model_coefficients_;  // x1 = R x2 + t
  const Mat3 R = T.block<3, 3>(0, 0);
  const Vec3 t = T.col(3);
  if (!R.allFinite() || !t.allFinite() || t.norm() < 1e-12) return r;
  r.pose.q_c1_c2 = Quat(R).normalized();
  r.pose.t_c1_c2 = t.normalized();
  r.inliers = ransac.inliers_;
  r.iterations = ransac.iterations_;
  r.ok = true;
  return r;
}

RansacResult ransac_opencv(const Bearings& f1, const Bearings& f2, const VisionOptions& o) {
  std::vector<cv::Point2d> p1, p2;
  p1.reserve(f1.size());
  p2.reserve(f2.size());
  for (size_t i = 0; i < f1.size(); ++i) {
    p1.emplace_back(f1[i].x() / f1[i].z(), f1[i].y() / f1[i].z());
    p2.emplace_back(f2[i].x() / f2[i].z(), f2[i].y() / f2[i].z());
  }
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);  // normalised image coordinates: threshold ~ angle
  cv::Mat mask;
  const int method = o.opencv_usac ? cv::USAC_ACCURATE : cv::RANSAC;
  RansacResult r;
  cv::Mat E = cv::findEssentialMat(p1, p2, K, method, o.ransac_confidence, o.ransac_threshold_rad,
                                   o.ransac_max_iterations, mask);
  if (E.rows != 3 || E.cols != 3) return r;  // none, or several stacked solutions on tiny inputs
  cv::Mat R_cv, t_cv;
  cv::Mat pose_mask = mask.clone();
  if (cv::recoverPose(E, p1, p2, K, R_cv, t_cv, pose_mask) <= 0) return r;
  Mat3 R_c2_c1;
  Vec3 t_c2_c1;
  cv::cv2eigen(R_cv, R_c2_c1);
  cv::cv2eigen(t_cv, t_c2_c1);
  // OpenCV: x2 = R x1 + t  ->  ours: x1 = R^T x2 - R^T t.
  r.pose.q_c1_c2 = Quat(R_c2_c1.transpose()).normalized();
  r.pose.t_c1_c2 = (-(R_c2_c1.transpose() * t_c2_c1)).normalized();
  for (int i = 0; i < mask.rows; ++i) {
    if (mask.at<uchar>(i)) r.inliers.push_back(i);
  }
  r.ok = r.pose.t_c1_c2.allFinite();
  return r;
}

// Inverse of a symmetric PSD matrix that turns unobservable directions into huge (not infinite) ones.
Mat5 robust_inverse(const Mat5& H) {
  Eigen::SelfAdjointEigenSolver<Mat5> es(H);
  const double floor = std::max(es.eigenvalues().maxCoeff(), 1e-300) * 1e-14;
  Vec5 inv;
  for (int i = 0; i < 5; ++i) inv(i) = 1.0 / std::max(es.eigenvalues()(i), floor);
  return es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
}

struct Linearisation {
  Mat5 H = Mat5::Zero();  // J^T W J
  Vec5 g = Vec5::Zero();  // J^T W r
  double cost = 0.0;      // sum of Huber losses
  double weighted_sq = 0.0, weight_sum = 0.0;
  double raw_weighted_sq = 0.0;  // the same with the residuals not divided by their noise scale
};

double huber_weight(double r, double c) { return std::abs(r) <= c ? 1.0 : c / std::abs(r); }

double huber_loss(double r, double c) {
  const double a = std::abs(r);
  return a <= c ? 0.5 * r * r : c * (a - 0.5 * c);
}

// The 5 derivatives of E along the perturbation, shared by all correspondences (no per-point pose algebra).
std::array<Mat3, 5> essential_derivatives(const CameraRelativePose& T) {
  return {essential_derivative(T, 0), essential_derivative(T, 1), essential_derivative(T, 2),
          essential_derivative(T, 3), essential_derivative(T, 4)};
}

Linearisation linearise(const Bearings& f1, const Bearings& f2, const std::vector<double>& s,
                        const std::vector<int>& idx, const CameraRelativePose& T, double huber) {
  const std::array<Mat3, 5> dE = essential_derivatives(T);
  const Mat3 E0 = essential(T);
  Linearisation L;
  for (int i : idx) {
    const double inv_s = 1.0 / s[i];
    Vec5 J;
    const double r = sampson_angular_error(E0, dE.data(), 5, f1[i], f2[i], J.data()) * inv_s;
    J *= inv_s;
    const double w = huber_weight(r, huber);
    L.H += w * J * J.transpose();
    L.g += w * J * r;
    L.cost += huber_loss(r, huber);
    L.weighted_sq += w * r * r;
    L.raw_weighted_sq += w * r * r * s[i] * s[i];
    L.weight_sum += w;
  }
  return L;
}

double cost_of(const Bearings& f1, const Bearings& f2, const std::vector<double>& s, const std::vector<int>& idx,
               const CameraRelativePose& T, double huber) {
  const Mat3 E = essential(T);
  double c = 0.0;
  for (int i : idx) c += huber_loss(sampson_angular_error(E, f1[i], f2[i]) / s[i], huber);
  return c;
}

// Gauss-Newton with step halving (the problem is small and starts close to the optimum).
int gauss_newton(const Bearings& f1, const Bearings& f2, const std::vector<double>& s, const std::vector<int>& idx,
                 CameraRelativePose& T, const VisionOptions& o) {
  int it = 0;
  for (; it < o.refine_max_iterations; ++it) {
    const Linearisation L = linearise(f1, f2, s, idx, T, o.huber_rad);
    const Vec5 dx = -robust_inverse(L.H) * L.g;
    if (!dx.allFinite()) break;
    double step = 1.0;
    bool improved = false;
    for (int h = 0; h < 8 && !improved; ++h, step *= 0.5) {
      const CameraRelativePose cand = perturb(T, step * dx);
      if (cost_of(f1, f2, s, idx, cand, o.huber_rad) < L.cost) {
        T = cand;
        improved = true;
      }
    }
    if (!improved || step * dx.norm() < 1e-10) break;
  }
  return it;
}

// The threshold is one angle for every match: a noisier match weighs less in the fit, but an error
// beyond the threshold is not the noise model's to excuse (a mis-modelled lens edge stays out).
std::vector<int> select_inliers(const Bearings& f1, const Bearings& f2, const CameraRelativePose& T, double threshold) {
  const Mat3 E = essential(T);
  std::vector<int> idx;
  for (size_t i = 0; i < f1.size(); ++i) {
    if (std::abs(sampson_angular_error(E, f1[i], f2[i])) <= threshold) idx.push_back(static_cast<int>(i));
  }
  return idx;
}

}  // namespace

Mat3 essential(const CameraRelativePose& T) { return skew(T.t_c1_c2) * T.q_c1_c2.toRotationMatrix(); }

Mat3 essential_derivative(const CameraRelativePose& T, int k) {
  const Mat3 R = T.q_c1_c2.toRotationMatrix();
  if (k < 3) return skew(T.t_c1_c2) * R * skew(Vec3::Unit(k));
  return skew(tangent_basis(T.t_c1_c2).col(k - 3)) * R;
}

double sampson_angular_error(const Mat3& E, const Vec3& f1, const Vec3& f2) {
  return sampson_angular_error(E, nullptr, 0, f1, f2, nullptr);
}

double sampson_angular_error(const Mat3& E, const Mat3* dE, int n, const Vec3& f1, const Vec3& f2, double* d) {
  const Vec3 Ef2 = E * f2;
  const Vec3 Etf1 = E.transpose() * f1;
  const double e = f1.dot(Ef2);
  // Gradients restricted to the tangent planes of the two unit spheres.
  const Vec3 g1 = Ef2 - f1 * e;
  const Vec3 g2 = Etf1 - f2 * f2.dot(Etf1);
  const double norm = std::sqrt(g1.squaredNorm() + g2.squaredNorm());
  if (!(norm > 1e-15)) {
    for (int k = 0; k < n; ++k) d[k] = 0.0;
    return 0.0;
  }
  // r = e / |g|: dr = de / |g| - e (g . dg) / |g|^3, with every term linear in dE.
  const double inv = 1.0 / norm;
  const double gf = g1.dot(f1) + g2.dot(f2);  // the projections' share of g . dg, times de
  for (int k = 0; k < n; ++k) {
    const Vec3 dEf2 = dE[k] * f2;
    const Vec3 dEtf1 = dE[k].transpose() * f1;
    const double de = f1.dot(dEf2);  // = f2 . dE^T f1
    const double g_dg = g1.dot(dEf2) + g2.dot(dEtf1) - gf * de;
    d[k] = de * inv - e * g_dg * inv * inv * inv;
  }
  return e * inv;
}

Eigen::Matrix<double, 3, 2> tangent_basis(const Vec3& t) {
  const Vec3 u = t.normalized();
  const Vec3 a = std::abs(u.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 b1 = u.cross(a).normalized();
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = b1;
  B.col(1) = u.cross(b1);
  return B;
}

CameraRelativePose perturb(const CameraRelativePose& T, const Vec5& x) {
  CameraRelativePose out;
  out.q_c1_c2 = (T.q_c1_c2 * exp_so3(x.head<3>())).normalized();
  out.t_c1_c2 = (T.t_c1_c2 + tangent_basis(T.t_c1_c2) * x.tail<2>()).normalized();
  return out;
}

RansacResult ransac_relative_pose(const Bearings& f1, const Bearings& f2, const VisionOptions& o) {
  if (f1.size() != f2.size() || f1.size() < 5) return {};
  return o.solver == SolverType::kOpenCv ? ransac_opencv(f1, f2, o) : ransac_opengv(f1, f2, o);
}

RefinedPose refine_relative_pose(const Bearings& f1, const Bearings& f2, const std::vector<int>& inliers,
                                 const CameraRelativePose& initial, const VisionOptions& o,
                                 const std::vector<double>& noise_scale) {
  const std::vector<double> s = noise_scale.empty() ? std::vector<double>(f1.size(), 1.0) : noise_scale;
  RefinedPose out;
  out.pose = initial;
  out.inliers = inliers;
  if (o.refine) {
    // Two passes: refine on RANSAC's set, re-select with our own error, refine again.
    out.iterations = gauss_newton(f1, f2, s, out.inliers, out.pose, o);
    out.inliers = select_inliers(f1, f2, out.pose, o.ransac_threshold_rad);
    if (out.inliers.size() < 6) return out;
    out.iterations += gauss_newton(f1, f2, s, out.inliers, out.pose, o);
  }
  const int n = static_cast<int>(out.inliers.size());
  if (n < 6) return out;
  const Linearisation L = linearise(f1, f2, s, out.inliers, out.pose, o.huber_rad);
  const double dof = std::max(1, n - 5);
  // s^2 is the noise of a match of scale 1. If the scales overstate how much noisier the others are
  // (a lens model that is in fact exact), the scaled residuals understate it, and the unscaled ones
  // give it: the larger of the two is never optimistic, and with every scale 1 they are equal.
  const double s2 = std::max(L.weighted_sq, L.raw_weighted_sq) / dof * (n / std::max(L.weight_sum, 1.0));
  out.residual_sigma_rad = std::sqrt(s2);
  const double inflation = (1.0 + o.small_sample_inliers / n) * o.covariance_inflation;
  out.covariance = s2 * inflation * robust_inverse(L.H);
  out.covariance = 0.5 * (out.covariance + out.covariance.transpose());
  out.ok = out.covariance.allFinite() && out.pose.t_c1_c2.allFinite();
  return out;
}

Mat5 lens_model_covariance(const Bearings& f1, const Bearings& f2, const std::vector<double>& noise_scale,
                           const std::vector<int>& inliers, const CameraRelativePose& pose, const Bearings& bend1,
                           const Bearings& bend2, double fraction, double huber_rad) {
  if (fraction <= 0.0 || inliers.size() < 6 || bend1.size() != f1.size() || bend2.size() != f2.size()) {
    return Mat5::Zero();
  }
  const std::vector<double> s = noise_scale.empty() ? std::vector<double>(f1.size(), 1.0) : noise_scale;
  const std::array<Mat3, 5> dE = essential_derivatives(pose);
  const Mat3 E = essential(pose);
  Mat5 H = Mat5::Zero();
  Eigen::Matrix<double, 5, 4> C = Eigen::Matrix<double, 5, 4>::Zero();  // sum_i w_i J_i (dr_i/de)^T
  for (int i : inliers) {
    Vec5 J;
    const double r = sampson_angular_error(E, dE.data(), 5, f1[i], f2[i], J.data()) / s[i];
    J /= s[i];
    // dr/df on each sphere: the tangent gradients of the Sampson error, over its norm (the norm's own
    // change is of the residual's order, negligible at an inlier).
    const Vec3 Ef2 = E * f2[i], Etf1 = E.transpose() * f1[i];
    const double e = f1[i].dot(Ef2);
    const Vec3 g1 = Ef2 - f1[i] * e, g2 = Etf1 - f2[i] * f2[i].dot(Etf1);
    const double norm = std::sqrt(g1.squaredNorm() + g2.squaredNorm());
    if (!(norm > 1e-15)) continue;
    const Eigen::Vector4d dr(g1.dot(bend1[i]), g1.dot(f1[i].cross(bend1[i])), g2.dot(bend2[i]),
                             g2.dot(f2[i].cross(bend2[i])));
    const double w = huber_weight(r, huber_rad);
    H += w * J * J.transpose();
    C += w * J * (dr / (norm * s[i])).transpose();
  }
  const Eigen::Matrix<double, 5, 4> G = -robust_inverse(H) * C;
  const Mat5 S = fraction * fraction * G * G.transpose();
  return S.allFinite() ? Mat5(0.5 * (S + S.transpose())) : Mat5::Zero();
}

double robust_score(const Bearings& f1, const Bearings& f2, const std::vector<double>& noise_scale,
                    const CameraRelativePose& pose, double threshold) {
  const Mat3 E = essential(pose);
  double score = 0.0;
  for (size_t i = 0; i < f1.size(); ++i) {
    const double s = noise_scale.empty() ? 1.0 : noise_scale[i];
    const double r = std::min(std::abs(sampson_angular_error(E, f1[i], f2[i])) / s, threshold);
    score += r * r;
  }
  return score;
}

double median_parallax_rad(const Bearings& f1, const Bearings& f2, const std::vector<int>& inliers,
                           const CameraRelativePose& pose) {
  if (inliers.empty()) return 0.0;
  std::vector<double> a;
  a.reserve(inliers.size());
  for (int i : inliers) a.push_back(std::acos(std::clamp(f1[i].dot(pose.q_c1_c2 * f2[i]), -1.0, 1.0)));
  std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
  return a[a.size() / 2];
}

double enforce_cheirality(const Bearings& f1, const Bearings& f2, const std::vector<int>& inliers,
                          CameraRelativePose& pose) {
  if (inliers.empty()) return 0.0;
  auto count_in_front = [&](const Vec3& t) {
    const Mat3 R = pose.q_c1_c2.toRotationMatrix();
    int front = 0;
    for (int i : inliers) {
      // Midpoint triangulation: l1 f1 ≈ l2 R f2 + t.
      const Vec3 a = f1[i], b = R * f2[i];
      const double ab = a.dot(b), den = 1.0 - ab * ab;
      if (den < 1e-12) continue;  // parallel rays: no depth information
      const double l1 = (a.dot(t) - ab * b.dot(t)) / den;
      const double l2 = (ab * a.dot(t) - b.dot(t)) / den;
      if (l1 > 0.0 && l2 > 0.0) ++front;
    }
    return front;
  };
  const int fwd = count_in_front(pose.t_c1_c2);
  const int bwd = count_in_front(-pose.t_c1_c2);
  if (bwd > fwd) pose.t_c1_c2 = -pose.t_c1_c2;
  return static_cast<double>(std::max(fwd, bwd)) / static_cast<double>(inliers.size());
}

}  // namespace flexstereo::vision
