#include "flexstereo/common/baseline_prior.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <fstream>

#include "flexstereo/common/camera.hpp"

namespace flexstereo {

void BaselinePrior::validate(const std::string& where) const {
  for (int i = 0; i < 6; ++i) {
    if (!(std::isfinite(sigma(i)) && sigma(i) > 0.0)) {
      throw ConfigError(where + ": sigma[" + std::to_string(i) + "] must be finite and > 0");
    }
  }
  if (sigma.head<3>().maxCoeff() > M_PI / 2) throw ConfigError(where + ": rotation sigma above 90 deg (degrees given as radians?)");
  if (sigma.tail<3>().maxCoeff() > 10.0) throw ConfigError(where + ": position sigma above 10 m (millimetres given as metres?)");
  if (!T_mu.p.allFinite() || !T_mu.q.coeffs().allFinite()) throw ConfigError(where + ": T_mu is not finite");
  if (!correlation.allFinite() || (correlation - correlation.transpose()).cwiseAbs().maxCoeff() > 1e-9 ||
      (correlation.diagonal().array() - 1.0).abs().maxCoeff() > 1e-9 || correlation.cwiseAbs().maxCoeff() > 1.0 + 1e-9) {
    throw ConfigError(where + ": correlation must be symmetric with a unit diagonal and entries in [-1, 1]");
  }
  if (Eigen::LLT<Mat6>(correlation).info() != Eigen::Success) {
    throw ConfigError(where + ": correlation is not positive definite");
  }
  quadratic.validate(where);
  if (quadratic.empty()) return;
  if (frames != PriorFrames::kI1I2) {
    // Only the two-IMU filter reads them, and re-expressing a parabola in other frames is not first order.
    throw ConfigError(where + ": quadratic terms are for a model of T_i1_i2");
  }
  const Mat6 S = conditional_covariance();
  const Vec6 inv_sd = S.diagonal().cwiseSqrt().cwiseInverse();
  if (Eigen::LLT<Mat6>(inv_sd.asDiagonal() * S * inv_sd.asDiagonal()).info() != Eigen::Success) {
    throw ConfigError(where + ": quadratic residual_correlation with the other axes' correlation is not positive definite");
  }
}

const char* to_string(PriorFrames f) { return f == PriorFrames::kC1C2 ? "T_c1_c2" : "T_i1_i2"; }

void BaselinePrior::validate_baseline(const std::string& where, RigImus imus) const {
  constexpr double kMinBaselineM = 1e-3;
  if (T_mu.p.norm() >= kMinBaselineM) return;
  if (frames == PriorFrames::kC1C2) throw ConfigError(where + ": T_mu (T_c1_c2) has a zero camera baseline");
  if (imus != RigImus::kOne) {
    throw ConfigError(where + ": T_mu (T_i1_i2) has a zero baseline; for a rig whose cameras share one IMU give the "
                              "model of T_c1_c2 (frames: T_c1_c2) with a sensor.yaml of `imus: 1`");
  }
}

BaselinePrior BaselinePrior::in_rig_frames(const StereoRig& rig) const {
  if (frames == PriorFrames::kI1I2) return *this;
  // T_i = A · T_c · B with A = T_i1_c1, B = T_c2_i2. A right perturbation (dtheta, dp) of T_c maps to
  // dtheta_i = R_B^T dtheta, dp_i = R_A dp - R_A R_c [p_B]x dtheta.
  const Pose A = rig.T_i1_c1, B = rig.T_i2_c2.inverse();
  const Mat3 R_A = A.q.toRotationMatrix(), R_B = B.q.toRotationMatrix(), R_c = T_mu.q.toRotationMatrix();
  Mat6 J = Mat6::Zero();
  J.topLeftCorner<3, 3>() = R_B.transpose();
  J.bottomLeftCorner<3, 3>() = -R_A * R_c * skew(B.p);
  J.bottomRightCorner<3, 3>() = R_A;
  const Mat6 S = J * covariance() * J.transpose();
  BaselinePrior out = *this;
  out.frames = PriorFrames::kI1I2;
  out.T_mu = A * T_mu * B;
  out.sigma = S.diagonal().cwiseSqrt();
  const Vec6 inv = out.sigma.cwiseInverse();
  out.correlation = inv.asDiagonal() * S * inv.asDiagonal();
  out.correlation = 0.5 * (out.correlation + out.correlation.transpose()).eval();
  out.correlation.diagonal().setOnes();
  return out;
}

BaselinePrior BaselinePrior::load_for_rig(const std::string& path, const StereoRig& rig) {
  const BaselinePrior p = load(path);
  p.validate_baseline(path, rig.imus);
  return p.in_rig_frames(rig);
}

BaselinePrior BaselinePrior::from_config(const ConfigNode& c) {
  BaselinePrior prior;
  const std::string frames = c.get<std::string>("frames", "T_i1_i2");
  if (frames.rfind("T_c1_c2", 0) == 0) {
    prior.frames = PriorFrames::kC1C2;
  } else if (frames.rfind("T_i1_i2", 0) != 0) {
    throw c.error("frames", "must start with T_i1_i2 (the rigs' relative pose) or T_c1_c2 (the cameras')");
  }
  prior.T_mu = pose_from_config(c.child("T_mu"));
  const auto sr = c.get_vector("sigma_rot_rad", {}, 3);
  const auto sp = c.get_vector("sigma_pos_m", {}, 3);
  prior.sigma << sr[0], sr[1], sr[2], sp[0], sp[1], sp[2];
  if (c.has("correlation")) {
    const auto r = c.get_vector("correlation", {}, 36);
    for (int i = 0; i < 36; ++i) prior.correlation(i / 6, i % 6) = r[i];
  }
  prior.variance_inflation = c.get_in_range("variance_inflation", 1.0, 1.0, 100.0);
  prior.num_samples = c.get<int>("num_samples", 0);
  if (c.has("quadratic")) {
    const ConfigNode q = c.child("quadratic");
    QuadraticWingTerms& t = prior.quadratic;
    t.axes = wing_axes_from_config(q, "axes");
    t.regressors = wing_axes_from_config(q, "regressors");
    t.scale = q.require<std::vector<double>>("scale");
    t.coeffs = q.require<std::vector<double>>("coeffs");
    t.residual_sigma = q.require<std::vector<double>>("residual_sigma");
    if (q.has("residual_correlation")) t.residual_correlation = q.require<std::vector<double>>("residual_correlation");
  }
  prior.validate(c.source());
  return prior;
}

BaselinePrior BaselinePrior::load(const std::string& path) {
  const ConfigNode c = ConfigNode::load_file(path);
  BaselinePrior p = from_config(c);
  c.check_all_used();
  return p;
}

void BaselinePrior::save(const std::string& path) const {
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::BeginMap;
  out << YAML::Key << "frames" << YAML::Value
      << (frames == PriorFrames::kC1C2 ? "T_c1_c2 (camera 1 <- camera 2, optical frames), local error q = q_mu * Exp(dtheta)"
                                       : "T_i1_i2 (rig 1 <- rig 2), local error q = q_mu * Exp(dtheta)");
  out << YAML::Key << "T_mu" << YAML::Value;
  pose_to_yaml(out, T_mu);
  out << YAML::Key << "sigma_rot_rad" << YAML::Value << YAML::Flow
      << std::vector<double>{sigma(0), sigma(1), sigma(2)};
  out << YAML::Key << "sigma_pos_m" << YAML::Value << YAML::Flow
      << std::vector<double>{sigma(3), sigma(4), sigma(5)};
  if (correlated()) {
    std::vector<double> r(36);
    for (int i = 0; i < 36; ++i) r[i] = correlation(i / 6, i % 6);
    out << YAML::Key << "correlation" << YAML::Comment("row-major 6x6 over [dtheta, dp]") << YAML::Value
        << YAML::Flow << r;
  }
  out << YAML::Key << "variance_inflation" << YAML::Value << variance_inflation;
  out << YAML::Key << "num_samples" << YAML::Value << num_samples;
  if (!quadratic.empty()) {
    out << YAML::Key << "quadratic"
        << YAML::Comment("delta[axis] = coeffs . [1, u_i, u_i u_j (i <= j)] + N(0, residual_sigma^2), u = delta[regressors] / scale")
        << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "axes" << YAML::Value << YAML::Flow << wing_axis_names(quadratic.axes);
    out << YAML::Key << "regressors" << YAML::Value << YAML::Flow << wing_axis_names(quadratic.regressors);
    out << YAML::Key << "scale" << YAML::Value << YAML::Flow << quadratic.scale;
    out << YAML::Key << "coeffs" << YAML::Comment("row-major, one row per axis") << YAML::Value << YAML::Flow
        << quadratic.coeffs;
    out << YAML::Key << "residual_sigma" << YAML::Value << YAML::Flow << quadratic.residual_sigma;
    if (!quadratic.residual_correlation.empty()) {
      out << YAML::Key << "residual_correlation" << YAML::Comment("row-major, per axis: with [roll .. z] of delta, the terms subtracted")
          << YAML::Value << YAML::Flow << quadratic.residual_correlation;
    }
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  std::ofstream f(path);
  if (!f) throw ConfigError(path + ": cannot write");
  f << "# flexstereo wing model (baseline prior), written by `flexstereo calib`\n" << out.c_str() << "\n";
}

}  // namespace flexstereo
