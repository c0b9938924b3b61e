#pragma once
// Accuracy of the vision stage against the truth, beside a textbook OpenCV pipeline on the same pairs:
// simulated flights (truth from flexstereo_sim) and real calibrated rigs (truth = the calibration).
// Shared by bench_vision (the report) and the accuracy tests.
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "flexstereo/vision/vision.hpp"
#include "real_pairs.hpp"

namespace flexstereo::vision::test {

/// One pair's outcome. NaN where it does not apply.
struct PairOutcome {
  VisionStatus status = VisionStatus::kInvalidInput;
  bool has_solution = false, contributing = false, rotation_only = false;
  double rot_err_deg = NAN;   // raw camera-frame rotation of the solution vs the truth (total angle)
  double dir_err_deg = NAN;   // translation direction vs the truth
  double nees = NAN;          // over Sigma_cam: 5 DOF, or 3 (rotation) when rotation-only
  int nees_dof = 0;
  double nees_rot = NAN;      // rotation block only (3 DOF)
  Vec3 rot_err_vec = Vec3::Constant(NAN);  // log(q_est^-1 q_true) [rad], camera 2 axes
  Quat q_est = Quat::Identity();           // the raw solution (x_c1 = R x_c2 + t)
  Vec3 t_dir_est = Vec3::Constant(NAN);    // ... its unit translation direction
  Mat3 Sigma_rot = Mat3::Identity();
  double roll_err_fused_deg = NAN, z_err_fused_mm = NAN;  // rig frame, the fused measurement (sim only)
  double nees_roll = NAN;     // rig-frame roll of Sigma_v vs the truth (1 DOF, sim only)
  double ms = NAN;
  double ref_rot_err_deg = NAN, ref_ms = NAN;  // the OpenCV reference on the same pair
  Vec3 ref_rot_err_vec = Vec3::Constant(NAN);  // ... its log(q_ref^-1 q_true)
  std::string message;
};

struct Summary {
  std::string name;
  int pairs = 0;
  double solution_fraction = 0, contributing_fraction = 0, rotation_only_fraction = 0;
  double rot_med = NAN, rot_p90 = NAN;          // over pairs with a solution
  double rot_med_contrib = NAN, rot_p90_contrib = NAN;
  double nees_med = NAN, nees_rot_med = NAN;    // contributing pairs
  double nees_med_over_dof = NAN;               // median of NEES / dof
  double ref_rot_med = NAN, ref_rot_p90 = NAN, ref_solution_fraction = 0;
  double roll_rmse_fused_deg = NAN, z_rmse_fused_mm = NAN;
  double nees_roll_med = NAN;  // chi^2_1 median 0.45
  // Against the sequence's own mean rotation error (a constant calibration offset removed): tells a
  // bias of the reference from scatter of the estimates.
  Vec3 rot_bias_deg = Vec3::Constant(NAN);
  Vec3 ref_rot_bias_deg = Vec3::Constant(NAN);  // the OpenCV reference's mean error (estimate - truth)
  double rot_scatter_med_deg = NAN, nees_rot_debiased_med = NAN;
  double ms_med = NAN, ref_ms_med = NAN;
};
Summary summarize(const std::string& name, const std::vector<PairOutcome>& v);
std::string format_table(const std::vector<Summary>& rows);

/// Bare OpenCV: SIFT, ratio 0.8, points undistorted, findEssentialMat RANSAC at 1 px, recoverPose.
/// Returns false when it finds no pose. q_c1_c2 in our convention (x_c1 = R x_c2 + t).
bool opencv_reference(const cv::Mat& left, const cv::Mat& right, const PinholeCamera& cam1,
                      const PinholeCamera& cam2, Quat& q_c1_c2, double& ms);

/// Scores a result against a camera-frame truth.
void score(const VisionResult& r, const Pose& T_c1_c2_true, PairOutcome& o);

struct SimEvalOptions {
  uint64_t seed = 1;
  int pairs = 100;
  int first_pair = 0;        // skip this many pairs at the start
  int stride = 1;            // every stride-th pair
  uint64_t prior_seed = 7;   // the calibration flight the prior comes from (IMU + truth only, 120 s)
  bool reference = true;     // also run the OpenCV reference
  int reference_stride = 1;  // ... on every n-th pair only (SIFT is slow)
};
/// The prior `flexstereo calib` identifies from a 120 s calibration flight of `seed`.
BaselinePrior sim_prior(uint64_t seed);
std::vector<PairOutcome> eval_sim(const VisionOptions& options, const BaselinePrior& prior, const SimEvalOptions& e);

struct RealEvalOptions {
  double prior_sigma_rot_rad = 0.5 * M_PI / 180.0;  // the prior handed to the stage: calibration ⊕ N(0, sigma)
  double prior_sigma_pos_rel = 0.01;                // of the baseline length, per axis
  uint64_t prior_seed = 3;
  bool reference = true;
  int reference_stride = 1;
};
/// Rig = the two cameras with identity camera-IMU extrinsics; the prior mean of each pair is the
/// calibration perturbed by a draw from the prior's own sigma (the stage is not handed the answer).
std::vector<PairOutcome> eval_real(const VisionOptions& options, const RealSequence& seq, const RealEvalOptions& e);

}  // namespace flexstereo::vision::test
