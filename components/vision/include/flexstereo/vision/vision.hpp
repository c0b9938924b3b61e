#pragma once
// The vision relative-pose stage (paper: "Vision-Based Relative Pose Measurements", "Fusing the
// Baseline Prior with Visual Estimates", "Visual Outlier Rejection"): one stereo pair in, one
// RelativePoseMeasurement for the EKF out. Plain library, no middleware; not thread-safe per instance.
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/camera.hpp"
#include "flexstereo/common/measurements.hpp"
#include "flexstereo/vision/day_prior.hpp"
#include "flexstereo/vision/derotation.hpp"
#include "flexstereo/vision/features.hpp"
#include "flexstereo/vision/fusion.hpp"
#include "flexstereo/vision/options.hpp"
#include "flexstereo/vision/relative_pose.hpp"
#include "flexstereo/vision/undistort.hpp"

namespace flexstereo::vision {

struct StageTimings {
  double detect_ms = 0.0, match_ms = 0.0, subpixel_ms = 0.0, ransac_ms = 0.0, refine_ms = 0.0, total_ms = 0.0;
};

struct VisionResult {
  VisionStatus status = VisionStatus::kInvalidInput;
  std::string message;  // why it was rejected (empty when accepted)

  // Raw camera-frame solution (valid when has_solution): x_c1 = R_c1_c2 x_c2 + t, |t_dir| = 1.
  bool has_solution = false;
  Quat q_c1_c2 = Quat::Identity();
  Vec3 t_dir_c1_c2 = Vec3::Zero();
  Mat5 Sigma_cam = Mat5::Identity();  // over [rotation error in c2 (rad), tangent direction error (rad)]
  Vec6 delta_v = Vec6::Zero();        // rig-frame deviation from the prior mean
  Mat6 Sigma_v = Mat6::Identity();    // its covariance over [delta_theta, delta_p]
  double residual_sigma_rad = 0.0;
  double cheirality_ratio = 0.0;
  bool prior_branch = false;          // the refinement started from the prior won (see prior_start)
  bool prior_free_matching = false;   // too few matches inside the prior's band: matched without it
  double prior_scale = 1.0;           // alpha of the day-matched prior this pair was judged by
                                      // (DayMatchedPrior::scale)
  double parallax_rad = 0.0;          // median angle between f1 and R f2 over the inliers
  /// Accepted with the rotation only: the translation direction was unobservable or failed its gate.
  /// Sigma_cam's direction block is then rotation_only_direction_sigma_rad^2 (uncorrelated), so Sigma_v
  /// and the measurement carry no translation information; `direction_message` says why.
  bool rotation_only = false;
  std::string direction_message;
  /// Rotation axes (rig frame, bit i = axis i) beyond gate.k that were left to the prior
  /// (gate.max_dropped_rotation_axes): the pair still measures the others.
  int dropped_rotation_axes = 0;

  int num_features1 = 0, num_features2 = 0;
  int num_matches = 0;       // after ratio test, cross-check and prior band
  int num_band_rejected = 0; // matches dropped by the prior epipolar band
  int num_subpixel_rejected = 0;  // matches whose subpixel refinement failed or moved too far
  int num_inliers = 0;       // after refinement
  double inlier_ratio = 0.0;
  StageTimings timings;

  RelativePoseMeasurement measurement;  // for the EKF (prior pseudo-measurement unless accepted)
};

class VisionRelativePose {
 public:
  /// Throws ConfigError when options, rig intrinsics or prior are invalid.
  VisionRelativePose(const VisionOptions& options, const StereoRig& rig, const BaselinePrior& prior);

  /// Processes one synchronised pair (left = camera 1, right = camera 2, CV_8UC1 at the rig's sizes).
  /// Never throws on bad images: reports kInvalidInput with a message and the prior measurement.
  /// Pairs go in time order: each good solution matches the prior to the day (DayMatchedPrior) for
  /// the pairs after it; pairs with one stamp (t_ns = 0, single pairs) leave it at the calm day's.
  VisionResult process(const cv::Mat& left, const cv::Mat& right, int64_t t_ns = 0);

  /// A new prior (e.g. re-identified wing model) without rebuilding detectors; the day starts again.
  void set_prior(const BaselinePrior& prior);
  /// New options between pairs, for those read per pair (matching band and ratio, RANSAC, refinement,
  /// quality checks, gate, rotation-only fallback). Throws ConfigError naming the field when `o` differs
  /// in what the detector, the matcher or the day matching were built with (feature type and budget,
  /// ORB/SIFT/AKAZE settings, CLAHE, matcher type, ratio, cross check, gate_adapt), or fails
  /// VisionOptions::validate; the options are then unchanged.
  void set_options(const VisionOptions& o);
  /// The prior's covariance matched to the day so far.
  const DayMatchedPrior& day_prior() const { return day_; }
  const VisionOptions& options() const { return options_; }
  const StereoRig& rig() const { return rig_; }
  const BaselinePrior& prior() const { return prior_; }

 private:
  /// The prior's epipolar geometry: E under the prior mean and its derivative along each principal
  /// direction of Sigma_c, scaled by that direction's sigma (the first-order spread of the epipolar
  /// error, correlations included), recomputed when the prior changes; band_sigma scales it to the day.
  struct PriorEpipolar {
    CameraRelativePose pose;
    Mat3 E0 = Mat3::Zero();
    Mat3 dE_sigma[6];
  };
  void update_prior_epipolar();
  /// First-order sigma of the epipolar (Sampson) error of (f1, f2) under the day's prior covariance.
  double band_sigma(const Vec3& f1, const Vec3& f2) const;
  /// Keeps matches consistent with the prior's epipolar geometry within prior_band_k sigma.
  std::vector<int> prior_band(const Bearings& f1, const Bearings& f2) const;
  /// Descriptor matches: inside the prior's epipolar band (guided, by_prior) or brute force.
  std::vector<cv::DMatch> match(const FeatureSet& fs1, const FeatureSet& fs2, const Bearings& all1,
                                const Bearings& all2, bool by_prior) const;
  void finish_with_prior(VisionResult& r, VisionStatus status, const std::string& why) const;

  VisionOptions options_;
  StereoRig rig_;
  BaselinePrior prior_;
  DayMatchedPrior day_;
  FeatureExtractor extractor_;
  FeatureMatcher matcher_;
  BearingTable bearings1_, bearings2_;  // raw pixel -> bearing of each camera
  PriorEpipolar epi_;
  Derotation derotation_;  // the right image in the left camera's orientation (prior mean), for LK
};

}  // namespace flexstereo::vision
