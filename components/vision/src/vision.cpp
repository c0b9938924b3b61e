#include "flexstereo/vision/vision.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "flexstereo/vision/guided_matching.hpp"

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

std::vector<cv::Point2f> points_of(const std::vector<cv::KeyPoint>& kps) {
  std::vector<cv::Point2f> p;
  p.reserve(kps.size());
  for (const cv::KeyPoint& k : kps) p.push_back(k.pt);
  return p;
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

// The prior and the cameras, checked before anything is built from them.
const BaselinePrior& validated(const BaselinePrior& prior, const char* where) {
  prior.validate(where);
  return prior;
}
const PinholeCamera& validated(const PinholeCamera& cam, const char* where) {
  cam.validate(where);
  return cam;
}

// Variable i of covariance S carries no information: uncorrelated, variance v.
template <class M>
void make_uninformative(M& S, int i, double v) {
  S.row(i).setZero();
  S.col(i).setZero();
  S(i, i) = v;
}

}  // namespace

VisionRelativePose::VisionRelativePose(const VisionOptions& options, const StereoRig& rig,
                                       const BaselinePrior& prior)
    : options_(options),
      rig_(rig),
      prior_(validated(prior, "VisionRelativePose: prior")),
      day_(prior_.covariance(), options.gate_adapt),
      extractor_(options),
      matcher_(options, extractor_.binary()),
      bearings1_(validated(rig.cam1, "VisionRelativePose: rig cam0")),
      bearings2_(validated(rig.cam2, "VisionRelativePose: rig cam1")) {
  options_.validate("VisionRelativePose");
  update_prior_epipolar();
}

void VisionRelativePose::set_prior(const BaselinePrior& prior) {
  prior.validate("VisionRelativePose::set_prior");
  prior_ = prior;
  day_ = DayMatchedPrior(prior_.covariance(), options_.gate_adapt);
  update_prior_epipolar();
}

void VisionRelativePose::set_options(const VisionOptions& o) {
  const VisionOptions& c = options_;
  auto fixed = [](const char* field, bool same) {
    if (!same) throw ConfigError(std::string("VisionRelativePose::set_options: ") + field + " cannot change while running");
  };
  fixed("feature", o.feature == c.feature);
  fixed("max_features", o.max_features == c.max_features);
  fixed("orb_scale_factor", o.orb_scale_factor == c.orb_scale_factor);
  fixed("orb_levels", o.orb_levels == c.orb_levels);
  fixed("orb_fast_threshold", o.orb_fast_threshold == c.orb_fast_threshold);
  fixed("orb_patch_size", o.orb_patch_size == c.orb_patch_size);
  fixed("sift_contrast_threshold", o.sift_contrast_threshold == c.sift_contrast_threshold);
  fixed("akaze_threshold", o.akaze_threshold == c.akaze_threshold);
  fixed("clahe_tiles", o.clahe_tiles == c.clahe_tiles);
  fixed("clahe_clip_limit", o.clahe_clip_limit == c.clahe_clip_limit);
  fixed("matcher", o.matcher == c.matcher);
  fixed("ratio", o.ratio == c.ratio);
  fixed("cross_check", o.cross_check == c.cross_check);
  fixed("gate_adapt", o.gate_adapt.time_s == c.gate_adapt.time_s &&
                          o.gate_adapt.attack_time_s == c.gate_adapt.attack_time_s &&
                          o.gate_adapt.sample_clip == c.gate_adapt.sample_clip);
  o.validate("VisionRelativePose::set_options");
  options_ = o;
}

namespace {
constexpr double kBandStep = 1e-6;  // step of the prior perturbation, in sigma units
}

