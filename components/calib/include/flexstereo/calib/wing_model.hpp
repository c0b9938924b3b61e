#pragma once
// Wing model identification (paper: "Establishing a Wing Model"): from samples of the true relative
// pose T_i1_i2, the mean transform T_mu (Markley mean quaternion, mean position) and the per-axis
// sigma of the local deviation delta_T = [delta_theta, delta_p] (q = q_mu ⊗ Exp(delta_theta),
// p = p_mu + delta_p), variances inflated to model an imperfect calibration (paper: +10 %).
#include <string>
#include <vector>

#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/config.hpp"

namespace flexstereo::calib {

struct CalibOptions {
  double variance_inflation = 1.1;  // factor on the variances (paper: +10 %)
  double min_sigma_rot_rad = 1e-6;  // floors so a rigid recording still gives a usable (valid) prior
  double min_sigma_pos_m = 1e-6;
  double skip_initial_s = 0.0;      // drop the start of a recording (settling transient)
  int min_samples = 10;             // fewer samples cannot give a meaningful sigma
  bool correlated = true;           // also identify the axes' correlations (BaselinePrior::correlation)
  double correlation_shrinkage = 0.01;  // off-diagonal correlations scaled by (1 - this): stays definite
  // Second-order terms (BaselinePrior::quadratic): these axes as quadratic functions of the regressors'
  // deviations, by least squares; empty = the Gaussian alone. Not identified when a regressor does
  // not move (its sigma at the floor) or for a model of T_c1_c2.
  std::vector<int> quadratic_axes = {1, 2, 3, 4, 5};  // pitch .. z: the span shortens, the lift curves and
                                                      // the twist grows with the bend
  std::vector<int> quadratic_regressors = {0};      // roll: the bend itself
  double min_quadratic_residual_fraction = 0.03;    // residual sigma floor, as a fraction of the axis's
                                                    // sigma: how the terms extrapolate into a gust, which
                                                    // a calm calibration cannot show
  double quadratic_max_information_share = 1.0;     // a term is kept only if its residual variance is at
                                                    // most this share of the Gaussian's variance of its
                                                    // axis given the regressors

  static CalibOptions from_config(const ConfigNode& c);
  static CalibOptions load(const std::string& path);
  std::string to_string() const;
};

/// Identifies the prior (with the second-order terms the options ask for). Throws
/// std::invalid_argument on too few or non-finite samples.
BaselinePrior identify_prior(const std::vector<Pose>& T_i1_i2_samples, const CalibOptions& options);
BaselinePrior identify_prior(const std::vector<Pose>& T_i1_i2_samples, double variance_inflation = 1.1);

/// Least-squares second-order terms of `axes` over `regressors` from deviations delta_T w.r.t. T_mu;
/// the residual variance is inflated like the prior's and floored at min_quadratic_residual_fraction
/// of the axis's sigma in `prior_covariance` (the Gaussian's Sigma_c), and the residuals' correlations
/// with the other axes are those of the data, shrunk by correlation_shrinkage. An axis whose term is
/// not tighter than the Gaussian's own conditional spread (quadratic_max_information_share) is left out.
/// Empty when a regressor's deviations do not spread beyond `min_spread` (per axis), there are too few
/// samples for the terms or no axis is kept.
QuadraticWingTerms identify_quadratic_terms(const std::vector<Vec6>& deviations, const CalibOptions& options,
                                            const Mat6& prior_covariance, const Vec6& min_spread);
/// sigma of `axis` given the `given` axes under the Gaussian S.
double gaussian_conditional_sigma(const Mat6& S, int axis, const std::vector<int>& given);

/// The paper's Table "gt" for a prior: mean rpy [deg], sigma [deg] (data and inflated), mean p [mm],
/// sigma [mm].
std::string format_prior_table(const BaselinePrior& prior);

}  // namespace flexstereo::calib
