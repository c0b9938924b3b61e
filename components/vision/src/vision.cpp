#include "flexstereo/vision/vision.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace flexstereo::vision {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string check_image(const cv::Mat& img, const PinholeCamera& cam, const char* name) {
  std::ostringstream os;
  if (img.empty()) {
    os << name << " image is empty";
  } else if (img.type() != CV_8UC1) {
    os << name << " image must be CV_8UC1 (mono8), got type " << img.type();
  } else if (img.cols != cam.width || img.rows != cam.height) {
    os << name << " image is " << img.cols << "x" << img.rows << " but the rig says " << cam.width << "x"
       << cam.height;
  }
  return os.str();
}

Bearings bearings_of(const std::vector<cv::KeyPoint>& kps, const PinholeCamera& cam) {
  Bearings b;
  b.reserve(kps.size());
  for (const cv::KeyPoint& k : kps) b.push_back(cam.bearing(Eigen::Vector2d(k.pt.x, k.pt.y)));
  return b;
}

double min_size(const std::vector<cv::KeyPoint>& kps) {
  double m = 1e300;
  for (const cv::KeyPoint& k : kps) m = std::min(m, static_cast<double>(k.size));
  return m > 0.0 && m < 1e300 ? m : 1.0;
}

template <int N>
double min_eigenvalue(const Eigen::Matrix<double, N, N>& m) {
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>>(m, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
}

}  // namespace

VisionRelativePose::VisionRelativePose(const VisionOptions& options, const StereoRig& rig,
                                       const BaselinePrior& prior)
    : options_(options), rig_(rig), prior_(prior), extractor_(options), matcher_(options, extractor_.binary()) {
  options_.validate("VisionRelativePose");
  rig_.cam1.validate("VisionRelativePose: rig cam0");
  rig_.cam2.validate("VisionRelativePose: rig cam1");
  prior_.validate("VisionRelativePose: prior");
}

void VisionRelativePose::set_prior(const BaselinePrior& prior) {
  prior.validate("VisionRelativePose::set_prior");
  prior_ = prior;
}

std::vector<int> VisionRelativePose::prior_band(const Bearings& f1, const Bearings& f2) const {
  // Residual of each match under the prior mean, and its first-order spread under Sigma_c: the 6
  // essential matrices of the perturbed prior are shared by all matches.
  constexpr double kStep = 1e-6;
  const Mat3 E0 = essential(prior_camera_pose(rig_, prior_));
  Mat3 E[6];
  for (int k = 0; k < 6; ++k) {
    Vec6 d = Vec6::Zero();
    d(k) = kStep * prior_.sigma(k);  // step in sigma units: the difference is J_k * sigma_k directly
    BaselinePrior p = prior_;
    p.T_mu = pose_perturb(prior_.T_mu, d);
    E[k] = essential(prior_camera_pose(rig_, p));
  }
  std::vector<int> keep;
  keep.reserve(f1.size());
  for (size_t i = 0; i < f1.size(); ++i) {
    const double r0 = sampson_angular_error(E0, f1[i], f2[i]);
    double var = 0.0;
    for (int k = 0; k < 6; ++k) {
      const double js = (sampson_angular_error(E[k], f1[i], f2[i]) - r0) / kStep;
      var += js * js;
    }
    if (std::abs(r0) <= options_.prior_band_k * std::sqrt(var) + options_.ransac_threshold_rad) {
      keep.push_back(static_cast<int>(i));
    }
  }
  return keep;
}

void VisionRelativePose::finish_with_prior(VisionResult& r, VisionStatus status, const std::string& why) const {
  r.status = status;
  r.message = why;
  r.measurement.T_i1_i2 = prior_.T_mu;
  r.measurement.covariance = prior_.covariance();
  r.measurement.from_vision = false;
  r.measurement.status = status;
  r.measurement.num_matches = r.num_matches;
  r.measurement.num_inliers = r.num_inliers;
}

