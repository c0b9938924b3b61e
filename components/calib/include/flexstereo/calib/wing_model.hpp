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

  static CalibOptions from_config(const ConfigNode& c);
  static CalibOptions load(const std::string& path);
  std::string to_string() const;
};

/// Identifies the prior. Throws std::invalid_argument on too few or non-finite samples.
BaselinePrior identify_prior(const std::vector<Pose>& T_i1_i2_samples, const CalibOptions& options);
BaselinePrior identify_prior(const std::vector<Pose>& T_i1_i2_samples, double variance_inflation = 1.1);

/// The paper's Table "gt" for a prior: mean rpy [deg], sigma [deg] (data and inflated), mean p [mm],
/// sigma [mm].
std::string format_prior_table(const BaselinePrior& prior);

}  // namespace flexstereo::calib
