#pragma once
// Camera-frame relative pose from bearing correspondences: 5-point RANSAC (OpenGV Nister or OpenCV),
// Gauss-Newton refinement on the Sampson angular error, and the covariance of the 5-DOF solution.
// Convention (OpenGV's): x_c1 = R_c1_c2 x_c2 + t_c1_c2, |t_c1_c2| = 1. OpenCV's recoverPose returns
// the inverse (x_c2 = R x_c1 + t); the conversion happens in one place (relative_pose.cpp).
#include <vector>

#include "flexstereo/common/geometry.hpp"
#include "flexstereo/vision/options.hpp"

namespace flexstereo::vision {

using Bearings = std::vector<Vec3>;  // unit vectors in the camera frame
using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;

struct CameraRelativePose {
  Quat q_c1_c2 = Quat::Identity();
  Vec3 t_c1_c2 = Vec3::UnitX();  // unit translation direction
};

/// E = [t]x R: f1^T E f2 = 0 for a noise-free correspondence.
Mat3 essential(const CameraRelativePose& T);
/// First-order geometric (Sampson) error of a bearing pair on the unit sphere, in radians: the
/// algebraic error over the norm of its gradient in the two tangent planes.
double sampson_angular_error(const Mat3& E, const Vec3& f1, const Vec3& f2);
/// The same error and, for k < n, its exact derivative along the direction dE[k] of the essential
/// matrix (d/ds of the error at E + s dE[k], s = 0), written to d[k]. Refinement and the prior's
/// epipolar band need these per correspondence; difference quotients would cost two errors each.
double sampson_angular_error(const Mat3& E, const Mat3* dE, int n, const Vec3& f1, const Vec3& f2, double* d);

/// Orthonormal basis of the plane perpendicular to the unit vector t (columns).
Eigen::Matrix<double, 3, 2> tangent_basis(const Vec3& t);
/// The 5-DOF local perturbation used for refinement and covariance:
/// q = q_hat ⊗ Exp(x[0:3]) (rotation error in c2), t = normalise(t_hat + B x[3:5]), B = tangent_basis.
CameraRelativePose perturb(const CameraRelativePose& T, const Vec5& x);
/// d essential(perturb(T, x)) / d x_k at x = 0 (|t_c1_c2| = 1): [t]x R [e_k]x for the rotation
/// (k < 3), [B e_(k-3)]x R for the direction.
Mat3 essential_derivative(const CameraRelativePose& T, int k);

struct RansacResult {
  bool ok = false;
  CameraRelativePose pose;
  std::vector<int> inliers;  // indices into the bearing lists
  int iterations = 0;
};
/// 5-point RANSAC with the configured solver; `options.seed >= 0` makes it reproducible.
RansacResult ransac_relative_pose(const Bearings& f1, const Bearings& f2, const VisionOptions& options);

struct RefinedPose {
  bool ok = false;
  CameraRelativePose pose;
  Mat5 covariance = Mat5::Identity();  // over the perturbation x of `perturb`
  std::vector<int> inliers;           // final inlier set (Sampson error <= RANSAC threshold)
  double residual_sigma_rad = 0.0;    // robust residual standard deviation
  int iterations = 0;
};
/// Gauss-Newton with a Huber loss over the inliers (skipped when options.refine is false), inlier
/// re-selection over all pairs, and covariance = s^2 (J^T W J)^-1, inflated for small inlier sets.
/// `noise_scale[i]` (>= 1, empty = all 1) is the relative bearing noise of pair i: the pyramid scale of
/// its keypoints, the lens model's error there. Residuals are divided by it in the fit and the
/// covariance, so such matches weigh less; s^2 is the noise of a match of scale 1, taken as the larger of
/// the scaled and the unscaled residuals' estimate (never optimistic when the scales overstate the
/// others' noise). The inlier re-selection uses the one threshold for all. A direction the data cannot see at all gets a huge variance.
RefinedPose refine_relative_pose(const Bearings& f1, const Bearings& f2, const std::vector<int>& inliers,
                                 const CameraRelativePose& initial, const VisionOptions& options,
                                 const std::vector<double>& noise_scale = {});

/// Covariance the refined pose inherits from a systematic error of the two lens models, which no
/// number of matches averages away (a Schmidt "consider" covariance: the error is not estimated).
/// Each camera's model may be off by a share of its own bend, the same share for every ray: along the
/// bend (`bend1[i]`, `bend2[i]`: lens_bend of each match's bearings) and across it, four independent
/// shares of standard deviation `fraction`. Their effect on the Gauss-Newton optimum over `inliers`
/// (weights and scales as in refine_relative_pose) is G = -H^-1 sum_i w_i J_i dr_i/de; the result is
/// fraction^2 G G^T. Zero when the bends are empty or zero (pinhole cameras).
Mat5 lens_model_covariance(const Bearings& f1, const Bearings& f2, const std::vector<double>& noise_scale,
                           const std::vector<int>& inliers, const CameraRelativePose& pose, const Bearings& bend1,
                           const Bearings& bend2, double fraction, double huber_rad);

/// Truncated-quadratic score over all pairs: sum of min(r_i / noise_scale_i, threshold)^2 (rad^2).
/// Lower is better; compares solutions refined from different starts on equal terms.
double robust_score(const Bearings& f1, const Bearings& f2, const std::vector<double>& noise_scale,
                    const CameraRelativePose& pose, double threshold);

/// Median angle between f1 and R f2 over `inliers`: the parallax the translation direction is seen by.
double median_parallax_rad(const Bearings& f1, const Bearings& f2, const std::vector<int>& inliers,
                           const CameraRelativePose& pose);

/// Fraction of `inliers` that triangulate in front of both cameras. If most are behind, flips the sign
/// of pose.t_c1_c2 (the essential matrix cannot tell) and returns the fraction for the flipped pose.
double enforce_cheirality(const Bearings& f1, const Bearings& f2, const std::vector<int>& inliers,
                          CameraRelativePose& pose);

}  // namespace flexstereo::vision