VisionResult VisionRelativePose::process(const cv::Mat& left, const cv::Mat& right, int64_t t_ns) const {
  const auto t_start = Clock::now();
  VisionResult r;
  r.measurement.t_ns = t_ns;
  auto done = [&](VisionStatus s, const std::string& why) {
    finish_with_prior(r, s, why);
    r.timings.total_ms = ms_since(t_start);
    return r;
  };
  for (const std::string& err : {check_image(left, rig_.cam1, "left"), check_image(right, rig_.cam2, "right")}) {
    if (!err.empty()) return done(VisionStatus::kInvalidInput, err);
  }
  const VisionOptions& o = options_;

  auto t0 = Clock::now();
  const FeatureSet fs1 = extractor_.detect(left);
  const FeatureSet fs2 = extractor_.detect(right);
  r.timings.detect_ms = ms_since(t0);
  r.num_features1 = static_cast<int>(fs1.keypoints.size());
  r.num_features2 = static_cast<int>(fs2.keypoints.size());
  if (std::min(r.num_features1, r.num_features2) < o.min_features) {
    return done(VisionStatus::kFeaturePoor, "too few features (" + std::to_string(r.num_features1) + ", " +
                                                std::to_string(r.num_features2) + ")");
  }

  t0 = Clock::now();
  const std::vector<cv::DMatch> matches = matcher_.match(fs1, fs2);
  Bearings f1, f2;
  std::vector<double> noise_scale;  // keypoint size relative to the finest: localisation noise grows with it
  {
    const Bearings all1 = bearings_of(fs1.keypoints, rig_.cam1), all2 = bearings_of(fs2.keypoints, rig_.cam2);
    const double base1 = min_size(fs1.keypoints), base2 = min_size(fs2.keypoints);
    for (const cv::DMatch& m : matches) {
      f1.push_back(all1[m.queryIdx]);
      f2.push_back(all2[m.trainIdx]);
      noise_scale.push_back(std::max({1.0, fs1.keypoints[m.queryIdx].size / base1,
                                      fs2.keypoints[m.trainIdx].size / base2}));
    }
  }
  if (o.prior_band) {
    const std::vector<int> keep = prior_band(f1, f2);
    r.num_band_rejected = static_cast<int>(f1.size() - keep.size());
    Bearings k1, k2;
    std::vector<double> ks;
    for (int i : keep) {
      k1.push_back(f1[i]);
      k2.push_back(f2[i]);
      ks.push_back(noise_scale[i]);
    }
    f1.swap(k1);
    f2.swap(k2);
    noise_scale.swap(ks);
  }
  r.timings.match_ms = ms_since(t0);
  r.num_matches = static_cast<int>(f1.size());
  if (r.num_matches < o.min_matches) {
    return done(VisionStatus::kFeaturePoor, "too few matches (" + std::to_string(r.num_matches) + ")");
  }

  t0 = Clock::now();
  const RansacResult ransac = ransac_relative_pose(f1, f2, o);
  r.timings.ransac_ms = ms_since(t0);
  if (!ransac.ok) return done(VisionStatus::kFeaturePoor, "RANSAC found no model");
  const double ransac_ratio = static_cast<double>(ransac.inliers.size()) / r.num_matches;
  if (static_cast<int>(ransac.inliers.size()) < o.min_inliers || ransac_ratio < o.min_inlier_ratio) {
    r.num_inliers = static_cast<int>(ransac.inliers.size());
    r.inlier_ratio = ransac_ratio;
    return done(VisionStatus::kFeaturePoor, "too few RANSAC inliers (" + std::to_string(ransac.inliers.size()) +
                                                " of " + std::to_string(r.num_matches) + ")");
  }

  t0 = Clock::now();
  RefinedPose refined = refine_relative_pose(f1, f2, ransac.inliers, ransac.pose, o, noise_scale);
  if (o.prior_start) {
    // Near-planar ground makes the essential matrix two-fold ambiguous (t and the plane normal swap);
    // RANSAC picks either. A second start from the prior lands in the prior's basin; RANSAC's branch is
    // kept only when the data clearly prefer it, so a real deviation still wins.
    RefinedPose from_prior = refine_relative_pose(f1, f2, ransac.inliers, prior_camera_pose(rig_, prior_), o, noise_scale);
    if (from_prior.ok) {
      const double s_ransac = robust_score(f1, f2, noise_scale, refined.pose, o.ransac_threshold_rad);
      const double s_prior = robust_score(f1, f2, noise_scale, from_prior.pose, o.ransac_threshold_rad);
      const double var = std::pow(std::max(from_prior.residual_sigma_rad, 1e-12), 2);
      r.prior_branch = !refined.ok || s_prior <= s_ransac + o.ambiguity_tolerance * var;
      if (r.prior_branch) refined = std::move(from_prior);
    }
  }
  r.cheirality_ratio = enforce_cheirality(f1, f2, refined.inliers, refined.pose);
  r.timings.refine_ms = ms_since(t0);
  r.num_inliers = static_cast<int>(refined.inliers.size());
  r.inlier_ratio = static_cast<double>(r.num_inliers) / r.num_matches;
  if (!refined.ok || r.num_inliers < o.min_inliers || r.inlier_ratio < o.min_inlier_ratio) {
    return done(VisionStatus::kFeaturePoor, "too few inliers after refinement (" + std::to_string(r.num_inliers) + ")");
  }
  r.has_solution = true;
  r.q_c1_c2 = refined.pose.q_c1_c2;
  r.t_dir_c1_c2 = refined.pose.t_c1_c2;
  r.Sigma_cam = refined.covariance;
  r.residual_sigma_rad = refined.residual_sigma_rad;

  const RigVisionEstimate rig_est =
      to_rig_frame(refined.pose, refined.covariance, rig_, prior_, o.scale_variance_factor);
  r.delta_v = rig_est.delta_v;
  r.Sigma_v = rig_est.Sigma_v;

  // Best-observed axis of each block: a single weak axis (yaw coupled to the direction over near-planar
  // ground) is carried honestly by Sigma_v and the fusion ignores it; only when even the best axis is
  // useless is the solution degenerate.
  const double rot_sigma = std::sqrt(min_eigenvalue<3>(refined.covariance.topLeftCorner<3, 3>()));
  const double dir_sigma = std::sqrt(min_eigenvalue<2>(refined.covariance.bottomRightCorner<2, 2>()));
  // With (nearly) all points at infinity the epipolar fit of the direction is fitted noise, and its
  // linearised covariance looks deceptively small: judge observability by the parallax itself.
  r.parallax_rad = median_parallax_rad(f1, f2, refined.inliers, refined.pose);
  if (r.parallax_rad < o.min_parallax_ratio * r.residual_sigma_rad) {
    std::ostringstream os;
    os << "insufficient parallax: median " << r.parallax_rad << " rad vs residual sigma " << r.residual_sigma_rad
       << " rad (translation direction unobservable)";
    return done(VisionStatus::kDegenerate, os.str());
  }
  if (r.cheirality_ratio < o.min_cheirality_ratio) {
    return done(VisionStatus::kDegenerate, "only " + std::to_string(r.cheirality_ratio) +
                                               " of the inliers triangulate in front of both cameras");
  }
  if (!(rot_sigma <= o.max_rotation_sigma_rad) || !(dir_sigma <= o.max_direction_sigma_rad)) {
    return done(VisionStatus::kDegenerate, "ill-conditioned geometry: best rotation sigma " + std::to_string(rot_sigma) +
                                               " rad, best direction sigma " + std::to_string(dir_sigma) + " rad");
  }

  const FusionResult fused = fuse_with_prior(rig_est.delta_v, rig_est.Sigma_v, prior_.covariance(), o.gate_k, o.gate_mode);
  r.measurement.gate_ratio = fused.gate_ratio;
  if (!fused.gate_passed) {
    std::ostringstream os;
    os << "k-sigma gate: max (delta/sigma)^2 = " << fused.gate_ratio.maxCoeff() << " > " << o.gate_k * o.gate_k;
    return done(VisionStatus::kRejectedGate, os.str());
  }
  r.status = VisionStatus::kAccepted;
  r.measurement.T_i1_i2 = pose_perturb(prior_.T_mu, fused.delta_f);
  r.measurement.covariance = fused.Sigma_f;
  r.measurement.T_i1_i2_vision = rig_est.T_i1_i2;
  r.measurement.covariance_vision = rig_est.Sigma_v;
  r.measurement.from_vision = true;
  r.measurement.status = VisionStatus::kAccepted;
  r.measurement.num_matches = r.num_matches;
  r.measurement.num_inliers = r.num_inliers;
  r.timings.total_ms = ms_since(t_start);
  return r;
}

}  // namespace flexstereo::vision