void VisionRelativePose::update_prior_epipolar() {
  epi_.pose = prior_camera_pose(rig_, prior_);
  derotation_ = Derotation(rig_.cam1, bearings1_, rig_.cam2, epi_.pose.q_c1_c2.toRotationMatrix());
  epi_.E0 = essential(epi_.pose);
  const Eigen::SelfAdjointEigenSolver<Mat6> es(prior_.covariance());
  for (int k = 0; k < 6; ++k) {
    // Along sqrt(lambda_k) u_k the difference quotient is J sqrt(lambda_k) u_k, and the sum of their
    // squares is J Sigma_c J^T.
    const Vec6 d = kBandStep * std::sqrt(std::max(es.eigenvalues()(k), 0.0)) * es.eigenvectors().col(k);
    BaselinePrior p = prior_;
    p.T_mu = pose_perturb(prior_.T_mu, d);
    epi_.dE_sigma[k] = (essential(prior_camera_pose(rig_, p)) - epi_.E0) / kBandStep;
  }
}

double VisionRelativePose::band_sigma(const Vec3& f1, const Vec3& f2) const {
  double js[6];
  sampson_angular_error(epi_.E0, epi_.dE_sigma, 6, f1, f2, js);
  double var = 0.0;
  for (double j : js) var += j * j;
  return std::sqrt(day_.scale() * var);  // the day's prior alpha Sigma_c spreads it sqrt(alpha) wider
}

std::vector<int> VisionRelativePose::prior_band(const Bearings& f1, const Bearings& f2) const {
  std::vector<int> keep;
  keep.reserve(f1.size());
  for (size_t i = 0; i < f1.size(); ++i) {
    const double r0 = sampson_angular_error(epi_.E0, f1[i], f2[i]);
    if (std::abs(r0) <= options_.prior_band_k * band_sigma(f1[i], f2[i]) + options_.ransac_threshold_rad) {
      keep.push_back(static_cast<int>(i));
    }
  }
  return keep;
}

std::vector<cv::DMatch> VisionRelativePose::match(const FeatureSet& fs1, const FeatureSet& fs2, const Bearings& all1,
                                                  const Bearings& all2, bool by_prior) const {
  const VisionOptions& o = options_;
  if (!o.guided || !by_prior) return matcher_.match(fs1, fs2);
  // Band half-width of each keypoint from its point at infinity (where the translation has no effect),
  // widened by guided_margin for finite depth; sqrt(2): the Sampson error splits an offset in image 2
  // between both views. The exact band test runs on the matches afterwards.
  const Mat3 Rt = epi_.pose.q_c1_c2.toRotationMatrix().transpose();
  std::vector<double> half_width(all1.size());
  for (size_t i = 0; i < all1.size(); ++i) {
    half_width[i] = o.guided_margin * std::sqrt(2.0) *
                    (o.prior_band_k * band_sigma(all1[i], (Rt * all1[i]).normalized()) + o.ransac_threshold_rad);
  }
  BandMatchOptions bo;
  bo.ratio = o.ratio;
  bo.cross_check = o.cross_check;
  bo.cell_rad = o.guided_cell_px / rig_.cam2.fx;
  bo.max_parallax_rad = o.guided_max_parallax_rad;
  return match_in_epipolar_band(fs1.descriptors, fs2.descriptors, all1, all2, epi_.pose, half_width,
                                extractor_.binary() ? cv::NORM_HAMMING : cv::NORM_L2, bo);
}

void VisionRelativePose::finish_with_prior(VisionResult& r, VisionStatus status, const std::string& why) const {
  r.status = status;
  r.message = why;
  r.measurement.T_i1_i2 = prior_.T_mu;
  r.measurement.covariance = day_.covariance();
  r.measurement.from_vision = false;
  r.measurement.status = status;
  r.measurement.num_matches = r.num_matches;
  r.measurement.num_inliers = r.num_inliers;
  // No vision solution attached (a zero covariance on the wire says so).
  r.measurement.T_i1_i2_vision = prior_.T_mu;
  r.measurement.covariance_vision.setZero();
  r.measurement.raw_vision_valid = false;
}

