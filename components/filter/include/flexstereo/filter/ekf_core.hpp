#pragma once
// The relative EKF's math (paper: "State Vector" ... "State Prediction"; conventions in docs/conventions.md), free of
// time handling. State x = [q_i1_i2, omega_i1, omega_i2, p_i1_i2, v, a_i1, a_i2] (22), error state
// [delta_theta, d_omega1, d_omega2, d_p, d_v, d_a1, d_a2] (21) with q = q_hat ⊗ Exp(delta_theta).
// p, v are in frame i1; a1, a2 are the specific forces each IMU measures in its own frame.
#include <Eigen/Core>

#include "flexstereo/common/geometry.hpp"

namespace flexstereo::filter {

constexpr int kStateDim = 28;
constexpr int kErrorDim = 27;
constexpr int kNoiseDim = 18;
// Error-state offsets.
constexpr int kTheta = 0, kOmega1 = 3, kOmega2 = 6, kPos = 9, kVel = 12, kAcc1 = 15, kAcc2 = 18;
constexpr int kBiasGyro = 21, kBiasAccel = 24;
constexpr int kNoBias = -1;  // update_imu: a reading without a bias state (IMU 1)

using ErrVec = Eigen::Matrix<double, kErrorDim, 1>;
using ErrMat = Eigen::Matrix<double, kErrorDim, kErrorDim>;
using StateVec = Eigen::Matrix<double, kStateDim, 1>;
using NoiseGain = Eigen::Matrix<double, kErrorDim, kNoiseDim>;
using NoiseVec = Eigen::Matrix<double, kNoiseDim, 1>;

struct EkfState {
  Quat q_i1_i2 = Quat::Identity();
  Vec3 omega_i1 = Vec3::Zero(), omega_i2 = Vec3::Zero();
  Vec3 p_i1_i2 = Vec3::Zero(), v_i1 = Vec3::Zero();
  Vec3 a_i1 = Vec3::Zero(), a_i2 = Vec3::Zero();
  Vec3 b_gyro = Vec3::Zero();   // IMU 2 gyro reading minus its true rate, relative to IMU 1 [rad/s], frame i2
  Vec3 b_accel = Vec3::Zero();  // IMU 2 accelerometer bias relative to IMU 1 [m/s^2], frame i2

