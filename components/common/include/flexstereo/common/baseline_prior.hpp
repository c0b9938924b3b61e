#pragma once
// The wing model (paper: "Establishing a Wing Model"): nominal relative pose T_mu of the rigs
// (T_i1_i2) and a zero-mean diagonal Gaussian of the local deviations delta_T = [delta_theta, delta_p],
// with q = q_mu ⊗ Exp(delta_theta), p = p_mu + delta_p.
#include <string>

#include "flexstereo/common/config.hpp"
#include "flexstereo/common/geometry.hpp"

namespace flexstereo {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

struct BaselinePrior {
  Pose T_mu;                     // mean T_i1_i2
  Vec6 sigma = Vec6::Constant(1e-3);  // per-axis sigma of delta_T [rad, rad, rad, m, m, m], inflation applied
  double variance_inflation = 1.1;    // factor already applied to the variances (paper: +10 %)
  int num_samples = 0;                // how many poses it was identified from

  Mat6 covariance() const { return sigma.cwiseAbs2().asDiagonal(); }
  /// Throws ConfigError naming `where` if sigmas are non-positive/non-finite or T_mu is not a pose.
  void validate(const std::string& where) const;
  static BaselinePrior load(const std::string& path);
  static BaselinePrior from_config(const ConfigNode& c);
  void save(const std::string& path) const;
};

}  // namespace flexstereo
