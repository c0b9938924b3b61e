#pragma once
// The wing prior matched to the day from vision's own solutions (covariance matching). The calibration
// flight's Sigma_c describes a calm day; on a gustier one the wing goes many of its sigmas out, and a
// gate and an epipolar band sized on Sigma_c refuse exactly the pairs that see it. The wing's response
// to turbulence is linear, so a rougher day scales the deviations' covariance and keeps its shape (the
// tip's geometry: z follows roll by the lever arm): the day's prior is alpha Sigma_c. Per axis i, a
// solution's deviation delta_i has E[delta_i^2] = alpha Sigma_c,ii + s_ii (s = Sigma_v, its own
// covariance), so (delta_i^2 - s_ii) / Sigma_c,ii estimates alpha; the axes are combined by how well the
// solution resolves them, and averaged over time. It is fed every solution of good quality, whether
// or not the gate took it: a gate once passed would otherwise never widen. docs/vision.md, "Matched to
// the day".
#include <cstdint>

#include "flexstereo/common/baseline_prior.hpp"  // Vec6, Mat6
#include "flexstereo/vision/options.hpp"

namespace flexstereo::vision {

class DayMatchedPrior {
 public:
  /// Sigma_c: the calm-day model (symmetric positive definite).
  DayMatchedPrior(const Mat6& Sigma_c, const DayMatchOptions& options);

  /// Feeds one solution's deviation from the prior mean and its covariance, stamped t_ns. Axis i counts
  /// where the solution resolves it at least as well as the day's prior (s_ii <= alpha Sigma_c,ii), by
  /// w_i = (alpha Sigma_c,ii / (alpha Sigma_c,ii + s_ii))^2, its information relative to an exact
  /// measurement, and the solution as a whole by its best-resolved axis: the along-baseline scale and a
  /// rotation-only result's direction do not count, a solution that resolves nothing does not move it.
  void observe(int64_t t_ns, const Vec6& delta_v, const Mat6& Sigma_v);

  /// The day's covariance alpha Sigma_c (Sigma_c until a solution has widened it).
  Mat6 covariance() const { return alpha_ * Sigma_c_; }
  /// alpha: 1 on a day like the calibration flight, at most sample_clip.
  double scale() const { return alpha_; }

 private:
  DayMatchOptions o_;
  Mat6 Sigma_c_ = Mat6::Identity();
  double alpha_ = 1.0;  // the attack/release average itself, floored at 1
  int64_t t_ns_ = -1;
};

}  // namespace flexstereo::vision