  /// [qw qx qy qz, omega1, omega2, p, v, a1, a2, b_gyro, b_accel]
  StateVec vector() const;
  /// x ⊞ dx: q ⊗ Exp(dtheta), the rest additive; quaternion renormalised.
  EkfState boxplus(const ErrVec& dx) const;
  /// Local error of this state relative to `ref` (inverse of boxplus).
  ErrVec boxminus(const EkfState& ref) const;
  bool all_finite() const;
};

using RestVec = Eigen::Matrix<double, 24, 1>;
/// Nonlinear continuous model (paper eqs. update:q/p/v; omega, a and the biases random walks driven by
/// n). Returns dq/dt (as a quaternion 4-vector in Eigen coeff order x,y,z,w) and the other derivatives
/// packed as [d_omega1, d_omega2, d_p, d_v, d_a1, d_a2, d_b_gyro, d_b_accel] (24).
void continuous_dynamics(const EkfState& x, const NoiseVec& n, Eigen::Vector4d& q_dot_coeffs, RestVec& rest_dot);

/// F_c and G_c of the error-state dynamics at x (dense; for tests and documentation).
ErrMat error_state_jacobian(const EkfState& x);
NoiseGain noise_jacobian();

/// Continuous noise PSDs Q_c of [omega1, omega2, a1, a2, b_gyro, b_accel] (3 each): diagonal, or with
/// omega_common_mode the rates' block [[q I, q C], [q C^T, q I + Q_rel]] (process_noise_psd()).
struct ProcessNoise {
  double omega_psd = 0.0;       // (rad/s)^2/s; with omega_common_mode the shared (aircraft) part, frame i1
  double accel_psd = 0.0;       // (m/s^2)^2/s
  double gyro_bias_psd = 0.0;   // (rad/s)^2/s, relative gyro bias (0: bias states frozen)
  double accel_bias_psd = 0.0;  // (m/s^2)^2/s, relative accelerometer bias
  // omega2 = C^T omega1 + omega_rel: both tips turn with the fuselage, the wing's flex rate omega_rel
  // walks on its own with PSD omega_rel_psd (frame i2). Off: omega1 and omega2 independent walks.
  bool omega_common_mode = false;
  Mat3 omega_rel_psd = Mat3::Zero();  // (rad/s)^2/s, symmetric PSD
};

/// Q_c (kNoiseDim x kNoiseDim) at x: the noise's covariance density that propagate() integrates.
Eigen::Matrix<double, kNoiseDim, kNoiseDim> process_noise_psd(const EkfState& x, const ProcessNoise& noise);

/// One prediction step over dt with omega and a held (the random-walk model's mean):
///  - state: q exactly for constant rates, q <- Exp(-omega1 dt) ⊗ q ⊗ Exp(omega2 dt); p, v by their
///    second-order Taylor expansion;
///  - covariance: P = F_d P F_d^T + Q_d, F_d = I + F_c dt, and Q_d = ∫_0^dt Φ(s) G_c Q_c G_c^T Φ(s)^T ds
///    with Φ(s) G_c expanded to the order at which each noise first reaches a state (omega -> theta
///    ~ s, a -> v ~ s, a -> p ~ s^2/2), integrated exactly. The cross-covariance of theta with a new
///    rate (dt^2/2) is what makes the next IMU update move theta by the trapezoid's half step, so the
///    discretisation error is second order and does not depend on the IMU rate.
void propagate(EkfState& x, ErrMat& P, double dt, const ProcessNoise& noise);

/// IMU reading z = x[offset] + x[bias_offset] + n with isotropic variance r: offset is kOmega1,
/// kOmega2, kAcc1 or kAcc2, bias_offset kBiasGyro, kBiasAccel or kNoBias. Only those 3 (or 6) columns
/// of P enter. Returns false (nothing changed) if the innovation covariance is not positive definite.
/// hold_bias: the bias states are considered, not estimated (Schmidt): their estimate is left as it
/// is, their covariance and correlations are updated exactly for that gain (update_pose alike).
bool update_imu(EkfState& x, ErrMat& P, int offset, int bias_offset, const Vec3& z, double r, bool hold_bias = false);

/// Update with a direct pose measurement (H selects theta and p): residual r = [log(q_hat^-1 q_meas),
/// p_meas - p_hat] (pose_residual), noise R. Touches the 6 columns U = P H^T only: K = U S^-1,
/// P -= K U^T (equal to the Joseph form with this exact gain). Returns the NIS, negative (nothing
/// changed) if S is not positive definite. For the frequent, small prior corrections.
double update_pose(EkfState& x, ErrMat& P, const Eigen::Matrix<double, 6, 1>& r, const Eigen::Matrix<double, 6, 6>& R,
                   bool hold_bias = false);
/// H P H^T of update_pose's H: the theta/p blocks of P.
Eigen::Matrix<double, 6, 6> pose_block(const ErrMat& P);

/// Update with a small residual r = z - h(x) whose Jacobian is zero outside theta and p: H (m x 6) over
/// [delta_theta, delta_p], noise R. Touches the 6 columns U = P H^T only: K = U S^-1, P -= K U^T (the
/// Joseph form with this exact gain), then the covariance reset for the injected rotation; P stays
/// symmetric. Returns NIS; negative on numerical failure (then nothing changed). When gate > 0 and
/// NIS > gate, nothing changes and NIS is returned.
template <int M>
double update_theta_p(EkfState& x, ErrMat& P, const Eigen::Matrix<double, M, 1>& r,
                      const Eigen::Matrix<double, M, 6>& H, const Eigen::Matrix<double, M, M>& R, double gate);

/// Residual/Jacobian of a rotation + translation-direction measurement (5-D: log(q_hat^-1 q_meas),
/// 2-D tangent of p/|p|), H over [delta_theta, delta_p], R from the measurement covariance over
/// [delta_theta, delta_p].
void rotation_direction_residual(const EkfState& x, const Pose& T_meas, const Eigen::Matrix<double, 6, 6>& cov,
                                 Eigen::Matrix<double, 5, 1>& r, Eigen::Matrix<double, 5, 6>& H,
                                 Eigen::Matrix<double, 5, 5>& R);
/// Full 6-D pose residual (prior pseudo-measurement, H = I over [delta_theta, delta_p]):
/// [log(q_hat^-1 q_meas), p_meas - p_hat], R the symmetrised cov.
void pose_residual(const EkfState& x, const Pose& T_meas, const Eigen::Matrix<double, 6, 6>& cov,
                   Eigen::Matrix<double, 6, 1>& r, Eigen::Matrix<double, 6, 6>& R);

}  // namespace flexstereo::filter
