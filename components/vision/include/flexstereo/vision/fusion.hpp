#pragma once
// From the camera-frame 5-DOF solution to the rig-frame measurement, and the paper's MAP fusion with
// the baseline prior plus its k-sigma outlier gate ("Fusing the Baseline Prior with Visual Estimates",
// "Visual Outlier Rejection").
#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/camera.hpp"
#include "flexstereo/vision/options.hpp"
#include "flexstereo/vision/relative_pose.hpp"

namespace flexstereo::vision {

/// The vision solution in rig frames as a deviation from the prior mean.
struct RigVisionEstimate {
  Pose T_i1_i2;                     // T_i1_c1 · T_c1_c2 · T_c2_i2, camera baseline scaled to the prior's
  Vec6 delta_v = Vec6::Zero();      // pose_error(T_mu, T_i1_i2) = [delta_theta, delta_p]
  Mat6 Sigma_v = Mat6::Identity();  // covariance of delta_v
};

/// Maps the camera solution to rig frames. The unknown scale is fixed so that the camera baseline
/// |t_c1_c2| equals the prior mean T_mu's; its variance along the baseline is `scale_variance_factor`
/// times the prior covariance Sigma_c's in that direction (vision carries no scale information, so
/// fusion keeps the prior).
RigVisionEstimate to_rig_frame(const CameraRelativePose& pose, const Mat5& Sigma_cam, const StereoRig& rig,
                               const Pose& T_mu, const Mat6& Sigma_c, double scale_variance_factor);

/// The prior mean mapped to the camera frames (direction only), used to predict epipolar geometry.
CameraRelativePose prior_camera_pose(const StereoRig& rig, const BaselinePrior& prior);

struct FusionResult {
  Vec6 delta_f = Vec6::Zero();      // Sigma_c (Sigma_c + Sigma_v)^-1 delta_v
  Mat6 Sigma_f = Mat6::Identity();  // Sigma_c - Sigma_c (Sigma_c + Sigma_v)^-1 Sigma_c
  Vec6 gate_ratio = Vec6::Zero();   // per-axis delta_i^2 / variance_i (see GateMode)
  bool gate_passed = false;         // all gate_ratio <= k^2
};

/// MAP/KF fusion of the vision deviation with the zero-mean prior, and the per-axis k-sigma gate:
/// kInnovation: delta_i^2 / (Sigma_c,ii + Sigma_v,ii) > k^2 rejects; kPrior: delta_i^2 / Sigma_c,ii.
FusionResult fuse_with_prior(const Vec6& delta_v, const Mat6& Sigma_v, const Mat6& Sigma_c, double k,
                             GateMode mode);

/// The position block judged by the rotation: the wing's geometry ties its position deviation to its
/// rotation (z follows roll by the tip's lever arm), so given vision's rotation the prior predicts the
/// position, E[delta_p | delta_theta_v] = A delta_theta_v with A = Sigma_p,theta Sigma_theta,theta^-1.
/// nu = delta_p,v - A delta_theta,v has covariance S = [-A I] (Sigma_c + Sigma_v) [-A I]^T (the prior's
/// conditional spread plus vision's own errors). A translation direction that disagrees with the
/// rotation it came with is the stage's typical wrong solution, and it disagrees in a combination of
/// axes (vision's position errors are strongly correlated), so the test is the 3-dof NIS; the per-axis
/// ratios nu_i^2 / S_ii are for reading.
struct PositionGate {
  Vec3 ratio = Vec3::Zero();
  double nis = 0.0;
};
PositionGate position_gate(const Vec6& delta_v, const Mat6& Sigma_v, const Mat6& Sigma_c);

}  // namespace flexstereo::vision
