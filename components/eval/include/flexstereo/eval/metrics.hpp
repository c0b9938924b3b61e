#pragma once
// The paper's evaluation metrics as pure functions (docs/evaluation.md says how each formula is read).
#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/dataset/dataset.hpp"

namespace flexstereo::eval {

using dataset::StampedPose;

/// δ_i = pose_error(T_true(t_i), T_est(t_i)) = [δθ (rad), Δp (m)] at every estimate stamp t_i inside
/// the ground-truth time range (truth interpolated there); estimates outside it are skipped.
struct PoseErrorSeries {
  std::vector<int64_t> t_ns;
  std::vector<Vec6> delta;
};
PoseErrorSeries pose_errors(const std::vector<StampedPose>& truth, const std::vector<StampedPose>& estimates);

/// Per-axis sqrt(mean δ_k²). Throws std::invalid_argument on an empty series.
Vec6 rmse_per_axis(const std::vector<Vec6>& delta);

/// Mean relative pose of a series (Markley quaternion mean, mean position).
Pose mean_pose(const std::vector<StampedPose>& poses);
/// Per-axis standard deviation of the true deviation pose_error(T_mu, T_true) (paper's Table "gt" σ).
Vec6 deviation_sigma(const std::vector<StampedPose>& truth, const Pose& T_mu);

/// Normalised error per estimate: e_i = ‖δ_i ⊘ σ‖ / √6 (RMS over the six axes of δ in units of the true
/// deviation's σ). A fixed baseline gives mean(e²) = 1; the paper's box plot shows the e_i distribution.
std::vector<double> normalised_errors(const std::vector<Vec6>& delta, const Vec6& sigma);

double mean(const std::vector<double>& v);    // NaN if empty (NaN entries skipped)
double median(std::vector<double> v);         // NaN if empty (NaN entries skipped)
double percentile(std::vector<double> v, double q);

/// One depth map against a reference (both CV_32FC1, same size, NaN = invalid):
///  dz_rms_m   = sqrt(mean over pixels valid in BOTH of (D - D̂)²)   (paper: "RMS error ... valid pixels")
///  incomplete = #(valid in D ∧ invalid in D̂) / #(valid in D)        (paper's Δ#, read without the √)
/// dz_rms_m is NaN when no pixel is valid in both; incomplete NaN when D has no valid pixel.
struct DepthComparison {
  double dz_rms_m = NAN;
  double incomplete = NAN;
  size_t n_ref_valid = 0, n_both_valid = 0, n_missing = 0;
};
DepthComparison compare_depth(const cv::Mat& D_ref, const cv::Mat& D_est);

/// Mean of the finite, positive pixels (NaN if none); *n gets their count.
double mean_valid_depth(const cv::Mat& depth_m, size_t* n = nullptr);

}  // namespace flexstereo::eval