VisionResult VisionRelativePose::process(const cv::Mat& left_raw, const cv::Mat& right_raw, int64_t t_ns) {
  const auto t_start = Clock::now();
  VisionResult r;
  r.measurement.t_ns = t_ns;
  r.prior_scale = day_.scale();
  const Mat6 Sigma_c = day_.covariance();
  auto done = [&](VisionStatus s, const std::string& why) {
    finish_with_prior(r, s, why);
    r.timings.total_ms = ms_since(t_start);
    return r;
  };
  for (const std::string& err : {check_image(left_raw, rig_.cam1, "left"), check_image(right_raw, rig_.cam2, "right")}) {
    if (!err.empty()) return done(VisionStatus::kInvalidInput, err);
  }
  const VisionOptions& o = options_;

  auto t0 = Clock::now();
  cv::Mat left, right;  // fresh buffers: equalising into a header of the caller's image would overwrite it
  if (o.clahe_tiles > 0) {
    const cv::Ptr<cv::CLAHE> clahe = cv::createCLAHE(o.clahe_clip_limit, cv::Size(o.clahe_tiles, o.clahe_tiles));
    clahe->apply(left_raw, left);
    clahe->apply(right_raw, right);
  } else {
    left = left_raw;
    right = right_raw;
  }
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
  const std::vector<cv::Point2f> px1 = points_of(fs1.keypoints);
  const Bearings all1 = bearings1_(px1);
  const Bearings all2 = bearings2_(points_of(fs2.keypoints));
  Bearings f1, f2;
  // Relative noise of each match: its keypoints' size against the finest (localisation noise grows
  // with it), and the lens model's error, a share of the angle the model bends each ray by, against
  // the keypoints' own noise (two bearings: 2 sigma^2 / f^2).
  std::vector<double> noise_scale;
  const double f_mean = 0.25 * (rig_.cam1.fx + rig_.cam1.fy + rig_.cam2.fx + rig_.cam2.fy);
  const double lens_k2 = std::pow(o.lens_error_fraction * f_mean / o.keypoint_sigma_px, 2) / 2.0;
  const auto lens_scale = [&](const cv::Point2f& u1, const Vec3& b1, const cv::Point2f& u2, const Vec3& b2) {
    if (lens_k2 == 0.0) return 1.0;
    const double a1 = lens_bend_rad(rig_.cam1, u1, b1), a2 = lens_bend_rad(rig_.cam2, u2, b2);
    return std::sqrt(1.0 + lens_k2 * (a1 * a1 + a2 * a2));
  };
  // Each match's lens bends, for the systematic lens-model covariance (kept only when it is on).
  const bool keep_bends = o.lens_systematic_fraction > 0.0 && (rig_.cam1.has_distortion() || rig_.cam2.has_distortion());
  Bearings bend1, bend2;
  const auto add_bends = [&](const cv::Point2f& u1, const Vec3& b1, const cv::Point2f& u2, const Vec3& b2) {
    if (!keep_bends) return;
    bend1.push_back(lens_bend(rig_.cam1, u1, b1));
    bend2.push_back(lens_bend(rig_.cam2, u2, b2));
  };
  // Correspondences f1 <-> f2, guided by and kept inside the prior's epipolar band, or without the prior.
  cv::Mat right_derotated;  // made on first use, once per pair
  auto correspond = [&](bool by_prior) {
    const std::vector<cv::DMatch> matches = match(fs1, fs2, all1, all2, by_prior);
    r.timings.match_ms += ms_since(t0);
    f1.clear();
    f2.clear();
    noise_scale.clear();
    bend1.clear();
    bend2.clear();
    t0 = Clock::now();
    if (o.subpixel && !matches.empty()) {
      // Lucas-Kanade from each left keypoint to its match: the correspondence itself becomes subpixel
      // (whatever pyramid level the keypoints came from), so every match has the finest level's noise.
      std::vector<cv::Point2f> p1, p2;
      for (const cv::DMatch& m : matches) {
        p1.push_back(fs1.keypoints[m.queryIdx].pt);
        p2.push_back(fs2.keypoints[m.trainIdx].pt);
      }
      // Derotated: LK runs in the right image turned into the left camera's orientation, and the
      // refined position is mapped back to camera 2's raw pixels.
      const bool derotate = o.subpixel_derotate && !derotation_.empty();
      if (derotate && right_derotated.empty()) derotation_.warp(right, right_derotated);
      std::vector<cv::Point2f> p2_refined = derotate ? derotation_.to_warped(bearings2_, p2) : p2;
      std::vector<uchar> ok(p2.size(), 0);
      std::vector<float> err;
      for (size_t k = 0; k < p2_refined.size(); ++k)
        if (!std::isfinite(p2_refined[k].x)) p2_refined[k] = p1[k];  // not mappable: dropped below
      cv::calcOpticalFlowPyrLK(left, derotate ? right_derotated : right, p1, p2_refined, ok, err,
                               cv::Size(o.subpixel_window_px, o.subpixel_window_px), 0,
                               cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10, 0.01),
                               cv::OPTFLOW_USE_INITIAL_FLOW);
      if (derotate) p2_refined = derotation_.from_warped(bearings1_, p2_refined);
      std::vector<cv::Point2f> q2;
      std::vector<int> kept;
      for (size_t k = 0; k < matches.size(); ++k) {
        const cv::Point2f d = p2_refined[k] - p2[k];
        if (ok[k] && std::isfinite(d.x) && std::isfinite(d.y) && std::hypot(d.x, d.y) <= o.subpixel_max_shift_px) {
          q2.push_back(p2_refined[k]);
          kept.push_back(static_cast<int>(k));
        }
      }
      r.num_subpixel_rejected = static_cast<int>(matches.size() - kept.size());
      const Bearings b2 = bearings2_(q2);
      for (size_t k = 0; k < kept.size(); ++k) {
        f1.push_back(all1[matches[kept[k]].queryIdx]);
        f2.push_back(b2[k]);
        noise_scale.push_back(lens_scale(p1[kept[k]], f1.back(), q2[k], b2[k]));
        add_bends(p1[kept[k]], f1.back(), q2[k], b2[k]);
      }
    } else {
      const double base1 = min_size(fs1.keypoints), base2 = min_size(fs2.keypoints);
      for (const cv::DMatch& m : matches) {
        f1.push_back(all1[m.queryIdx]);
        f2.push_back(all2[m.trainIdx]);
        const cv::KeyPoint &k1 = fs1.keypoints[m.queryIdx], &k2 = fs2.keypoints[m.trainIdx];
        noise_scale.push_back(std::max({1.0, k1.size / base1, k2.size / base2}) *
                              lens_scale(k1.pt, f1.back(), k2.pt, f2.back()));
        add_bends(k1.pt, f1.back(), k2.pt, f2.back());
      }
    }
    r.timings.subpixel_ms += ms_since(t0);
    t0 = Clock::now();
    if (o.prior_band && by_prior) {
      const std::vector<int> keep = prior_band(f1, f2);
      r.num_band_rejected = static_cast<int>(f1.size() - keep.size());
      Bearings k1, k2;
      Bearings kb1, kb2;
      std::vector<double> ks;
      for (int i : keep) {
        k1.push_back(f1[i]);
        k2.push_back(f2[i]);
        ks.push_back(noise_scale[i]);
        if (keep_bends) {
          kb1.push_back(bend1[i]);
          kb2.push_back(bend2[i]);
        }
      }
      f1.swap(k1);
      f2.swap(k2);
      noise_scale.swap(ks);
      bend1.swap(kb1);
      bend2.swap(kb2);
    }
    r.timings.match_ms += ms_since(t0);
  };
  correspond(true);
  if (static_cast<int>(f1.size()) < o.min_matches && (o.guided || o.prior_band)) {
    // Too few inside the band: the wing is further out than the day's prior allows (the first pairs of
    // a gust). Matching once without the prior lets the solution, and the day's prior, catch up.
    t0 = Clock::now();
    correspond(false);
    r.prior_free_matching = true;
  }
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
    RefinedPose from_prior = refine_relative_pose(f1, f2, ransac.inliers, epi_.pose, o, noise_scale);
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
  refined.covariance += lens_model_covariance(f1, f2, noise_scale, refined.inliers, refined.pose, bend1, bend2,
                                             o.lens_systematic_fraction, o.huber_rad);
  if (o.rotation_sigma_floor_rad > 0.0) {
    refined.covariance.topLeftCorner<3, 3>() += Mat3::Identity() * o.rotation_sigma_floor_rad * o.rotation_sigma_floor_rad;
  }
  r.has_solution = true;
  r.q_c1_c2 = refined.pose.q_c1_c2;
  r.t_dir_c1_c2 = refined.pose.t_c1_c2;
  r.Sigma_cam = refined.covariance;
  r.residual_sigma_rad = refined.residual_sigma_rad;

  // Observability per block. Rotation: its best-observed axis (a single weak axis, yaw coupled to the
  // direction over near-planar ground, is carried honestly by Sigma_v). Direction: with (nearly) all
  // points at infinity its epipolar fit is fitted noise and its linearised covariance looks deceptively
  // small, so judge it by the parallax itself, and by cheirality.
  const double rot_sigma = std::sqrt(min_eigenvalue<3>(refined.covariance.topLeftCorner<3, 3>()));
  const double dir_sigma = std::sqrt(min_eigenvalue<2>(refined.covariance.bottomRightCorner<2, 2>()));
  r.parallax_rad = median_parallax_rad(f1, f2, refined.inliers, refined.pose);
  if (!(rot_sigma <= o.max_rotation_sigma_rad)) {
    return done(VisionStatus::kDegenerate,
                "ill-conditioned geometry: best rotation sigma " + std::to_string(rot_sigma) + " rad");
  }
  std::string direction_problem;
  if (r.parallax_rad < o.min_parallax_ratio * r.residual_sigma_rad) {
    std::ostringstream os;
    os << "insufficient parallax: median " << r.parallax_rad << " rad vs residual sigma " << r.residual_sigma_rad
       << " rad (translation direction unobservable)";
    direction_problem = os.str();
  } else if (r.cheirality_ratio < o.min_cheirality_ratio) {
    direction_problem = "only " + std::to_string(r.cheirality_ratio) +
                        " of the inliers triangulate in front of both cameras";
  } else if (!(dir_sigma <= o.max_direction_sigma_rad)) {
    direction_problem = "ill-conditioned direction: best sigma " + std::to_string(dir_sigma) + " rad";
  }
  if (!direction_problem.empty() && !o.rotation_only) return done(VisionStatus::kDegenerate, direction_problem);

  // The rotation alone: the direction's variance huge and uncorrelated, so Sigma_v carries nothing on it.
  const double no_information = o.rotation_only_direction_sigma_rad * o.rotation_only_direction_sigma_rad;
  auto drop_direction = [&](Mat5& S) {
    make_uninformative(S, 3, no_information);
    make_uninformative(S, 4, no_information);
  };
  Mat5 Sigma_cam = refined.covariance;
  if (!direction_problem.empty()) drop_direction(Sigma_cam);
  RigVisionEstimate rig_est = to_rig_frame(refined.pose, Sigma_cam, rig_, prior_.T_mu, Sigma_c, o.scale_variance_factor);
  // What the day's spread learns from: the solution before any gate, so a deviation the calm-day gate
  // refuses still widens it (the prior's direction gate below would otherwise hide every gust in z).
  const RigVisionEstimate observed = rig_est;
  FusionResult fused = fuse_with_prior(rig_est.delta_v, rig_est.Sigma_v, Sigma_c, o.gate_k, o.gate_mode);
  if (o.gate_per_block) {
    // Rotation axes against gate.k; the position against the position the rotation implies
    // (position_gate, its NIS against gate.direction_nis). A direction beyond its gate (a wrong
    // direction branch, or a deviation the wing's geometry cannot confirm) leaves the rotation.
    // An axis off its gate while the others agree with the prior (a bias on one axis, e.g. from
    // occlusion-edge matches): the MAP fusion leaves that axis to the prior (made uninformative) and
    // measures the rest. The raw solution (measurement.*_vision, what the full filter gates against its
    // own prediction) keeps every axis: a true gust on that axis still reaches it.
    int failed = 0, failed_axes = 0;
    for (int a = 0; a < 3; ++a) {
      if (!(fused.gate_ratio(a) > o.gate_k * o.gate_k)) continue;
      ++failed;
      failed_axes |= 1 << a;
    }
    if (failed <= o.gate_max_dropped_rotation_axes) r.dropped_rotation_axes = failed_axes;
    auto for_fusion = [&](Mat6 S) {
      for (int a = 0; a < 3; ++a)
        if (r.dropped_rotation_axes & (1 << a)) make_uninformative(S, a, no_information);
      return S;
    };
    if (r.dropped_rotation_axes) {
      // The position is judged by the rotation it implies (position_gate), which the dropped axis no
      // longer constrains: the direction is left out too, and the pair measures the other axes only.
      if (direction_problem.empty() && o.rotation_only) {
        direction_problem = "a rotation axis beyond its gate was left to the prior: rotation only";
        drop_direction(Sigma_cam);
        rig_est = to_rig_frame(refined.pose, Sigma_cam, rig_, prior_.T_mu, Sigma_c, o.scale_variance_factor);
      }
      fused = fuse_with_prior(rig_est.delta_v, for_fusion(rig_est.Sigma_v), Sigma_c, o.gate_k, o.gate_mode);
    }
    const bool rotation_passed = fused.gate_ratio.head<3>().maxCoeff() <= o.gate_k * o.gate_k;
    const PositionGate position = position_gate(rig_est.delta_v, for_fusion(rig_est.Sigma_v), Sigma_c);
    if (rotation_passed && direction_problem.empty() && o.rotation_only && !(position.nis <= o.gate_direction_nis)) {
      std::ostringstream os;
      os << "direction disagrees with the rotation: position NIS " << position.nis << " > " << o.gate_direction_nis;
      direction_problem = os.str();
      drop_direction(Sigma_cam);
      rig_est = to_rig_frame(refined.pose, Sigma_cam, rig_, prior_.T_mu, Sigma_c, o.scale_variance_factor);
      fused = fuse_with_prior(rig_est.delta_v, for_fusion(rig_est.Sigma_v), Sigma_c, o.gate_k, o.gate_mode);
    }
    const bool direction_passed = !direction_problem.empty() || position.nis <= o.gate_direction_nis;
    fused.gate_ratio.tail<3>() = position.ratio;
    fused.gate_passed = rotation_passed && direction_passed && fused.delta_f.allFinite() && fused.Sigma_f.allFinite();
  }
  r.Sigma_cam = Sigma_cam;
  r.delta_v = rig_est.delta_v;
  r.Sigma_v = rig_est.Sigma_v;
  r.rotation_only = !direction_problem.empty();
  r.direction_message = direction_problem;
  r.measurement.gate_ratio = fused.gate_ratio;
  // This pair was judged by the day so far; the pairs after it also by what it saw.
  day_.observe(t_ns, observed.delta_v, observed.Sigma_v);
  if (!fused.gate_passed) {
    std::ostringstream os;
    os << "k-sigma gate: max (delta/sigma)^2 = " << fused.gate_ratio.maxCoeff() << " > " << o.gate_k * o.gate_k;
    VisionResult rejected = done(VisionStatus::kRejectedGate, os.str());
    // The solution stays attached: a gust takes the wing beyond the calm-day prior, and the full
    // filter judges it against its own prediction instead.
    if (rig_est.T_i1_i2.p.allFinite() && rig_est.Sigma_v.allFinite()) {
      rejected.measurement.T_i1_i2_vision = rig_est.T_i1_i2;
      rejected.measurement.covariance_vision = rig_est.Sigma_v;
      rejected.measurement.raw_vision_valid = true;
    }
    return rejected;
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
