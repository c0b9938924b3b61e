#pragma once
// Options of the vision relative-pose stage (docs/vision.md explains every field; the defaults are the
// ones in bringup/params/vision.yaml).
#include <cstdint>
#include <string>

#include "flexstereo/common/config.hpp"

namespace flexstereo::vision {

enum class FeatureType { kOrb, kSift, kAkaze };
enum class MatcherType { kBruteForce, kFlann };
enum class SolverType { kOpenGv, kOpenCv };
/// How the k-sigma outlier gate reads the paper's formula (docs/vision.md, "Gate").
enum class GateMode { kInnovation, kPrior };

/// Covariance matching of the prior to the day (gate.adapt_*; DayMatchedPrior, docs/vision.md).
struct DayMatchOptions {
  double time_s = 3.0;         // the average falls over this time (0: off, the calm-day Sigma_c always)
  double attack_time_s = 0.5;  // and rises over this one (a gust builds within a few pairs)
  double sample_clip = 64.0;   // one solution counts as at most this x the calm-day variance (an 8 sigma
                               // deviation), so alpha <= sample_clip and a wrong solution widens by a step
};

struct VisionOptions {
  // --- features ---
  FeatureType feature = FeatureType::kOrb;
  int max_features = 1000;         // ORB/SIFT keypoint budget per image (AKAZE: its threshold decides)
  double orb_scale_factor = 1.2;   // pyramid decimation
  int orb_levels = 1;              // both views see the scene at the same range: no scale change
  int orb_fast_threshold = 20;     // on the equalised image (clahe_*), whose contrast is stretched
  int orb_patch_size = 31;         // also the edge threshold
  double sift_contrast_threshold = 0.04;
  double akaze_threshold = 1e-3;
  // Contrast-limited adaptive histogram equalisation of both images before detection and the subpixel
  // refinement (0 tiles = off): evens out vignetting and the two cameras' different gain and black level,
  // which otherwise thin the features where an image is darker and bias the match refinement.
  int clahe_tiles = 4;             // tiles per image side
  double clahe_clip_limit = 2.0;   // OpenCV's clip limit (histogram bins clipped at this x the mean)

  // --- matching ---
  MatcherType matcher = MatcherType::kBruteForce;  // Hamming for binary, L2 for SIFT; FLANN = LSH/KD-tree
  double ratio = 0.8;              // Lowe ratio test on the two nearest neighbours
  bool cross_check = true;         // keep only mutual best matches
  bool prior_band = true;          // drop matches outside the prior's epipolar band
  double prior_band_k = 4.0;       // band half-width in prior sigmas (must be >= gate_k)
  bool guided = true;              // compare descriptors only inside the prior's epipolar band (no brute force)
  double guided_margin = 1.5;      // candidate band = this x the band at infinity (depth widens it a little)
  double guided_cell_px = 24.0;    // grid cell of the candidate search [px of camera 2]
  // Candidates lie at most this angle from the point at infinity along the epipolar line: scene points
  // nearer than about baseline / this are not matched (infinity: the whole line in the image).
  double guided_max_parallax_rad = 0.35;
  bool subpixel = true;            // refine every match in image 2 to subpixel with Lucas-Kanade
  int subpixel_window_px = 11;     // LK window (odd)
  // Refine against the right image turned into the left camera's orientation by the prior's rotation
  // (vision/derotation.hpp): the window then differs from the left one by a shift only.
  bool subpixel_derotate = true;
  double subpixel_max_shift_px = 2.0;  // a refinement moving the match further than this drops it

  // --- 5-point RANSAC ---
  SolverType solver = SolverType::kOpenGv;
  bool opencv_usac = true;         // OpenCV solver: USAC_ACCURATE (true) or classic RANSAC
  double ransac_threshold_rad = 3e-3;  // inlier threshold as an angle (1.5 px at f = 500 px)
  int ransac_max_iterations = 500;
  double ransac_confidence = 0.999;
  int64_t seed = 0;                // >= 0: every pair reseeded with it (reproducible); -1: seeded from time

