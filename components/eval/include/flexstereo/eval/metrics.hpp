#pragma once
// The paper's evaluation metrics as pure functions (docs/evaluation.md says how each formula is read).
#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/camera.hpp"
#include "flexstereo/common/stats.hpp"
#include "flexstereo/vision/undistort.hpp"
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

using flexstereo::mean;  // flexstereo/common/stats.hpp: NaN if empty, non-finite entries skipped
using flexstereo::median;
using flexstereo::percentile;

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

/// The left pixels that can have depth at all: rendered depth exists (not sky), the point lies in the
/// right camera's image, and it is the surface the right camera sees there. Occlusion: every left point
/// is splatted into the right image (nearest pixel, z-buffer); one more than `occlusion_tolerance`
/// (relative depth) behind the nearest there is hidden from the right camera. The cameras' distortion is
/// applied (camera 1's bearings tabulated once, for every frame of a rig).
class StereoVisibility {
 public:
  StereoVisibility(const PinholeCamera& cam1, const PinholeCamera& cam2);
  /// CV_8UC1, 255 = can have depth. T_c1_c2 maps camera-2 points into camera 1.
  cv::Mat mask(const cv::Mat& rendered_left, const Pose& T_c1_c2, double occlusion_tolerance) const;

 private:
  PinholeCamera cam1_, cam2_;
  vision::BearingTable bearings1_;
};

/// Coverage of an estimated depth map over the pixels that can have depth (StereoVisibility), in
/// bands of rendered depth [band_edges_m[k-1], band_edges_m[k]) (the first from 0, the last to
/// infinity), and the depth error of the covered pixels against the rendered depth: RMS (dominated by
/// the few pixels across depth edges and by the far ones, whose error grows as z²), mean absolute, and
/// the mean of |Δz| / z.
struct DepthCoverage {
  std::vector<double> band_edges_m;    // upper edges of all bands but the last
  std::vector<size_t> can, covered;    // per band (band_edges_m.size() + 1)
  size_t can_all = 0, covered_all = 0;
  double dz_rms_m = NAN;               // over the covered pixels
  double dz_abs_mean_m = NAN;          // mean |z_est - z_rendered| over the covered pixels
  double dz_rel_mean = NAN;            // mean |z_est - z_rendered| / z_rendered over the covered pixels
  double coverage(size_t band) const { return can[band] ? double(covered[band]) / double(can[band]) : NAN; }
  double coverage() const { return can_all ? double(covered_all) / double(can_all) : NAN; }
};
DepthCoverage depth_coverage(const cv::Mat& rendered_left, const cv::Mat& visible, const cv::Mat& D_est,
                             const std::vector<double>& band_edges_m);

/// Mean of the finite, positive pixels (NaN if none); *n gets their count.
double mean_valid_depth(const cv::Mat& depth_m, size_t* n = nullptr);

}  // namespace flexstereo::eval
