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

#include "flexstereo/common/camera.hpp"
#include "flexstereo/common/config.hpp"
#include "flexstereo/common/geometry.hpp"

namespace flexstereo {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

/// Which relative pose the model describes; YAML key `frames`, whose text starts with the name.
enum class PriorFrames { kI1I2, kC1C2 };
const char* to_string(PriorFrames f);  // "T_i1_i2" | "T_c1_c2"

struct BaselinePrior {
  PriorFrames frames = PriorFrames::kI1I2;
  Pose T_mu;                     // mean T_i1_i2 (or T_c1_c2, per `frames`)
  Vec6 sigma = Vec6::Constant(1e-3);  // per-axis sigma of delta_T [rad, rad, rad, m, m, m], inflation applied
  Mat6 correlation = Mat6::Identity();  // unit diagonal; identity = the paper's diagonal model
  double variance_inflation = 1.1;    // factor already applied to the variances (paper: +10 %)
  int num_samples = 0;                // how many poses it was identified from

  Mat6 covariance() const { return sigma.asDiagonal() * correlation * sigma.asDiagonal(); }
  bool correlated() const { return !correlation.isIdentity(0.0); }
  /// Throws ConfigError naming `where` if sigmas are non-positive/non-finite, T_mu is not a pose or
  /// the correlation is not a symmetric positive-definite matrix with a unit diagonal.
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