  // --- refinement and covariance ---
  bool refine = true;              // Gauss-Newton on the Sampson angular error of the inliers
  int refine_max_iterations = 10;
  double huber_rad = 1.5e-3;       // robust loss knee of the refinement
  bool prior_start = true;         // also refine from the prior mean; keep it unless RANSAC's is clearly better
  double ambiguity_tolerance = 10.0;  // "clearly": score lower by more than this many residual variances
  double small_sample_inliers = 20.0;  // covariance inflated by (1 + this / inliers)
  double covariance_inflation = 4.5;   // extra factor on Sigma_cam (chi^2-calibrated on flexstereo_sim)
  double scale_variance_factor = 1e4;  // along-baseline variance = this x prior's (vision has no scale)
  double rotation_sigma_floor_rad = 0.0;  // added in quadrature to each rotation axis (model error)
  // Lens-model error: a match's bearing noise grows by lens_error_fraction x the angle the camera's
  // distortion model bends its rays there, against keypoint_sigma_px of keypoint noise (0: off).
  double lens_error_fraction = 0.08;
  // Lens-model error shared by every ray of a camera: its model may be off by this share of its own
  // bend, along and across it, the same share everywhere; widens Sigma_cam by the pose error that
  // causes (a consider covariance, lens_model_covariance; 0: off).
  double lens_systematic_fraction = 0.02;
  double keypoint_sigma_px = 0.5;

  // --- quality checks (feature-poor / degenerate) ---
  int min_features = 80;           // per image
  int min_matches = 40;
  int min_inliers = 30;
  double min_inlier_ratio = 0.3;   // inliers / matches entering RANSAC
  double max_rotation_sigma_rad = 0.02;   // best-observed rotation axis beyond: degenerate
  double max_direction_sigma_rad = 0.5;   // best-observed direction axis beyond: degenerate
  double min_cheirality_ratio = 0.6;      // inliers triangulating in front of both cameras
  double min_parallax_ratio = 5.0;        // median parallax / residual sigma; below: points ~ at infinity

  // --- fusion with the prior ---
  double gate_k = 4.0;             // reject when any rotation axis (any axis unless per-block) is beyond k sigma
  double gate_direction_nis = 8.0; // per-block: the position's 3-dof NIS against the one the rotation
                                   // implies beyond this (chi^2(3) 95.4 %, i.e. 2 sigma) -> rotation only
  GateMode gate_mode = GateMode::kInnovation;
  bool gate_per_block = true;      // gate rotation and translation direction separately (rotation-only on a
                                   // direction failure) instead of all-or-nothing
  // per-block: up to this many rotation axes (rig frame) beyond gate.k are left to the prior (made
  // uninformative) instead of rejecting the pair, when the other rotation axes pass. 0: all or nothing.
  int gate_max_dropped_rotation_axes = 1;
  bool rotation_only = true;       // degenerate direction (points at infinity, bad cheirality): rotation only
  double rotation_only_direction_sigma_rad = 1.0;  // direction sigma written for a rotation-only result
  DayMatchOptions gate_adapt;      // the gate, the band and the fusion use the day-matched prior

  /// Reads the `vision:` section layout of bringup/params/vision.yaml; every error names file + key.
  static VisionOptions from_config(const ConfigNode& c);
  /// Loads a YAML file with a top-level `vision:` map and rejects unknown keys.
  static VisionOptions load(const std::string& path);
  /// Throws ConfigError (naming `where`) on inconsistent values.
  void validate(const std::string& where) const;
  /// One line per option, for the start-up log.
  std::string describe() const;
};

const char* to_string(FeatureType t);
const char* to_string(MatcherType t);
const char* to_string(SolverType t);
const char* to_string(GateMode t);

}  // namespace flexstereo::vision
