#pragma once
// The wing model (paper: "Establishing a Wing Model"): nominal relative pose T_mu of the rigs
// (T_i1_i2) and a zero-mean Gaussian of the local deviations delta_T = [delta_theta, delta_p], with
// q = q_mu ⊗ Exp(delta_theta), p = p_mu + delta_p. The paper's Gaussian is diagonal; `correlation`
// optionally adds the correlations of the axes (a wing that rolls also lifts its tip: roll and z
// move together), Sigma_c = diag(sigma) · correlation · diag(sigma).
// The model is of T_i1_i2 (two IMU rigs, the paper's case) or of T_c1_c2 (a rig whose cameras share one
// IMU, or that has none: there the flex is between the cameras). Every stage works in rig frames, so a
// T_c1_c2 model is re-expressed once, with the rig's fixed extrinsics, by in_rig_frames().
#include <string>
#include <vector>

#include "flexstereo/common/camera.hpp"
#include "flexstereo/common/config.hpp"
#include "flexstereo/common/geometry.hpp"

namespace flexstereo {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

/// Which relative pose the model describes; YAML key `frames`, whose text starts with the name.
enum class PriorFrames { kI1I2, kC1C2 };
const char* to_string(PriorFrames f);  // "T_i1_i2" | "T_c1_c2"

/// Axis names of delta_T in YAML and messages: roll, pitch, yaw (delta_theta x, y, z), x, y, z (delta_p).
int wing_axis_index(const std::string& name);  // -1 for an unknown name
const char* wing_axis_name(int axis);
/// A YAML list of axis names (`key` of `c`, required) as axis indices; throws naming the key.
std::vector<int> wing_axes_from_config(const ConfigNode& c, const std::string& key);
std::vector<std::string> wing_axis_names(const std::vector<int>& axes);
std::string join_wing_axes(const std::vector<int>& axes, const char* separator);
/// Throws ConfigError naming `where` unless axes and regressors are distinct axes 0..5, at least one
/// regressor, none of them also modelled.
void validate_wing_term_axes(const std::vector<int>& axes, const std::vector<int>& regressors, const std::string& where);

/// Second-order terms of the wing model (empty: the Gaussian is the whole model). A bending wing
/// moves on a curve no Gaussian holds: its span shortens with the square of the bend, so the
/// baseline's length (y) follows roll on a parabola, the tip's lift (z) bends away from the line the
/// Gaussian's correlation draws, and the tip's twist (yaw, x) sits still in a small bend and grows in
/// a large one, all as the bend grows into a gust. Each axis k of `axes`
/// follows the deviations of the `regressors` (u_i = delta[regressors_i] / scale_i):
///   delta_k = f_k(delta) + e_k,  f_k = c_k0 + sum_i c_ki u_i + sum_{i<=j} c_kij u_i u_j,  sd(e_k) = residual_sigma_k.
/// The residuals e_k stay correlated with the other axes and with each other (yaw and x share the
/// tip's twist): `residual_correlation` holds, per modelled axis, its correlation with each axis of
/// h(delta) = delta with delta_k - f_k(delta) on the modelled axes. The filter's prior update holds
/// h(delta) under conditional_covariance(), the Gaussian of h. Every other use of the prior (MAP
/// fusion, guided matching, resets, the fixed baseline) reads the Gaussian of delta alone
/// (docs/filter.md "Second-order wing terms").
struct QuadraticWingTerms {
  std::vector<int> axes;            // modelled axes, distinct
  std::vector<int> regressors;      // distinct, none of them in `axes`
  std::vector<double> scale;        // per regressor, > 0 (the regressor's spread: well-conditioned terms)
  std::vector<double> coeffs;       // per axis num_coeffs(), row-major: constant, u_i, then u_i u_j for i <= j
  std::vector<double> residual_sigma;  // per axis [rad or m], inflation applied
  // Per axis 6 values, row-major: correlation of e_k with h's axes [roll .. z] (1 on its own axis;
  // symmetric between modelled axes). Empty: each e_k independent of the rest.
  std::vector<double> residual_correlation;

  bool empty() const { return axes.empty(); }
  int num_coeffs() const;  // 1 + n + n (n + 1) / 2 for n regressors
  /// The monomials [1, u_i, u_i u_j (i <= j)] of a deviation, and optionally their derivatives by delta.
  Eigen::VectorXd monomials(const Vec6& delta, Eigen::Matrix<double, Eigen::Dynamic, 6>* d_delta = nullptr) const;
  /// h(delta): the deviation with f_k subtracted on the modelled axes, and optionally G = dh/ddelta
  /// (the identity but for the modelled rows).
  Vec6 residual(const Vec6& delta, Mat6* G = nullptr) const;
  /// Throws ConfigError naming `where` on inconsistent sizes, bad axes, non-finite or non-positive values.
  void validate(const std::string& where) const;
};

struct BaselinePrior {
  PriorFrames frames = PriorFrames::kI1I2;
  Pose T_mu;                     // mean T_i1_i2 (or T_c1_c2, per `frames`)
  Vec6 sigma = Vec6::Constant(1e-3);  // per-axis sigma of delta_T [rad, rad, rad, m, m, m], inflation applied
  Mat6 correlation = Mat6::Identity();  // unit diagonal; identity = the paper's diagonal model
  double variance_inflation = 1.1;    // factor already applied to the variances (paper: +10 %)
  int num_samples = 0;                // how many poses it was identified from
  QuadraticWingTerms quadratic;       // optional second-order terms (T_i1_i2 models only)

  Mat6 covariance() const { return sigma.asDiagonal() * correlation * sigma.asDiagonal(); }
  /// Covariance of h(delta) (QuadraticWingTerms::residual), what the filter's prior update holds:
  /// Sigma_c with each modelled axis's row and column replaced by its residual's (residual_sigma,
  /// residual_correlation); Sigma_c itself without terms.
  Mat6 conditional_covariance() const;
  bool correlated() const { return !correlation.isIdentity(0.0); }
  /// One line for reports: which model this is ("Gaussian, correlated axes; second-order terms y, z
  /// given roll (residual sigma 0.11, 1.65 mm)").
  std::string describe() const;
  /// Throws ConfigError naming `where` if sigmas are non-positive/non-finite, T_mu is not a pose, the
  /// correlation is not a symmetric positive-definite matrix with a unit diagonal, or the terms are
  /// inconsistent (conditional_covariance() not positive definite).
  void validate(const std::string& where) const;
  /// Throws ConfigError naming `where` if T_mu has no baseline where `rig` must have one: always for a
  /// T_c1_c2 model (the cameras are apart), and for a T_i1_i2 model unless the cameras share one IMU.
  void validate_baseline(const std::string& where, RigImus imus) const;
  /// The same model of T_i1_i2 = T_i1_c1 · T_c1_c2 · T_c2_i2 (first order in the deviation, which is
  /// exact for the mean and the covariance up to O(sigma^3)); a T_i1_i2 model is returned unchanged.
  BaselinePrior in_rig_frames(const StereoRig& rig) const;
  /// load() followed by validate_baseline() and in_rig_frames(): what every stage runs on.
  static BaselinePrior load_for_rig(const std::string& path, const StereoRig& rig);
  static BaselinePrior load(const std::string& path);
  static BaselinePrior from_config(const ConfigNode& c);
  void save(const std::string& path) const;
};

}  // namespace flexstereo
