#include "flexstereo/vision/fusion.hpp"

#include <Eigen/Cholesky>

namespace flexstereo::vision {
namespace {

// Rig pose of a camera-frame solution with camera baseline length `scale`.
Pose rig_pose(const CameraRelativePose& c, double scale, const StereoRig& rig) {
  return rig.T_i1_i2(Pose(c.q_c1_c2, scale * c.t_c1_c2));
}

}  // namespace

CameraRelativePose prior_camera_pose(const StereoRig& rig, const BaselinePrior& prior) {
  const Pose T = rig.T_c1_c2(prior.T_mu);
  CameraRelativePose c;
  c.q_c1_c2 = T.q;
  c.t_c1_c2 = T.p.normalized();
  return c;
}

RigVisionEstimate to_rig_frame(const CameraRelativePose& pose, const Mat5& Sigma_cam, const StereoRig& rig,
                               const Pose& T_mu, const Mat6& Sigma_c, double scale_variance_factor) {
  const double scale = rig.T_c1_c2(T_mu).p.norm();
  RigVisionEstimate out;
  out.T_i1_i2 = rig_pose(pose, scale, rig);
  out.delta_v = pose_error(T_mu, out.T_i1_i2);

  // G = d delta / d x (5-DOF camera perturbation), central differences; the map is smooth and cheap.
  constexpr double kStep = 1e-7;
  Eigen::Matrix<double, 6, 5> G;
  for (int k = 0; k < 5; ++k) {
    Vec5 d = Vec5::Zero();
    d(k) = kStep;
    const Vec6 a = pose_error(T_mu, rig_pose(perturb(pose, d), scale, rig));
    const Vec6 b = pose_error(T_mu, rig_pose(perturb(pose, -d), scale, rig));
    G.col(k) = (a - b) / (2.0 * kStep);
  }
  // Scale direction: d delta / d scale (only delta_p moves, along the camera baseline in rig axes).
  Vec6 u = Vec6::Zero();
  u.tail<3>() = (rig.T_i1_c1.q * pose.t_c1_c2).normalized();
  const double prior_var_along = u.transpose() * Sigma_c * u;
  out.Sigma_v = G * Sigma_cam * G.transpose() + scale_variance_factor * prior_var_along * u * u.transpose();
  out.Sigma_v = 0.5 * (out.Sigma_v + out.Sigma_v.transpose());
  return out;
}

FusionResult fuse_with_prior(const Vec6& delta_v, const Mat6& Sigma_v, const Mat6& Sigma_c, double k,
                             GateMode mode) {
  FusionResult r;
  const Mat6 S = Sigma_c + Sigma_v;
  const Eigen::LDLT<Mat6> ldlt(S);
  // Kalman gain of the direct measurement of the deviation: K = Sigma_c S^-1 (S, Sigma_c symmetric).
  const Mat6 K = ldlt.solve(Sigma_c).transpose();
  r.delta_f = K * delta_v;
  r.Sigma_f = Sigma_c - K * Sigma_c;
  r.Sigma_f = 0.5 * (r.Sigma_f + r.Sigma_f.transpose());
  for (int i = 0; i < 6; ++i) {
    const double var = mode == GateMode::kPrior ? Sigma_c(i, i) : S(i, i);
    r.gate_ratio(i) = delta_v(i) * delta_v(i) / var;
  }
  r.gate_passed = delta_v.allFinite() && Sigma_v.allFinite() && r.gate_ratio.maxCoeff() <= k * k &&
                  r.delta_f.allFinite() && r.Sigma_f.allFinite();
  return r;
}

PositionGate position_gate(const Vec6& delta_v, const Mat6& Sigma_v, const Mat6& Sigma_c) {
  const Mat3 A = Sigma_c.topLeftCorner<3, 3>().ldlt().solve(Sigma_c.topRightCorner<3, 3>()).transpose();
  Eigen::Matrix<double, 3, 6> B;  // nu = B delta
  B << -A, Mat3::Identity();
  const Vec3 nu = B * delta_v;
  const Mat3 S = B * (Sigma_c + Sigma_v) * B.transpose();
  PositionGate g;
  g.ratio = nu.cwiseAbs2().cwiseQuotient(S.diagonal());
  g.nis = nu.dot(S.ldlt().solve(nu));
  return g;
}

}  // namespace flexstereo::vision
