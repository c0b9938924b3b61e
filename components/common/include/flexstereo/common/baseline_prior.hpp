#pragma once
// The wing model (paper: "Establishing a Wing Model"): nominal relative pose T_mu of the rigs
// (T_i1_i2) and a zero-mean Gaussian of the local deviations delta_T = [delta_theta, delta_p], with
// q = q_mu ⊗ Exp(delta_theta), p = p_mu + delta_p. The paper's Gaussian is diagonal; `correlation`
// optionally adds the correlations of the axes (a wing that rolls also lifts its tip: roll and z
// move together), Sigma_c = diag(sigma) · correlation · diag(sigma).
#include <string>

#include "flexstereo/common/config.hpp"
#include "flexstereo/common/geometry.hpp"

namespace flexstereo {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

struct BaselinePrior {
  Pose T_mu;                     // mean T_i1_i2
  Vec6 sigma = Vec6::Constant(1e-3);  // per-axis sigma of delta_T [rad, rad, rad, m, m, m], inflation applied
  Mat6 correlation = Mat6::Identity();  // unit diagonal; identity = the paper's diagonal model
  double variance_inflation = 1.1;    // factor already applied to the variances (paper: +10 %)
  int num_samples = 0;                // how many poses it was identified from

  Mat6 covariance() const { return sigma.asDiagonal() * correlation * sigma.asDiagonal(); }
  bool correlated() const { return !correlation.isIdentity(0.0); }
  /// Throws ConfigError naming `where` if sigmas are non-positive/non-finite, T_mu is not a pose or
  /// the correlation is not a symmetric positive-definite matrix with a unit diagonal.
  void validate(const std::string& where) const;
  static BaselinePrior load(const std::string& path);
  static BaselinePrior from_config(const ConfigNode& c);
  void save(const std::string& path) const;
};

}  // namespace flexstereo
