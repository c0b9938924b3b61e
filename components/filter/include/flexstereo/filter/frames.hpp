#pragma once
// The filter's state T_i1_i2 mapped to the cameras: T_c1_c2 = T_c1_i1 · T_i1_i2 · T_i2_c2 and its
// covariance, both over the local error [delta_theta, delta_p] (q = q_hat ⊗ Exp(delta_theta)).
#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/camera.hpp"

namespace flexstereo::filter {

/// Jacobian of the local error of T_c1_c2 with respect to the local error of T_i1_i2 (fixed
/// extrinsics A = T_c1_i1, B = T_i2_c2): dtheta_c = R_B^T dtheta, dp_c = R_A (dp - R [p_B]x dtheta).
Mat6 jacobian_c1_c2_wrt_i1_i2(const StereoRig& rig, const Pose& T_i1_i2);

/// Covariance of T_c1_c2 from the covariance of T_i1_i2 (first order).
Mat6 covariance_c1_c2(const StereoRig& rig, const Pose& T_i1_i2, const Mat6& cov_i1_i2);

}  // namespace flexstereo::filter
