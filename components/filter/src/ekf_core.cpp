#include "flexstereo/filter/ekf_core.hpp"

#include <Eigen/Cholesky>
#include <cmath>

namespace flexstereo::filter {

StateVec EkfState::vector() const {
  StateVec s;
  s << q_i1_i2.w(), q_i1_i2.x(), q_i1_i2.y(), q_i1_i2.z(), omega_i1, omega_i2, p_i1_i2, v_i1, a_i1, a_i2, b_gyro,
      b_accel;
  return s;
}

EkfState EkfState::boxplus(const ErrVec& dx) const {
  EkfState o;
  o.q_i1_i2 = (q_i1_i2 * exp_so3(dx.segment<3>(kTheta))).normalized();
  o.omega_i1 = omega_i1 + dx.segment<3>(kOmega1);
  o.omega_i2 = omega_i2 + dx.segment<3>(kOmega2);
  o.p_i1_i2 = p_i1_i2 + dx.segment<3>(kPos);
  o.v_i1 = v_i1 + dx.segment<3>(kVel);
  o.a_i1 = a_i1 + dx.segment<3>(kAcc1);
  o.a_i2 = a_i2 + dx.segment<3>(kAcc2);
  o.b_gyro = b_gyro + dx.segment<3>(kBiasGyro);
  o.b_accel = b_accel + dx.segment<3>(kBiasAccel);
  return o;
}

ErrVec EkfState::boxminus(const EkfState& ref) const {
  ErrVec d;
  d << log_so3(ref.q_i1_i2.conjugate() * q_i1_i2), omega_i1 - ref.omega_i1, omega_i2 - ref.omega_i2,
      p_i1_i2 - ref.p_i1_i2, v_i1 - ref.v_i1, a_i1 - ref.a_i1, a_i2 - ref.a_i2, b_gyro - ref.b_gyro,
      b_accel - ref.b_accel;
  return d;
}

bool EkfState::all_finite() const {
  return q_i1_i2.coeffs().allFinite() && omega_i1.allFinite() && omega_i2.allFinite() && p_i1_i2.allFinite() &&
         v_i1.allFinite() && a_i1.allFinite() && a_i2.allFinite() && b_gyro.allFinite() && b_accel.allFinite();
}

void continuous_dynamics(const EkfState& x, const NoiseVec& n, Eigen::Vector4d& q_dot, RestVec& rest) {
  const Quat w1(0.0, x.omega_i1.x(), x.omega_i1.y(), x.omega_i1.z());
  const Quat w2(0.0, x.omega_i2.x(), x.omega_i2.y(), x.omega_i2.z());
  q_dot = 0.5 * ((x.q_i1_i2 * w2).coeffs() - (w1 * x.q_i1_i2).coeffs());
  const Mat3 C = x.q_i1_i2.toRotationMatrix();
  rest << n.segment<3>(0), n.segment<3>(3), x.v_i1 - x.omega_i1.cross(x.p_i1_i2),
      C * x.a_i2 - x.a_i1 - x.omega_i1.cross(x.v_i1), n.segment<3>(6), n.segment<3>(9), n.segment<3>(12),
      n.segment<3>(15);
}

ErrMat error_state_jacobian(const EkfState& x) {
  const Mat3 C = x.q_i1_i2.toRotationMatrix();
  const Mat3 I = Mat3::Identity();
  ErrMat F = ErrMat::Zero();
  F.block<3, 3>(kTheta, kTheta) = -skew(x.omega_i2);
  F.block<3, 3>(kTheta, kOmega1) = -C.transpose();
  F.block<3, 3>(kTheta, kOmega2) = I;
  F.block<3, 3>(kPos, kOmega1) = skew(x.p_i1_i2);
  F.block<3, 3>(kPos, kPos) = -skew(x.omega_i1);
  F.block<3, 3>(kPos, kVel) = I;
  F.block<3, 3>(kVel, kTheta) = -C * skew(x.a_i2);
  F.block<3, 3>(kVel, kOmega1) = skew(x.v_i1);
  F.block<3, 3>(kVel, kVel) = -skew(x.omega_i1);
  F.block<3, 3>(kVel, kAcc1) = -I;
  F.block<3, 3>(kVel, kAcc2) = C;
  return F;
}

NoiseGain noise_jacobian() {
  NoiseGain G = NoiseGain::Zero();
  G.block<3, 3>(kOmega1, 0).setIdentity();
  G.block<3, 3>(kOmega2, 3).setIdentity();
  G.block<3, 3>(kAcc1, 6).setIdentity();
  G.block<3, 3>(kAcc2, 9).setIdentity();
  G.block<3, 3>(kBiasGyro, 12).setIdentity();
  G.block<3, 3>(kBiasAccel, 15).setIdentity();
  return G;
}

Eigen::Matrix<double, kNoiseDim, kNoiseDim> process_noise_psd(const EkfState& x, const ProcessNoise& noise) {
  Eigen::Matrix<double, kNoiseDim, kNoiseDim> Q = Eigen::Matrix<double, kNoiseDim, kNoiseDim>::Zero();
  const Mat3 I = Mat3::Identity();
  Q.block<3, 3>(0, 0) = Q.block<3, 3>(3, 3) = noise.omega_psd * I;
  if (noise.omega_common_mode) {
    const Mat3 C = x.q_i1_i2.toRotationMatrix();
    Q.block<3, 3>(0, 3) = noise.omega_psd * C;
    Q.block<3, 3>(3, 0) = noise.omega_psd * C.transpose();
    Q.block<3, 3>(3, 3) += noise.omega_rel_psd;
  }
  Q.block<3, 3>(6, 6) = Q.block<3, 3>(9, 9) = noise.accel_psd * I;
  Q.block<3, 3>(12, 12) = noise.gyro_bias_psd * I;
  Q.block<3, 3>(15, 15) = noise.accel_bias_psd * I;
  return Q;
}

namespace {

using Rows = Eigen::Matrix<double, 3, kErrorDim>;
using Cols = Eigen::Matrix<double, kErrorDim, 3>;

// One noise source of PSD matrix Q (in the source's frame) reaching error-state block rows[i] as
// B[i] s^pow[i] after time s:
// Q_d += ∫_0^dt Σ_ij B_i s^pi Q B_j^T s^pj ds = Σ_ij B_i Q B_j^T dt^(pi+pj+1) / (pi+pj+1).
template <int N>
void add_noise(ErrMat& P, const int (&rows)[N], const Mat3 (&B)[N], const int (&pow)[N], const Mat3& Q, double dt) {
  for (int i = 0; i < N; ++i) {
    const Mat3 BQ = B[i] * Q;
    for (int j = i; j < N; ++j) {
      const int e = pow[i] + pow[j] + 1;
      const Mat3 Qij = (std::pow(dt, e) / e) * BQ * B[j].transpose();
      P.block<3, 3>(rows[i], rows[j]) += Qij;
      if (i != j) P.block<3, 3>(rows[j], rows[i]) += Qij.transpose();
    }
  }
}
// The same for an isotropic source, PSD psd I.
template <int N>
void add_noise(ErrMat& P, const int (&rows)[N], const Mat3 (&B)[N], const int (&pow)[N], double psd, double dt) {
  if (psd != 0.0) add_noise(P, rows, B, pow, Mat3(psd * Mat3::Identity()), dt);
}

}  // namespace

void propagate(EkfState& x, ErrMat& P, double dt, const ProcessNoise& noise) {
  const Mat3 C = x.q_i1_i2.toRotationMatrix();
  const Mat3 I = Mat3::Identity();
  // Non-trivial F_c blocks (the identity / -identity ones are folded in below).
  const Mat3 A00 = -skew(x.omega_i2), A01 = -C.transpose();
  const Mat3 A31 = skew(x.p_i1_i2), A33 = -skew(x.omega_i1);
  const Mat3 A40 = -C * skew(x.a_i2), A41 = skew(x.v_i1), A44 = A33;

  // FP = F_d P: only block rows theta, p, v change (the others are read in place).
  {
    const auto P1 = P.block<3, kErrorDim>(kOmega1, 0);
    const auto P2 = P.block<3, kErrorDim>(kOmega2, 0);
    const auto P5 = P.block<3, kErrorDim>(kAcc1, 0);
    const auto P6 = P.block<3, kErrorDim>(kAcc2, 0);
    const Rows P0 = P.block<3, kErrorDim>(kTheta, 0), P3 = P.block<3, kErrorDim>(kPos, 0);
    const Rows P4 = P.block<3, kErrorDim>(kVel, 0);
    P.block<3, kErrorDim>(kTheta, 0).noalias() += dt * (A00 * P0 + A01 * P1 + P2);
    P.block<3, kErrorDim>(kPos, 0).noalias() += dt * (A31 * P1 + A33 * P3 + P4);
    P.block<3, kErrorDim>(kVel, 0).noalias() += dt * (A40 * P0 + A41 * P1 + A44 * P4 - P5 + C * P6);
  }
  // (F_d P) F_d^T: the same on block columns.
  {
    const auto P1 = P.block<kErrorDim, 3>(0, kOmega1);
    const auto P2 = P.block<kErrorDim, 3>(0, kOmega2);
    const auto P5 = P.block<kErrorDim, 3>(0, kAcc1);
    const auto P6 = P.block<kErrorDim, 3>(0, kAcc2);
    const Cols P0 = P.block<kErrorDim, 3>(0, kTheta), P3 = P.block<kErrorDim, 3>(0, kPos);
    const Cols P4 = P.block<kErrorDim, 3>(0, kVel);
    P.block<kErrorDim, 3>(0, kTheta).noalias() += dt * (P0 * A00.transpose() + P1 * A01.transpose() + P2);
    P.block<kErrorDim, 3>(0, kPos).noalias() += dt * (P1 * A31.transpose() + P3 * A33.transpose() + P4);
    P.block<kErrorDim, 3>(0, kVel).noalias() +=
        dt * (P0 * A40.transpose() + P1 * A41.transpose() + P4 * A44.transpose() - P5 + P6 * C.transpose());
  }
  // Q_d (see the header): each noise block with the F_c path by which it reaches theta, p and v.
  {
    const int r2[3] = {kOmega2, kTheta, kVel}, e2[3] = {0, 1, 2};
    const Mat3 b2[3] = {I, I, 0.5 * A40};
    if (noise.omega_common_mode) {
      // n1 = n_c, n2 = C^T n_c + n_rel. The common part reaches theta through -C^T n_c + C^T n_c = 0
      // (at every order: theta is driven by omega2 - C^T omega1 only), and v through theta not at all.
      const int rc[4] = {kOmega1, kOmega2, kPos, kVel}, ec[4] = {0, 0, 1, 1};
      const Mat3 bc[4] = {I, C.transpose(), A31, A41};
      add_noise(P, rc, bc, ec, noise.omega_psd, dt);
      add_noise(P, r2, b2, e2, noise.omega_rel_psd, dt);  // n_rel enters as n2 does
    } else {
      // omega1 reaches v directly ([v]x, ~s) and through theta (-C[a2]x (-C^T), ~s^2/2): with |a2| ~ g
      // the second path is the larger one at IMU rates.
      const int r1[5] = {kOmega1, kTheta, kPos, kVel, kVel}, e1[5] = {0, 1, 1, 1, 2};
      const Mat3 b1[5] = {I, A01, A31, A41, 0.5 * A40 * A01};
      add_noise(P, r1, b1, e1, noise.omega_psd, dt);
      add_noise(P, r2, b2, e2, noise.omega_psd, dt);
    }
    const int r5[3] = {kAcc1, kVel, kPos}, e5[3] = {0, 1, 2};
    const Mat3 b5[3] = {I, -I, -0.5 * I};
    add_noise(P, r5, b5, e5, noise.accel_psd, dt);
    const int r6[3] = {kAcc2, kVel, kPos}, e6[3] = {0, 1, 2};
    const Mat3 b6[3] = {I, C, 0.5 * C};
    add_noise(P, r6, b6, e6, noise.accel_psd, dt);
    const int rb[1] = {kBiasGyro}, ra[1] = {kBiasAccel}, e0[1] = {0};
    const Mat3 bi[1] = {I};
    add_noise(P, rb, bi, e0, noise.gyro_bias_psd, dt);
    add_noise(P, ra, bi, e0, noise.accel_bias_psd, dt);
  }
  P = 0.5 * (P + P.transpose()).eval();

  // State prediction with omega and a held over the step: q exact, p and v to second order.
  const Vec3 w1 = x.omega_i1, w2 = x.omega_i2;
  const Vec3 p_dot = x.v_i1 - w1.cross(x.p_i1_i2);
  const Vec3 v_dot = C * x.a_i2 - x.a_i1 - w1.cross(x.v_i1);
  const Vec3 p_ddot = v_dot - w1.cross(p_dot);
  const Vec3 v_ddot = C * w2.cross(x.a_i2) - w1.cross(C * x.a_i2) - w1.cross(v_dot);
  x.q_i1_i2 = (exp_so3(-w1 * dt) * x.q_i1_i2 * exp_so3(w2 * dt)).normalized();
  x.p_i1_i2 += p_dot * dt + 0.5 * p_ddot * dt * dt;
  x.v_i1 += v_dot * dt + 0.5 * v_ddot * dt * dt;
}

namespace {
// P after an update with gain K (U = P H^T, S = H P H^T + R). With the optimal K that is P - K U^T.
// Holding the biases (Schmidt, "consider" states) zeroes their rows of K: their estimate stays and
// P = P - K U^T - U K^T + K S K^T keeps their covariance and correlations exact for that gain.
template <int M>
void correct_covariance(ErrMat& P, Eigen::Matrix<double, kErrorDim, M>& K, const Eigen::Matrix<double, kErrorDim, M>& U,
                        const Eigen::Matrix<double, M, M>& S, bool hold_bias) {
  if (!hold_bias) {
    P.noalias() -= K * U.transpose();
    return;
  }
  K.template middleRows<6>(kBiasGyro).setZero();
  const Eigen::Matrix<double, kErrorDim, M> KS = K * S;
  P.noalias() -= K * U.transpose() + U * K.transpose() - KS * K.transpose();
}
}  // namespace

bool update_imu(EkfState& x, ErrMat& P, int offset, int bias_offset, const Vec3& z, double r, bool hold_bias) {
  // H = [I at offset, I at bias_offset]: P H^T and H P H^T from those column blocks only.
  Cols U = P.block<kErrorDim, 3>(0, offset);
  if (bias_offset != kNoBias) U += P.block<kErrorDim, 3>(0, bias_offset);
  Mat3 S = U.block<3, 3>(offset, 0);
  if (bias_offset != kNoBias) S += U.block<3, 3>(bias_offset, 0);
  S.diagonal().array() += r;
  Eigen::LLT<Mat3> llt(S);
  if (llt.info() != Eigen::Success) return false;
  Cols K = U * llt.solve(Mat3::Identity());
  Vec3 z_hat;
  switch (offset) {
    case kOmega1: z_hat = x.omega_i1; break;
    case kOmega2: z_hat = x.omega_i2; break;
    case kAcc1: z_hat = x.a_i1; break;
    default: z_hat = x.a_i2; break;
  }
  if (bias_offset == kBiasGyro) z_hat += x.b_gyro;
  if (bias_offset == kBiasAccel) z_hat += x.b_accel;
  // With the exact gain K = U S^-1 the Joseph form (I-KH)P(I-KH)^T + KRK^T equals P - U S^-1 U^T;
  // written as K U^T and symmetrised it stays symmetric PSD up to round-off.
  correct_covariance<3>(P, K, U, S, hold_bias);  // symmetrised once per step in propagate()
  const ErrVec dx = K * (z - z_hat);
  // The selected states change most; the small rotation increment needs no covariance reset.
  x = x.boxplus(dx);
  return true;
}

Eigen::Matrix<double, 6, 6> pose_block(const ErrMat& P) {
  Eigen::Matrix<double, 6, 6> B;
  B << P.block<3, 3>(kTheta, kTheta), P.block<3, 3>(kTheta, kPos), P.block<3, 3>(kPos, kTheta), P.block<3, 3>(kPos, kPos);
  return B;
}

double update_pose(EkfState& x, ErrMat& P, const Eigen::Matrix<double, 6, 1>& r, const Eigen::Matrix<double, 6, 6>& R,
                   bool hold_bias) {
  using Mat6x = Eigen::Matrix<double, 6, 6>;
  Eigen::Matrix<double, kErrorDim, 6> U;
  U << P.block<kErrorDim, 3>(0, kTheta), P.block<kErrorDim, 3>(0, kPos);
  const Mat6x S = pose_block(P) + R;
  Eigen::LLT<Mat6x> llt(S);
  if (llt.info() != Eigen::Success) return -1.0;
  const double nis = r.dot(llt.solve(r));
  if (!std::isfinite(nis)) return -1.0;
  Eigen::Matrix<double, kErrorDim, 6> K = llt.solve(U.transpose()).transpose();
  correct_covariance<6>(P, K, U, S, hold_bias);
  P = 0.5 * (P + P.transpose()).eval();
  x = x.boxplus(K * r);  // a small correction: no covariance reset needed (as for the IMU update)
  return nis;
}

template <int M>
double update_theta_p(EkfState& x, ErrMat& P, const Eigen::Matrix<double, M, 1>& r,
                      const Eigen::Matrix<double, M, 6>& H, const Eigen::Matrix<double, M, M>& R, double gate) {
  using MatM = Eigen::Matrix<double, M, M>;
  // H is zero outside the theta and p columns: U = P H^T from those 6 columns of P only.
  Eigen::Matrix<double, kErrorDim, 6> P_tp;
  P_tp << P.block<kErrorDim, 3>(0, kTheta), P.block<kErrorDim, 3>(0, kPos);
  const Eigen::Matrix<double, kErrorDim, M> U = P_tp * H.transpose();
  Eigen::Matrix<double, 6, M> U_tp;
  U_tp << U.template middleRows<3>(kTheta), U.template middleRows<3>(kPos);
  const MatM S = H * U_tp + R;
  Eigen::LLT<MatM> llt(S);
  if (llt.info() != Eigen::Success) return -1.0;
  const double nis = r.dot(llt.solve(r));
  if (!std::isfinite(nis)) return -1.0;
  if (gate > 0.0 && nis > gate) return nis;
  const Eigen::Matrix<double, kErrorDim, M> K = llt.solve(U.transpose()).transpose();
  const ErrVec dx = K * r;
  P.noalias() -= K * U.transpose();  // the Joseph form with the exact gain K = U S^-1
  // Covariance reset for q = q_new ⊗ Exp(dtheta'): dtheta' ≈ (I - [dtheta/2]x) dtheta, i.e. G P G^T with G
  // the identity but in its theta block: the theta rows, then the theta columns.
  const Mat3 G = Mat3::Identity() - 0.5 * skew(dx.template segment<3>(kTheta));
  const Rows rows = G * P.block<3, kErrorDim>(kTheta, 0);
  P.block<3, kErrorDim>(kTheta, 0) = rows;
  const Cols cols = P.block<kErrorDim, 3>(0, kTheta) * G.transpose();
  P.block<kErrorDim, 3>(0, kTheta) = cols;
  P = 0.5 * (P + P.transpose()).eval();
  x = x.boxplus(dx);
  return nis;
}

template double update_theta_p<3>(EkfState&, ErrMat&, const Eigen::Matrix<double, 3, 1>&,
                                  const Eigen::Matrix<double, 3, 6>&, const Eigen::Matrix<double, 3, 3>&, double);
template double update_theta_p<5>(EkfState&, ErrMat&, const Eigen::Matrix<double, 5, 1>&,
                                  const Eigen::Matrix<double, 5, 6>&, const Eigen::Matrix<double, 5, 5>&, double);

void rotation_direction_residual(const EkfState& x, const Pose& T_meas, const Eigen::Matrix<double, 6, 6>& cov,
                                 Eigen::Matrix<double, 5, 1>& r, Eigen::Matrix<double, 5, 6>& H,
                                 Eigen::Matrix<double, 5, 5>& R) {
  const double scale_meas = T_meas.p.norm();
  const Vec3 u_meas = T_meas.p / scale_meas;
  // Orthonormal tangent basis B (3x2) of the unit sphere at u_meas; residual B^T (u_meas - u_hat).
  const Vec3 helper = std::abs(u_meas.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 b1 = u_meas.cross(helper).normalized();
  const Vec3 b2 = u_meas.cross(b1);
  Eigen::Matrix<double, 3, 2> B;
  B << b1, b2;
  const double scale_hat = x.p_i1_i2.norm();
  const Vec3 u_hat = x.p_i1_i2 / scale_hat;
  r.head<3>() = log_so3(x.q_i1_i2.conjugate() * T_meas.q);
  r.tail<2>() = B.transpose() * (u_meas - u_hat);
  H.setZero();
  H.block<3, 3>(0, 0).setIdentity();
  H.block<2, 3>(3, 3) = B.transpose() * (Mat3::Identity() - u_hat * u_hat.transpose()) / scale_hat;
  // The measured pose's position error maps onto the tangent as B^T dp / |p_meas|.
  Eigen::Matrix<double, 5, 6> J = Eigen::Matrix<double, 5, 6>::Zero();
  J.block<3, 3>(0, 0).setIdentity();
  J.block<2, 3>(3, 3) = B.transpose() / scale_meas;
  R = J * cov * J.transpose();
  R = 0.5 * (R + R.transpose()).eval();
}

void pose_residual(const EkfState& x, const Pose& T_meas, const Eigen::Matrix<double, 6, 6>& cov,
                   Eigen::Matrix<double, 6, 1>& r, Eigen::Matrix<double, 6, 6>& R) {
  r.head<3>() = log_so3(x.q_i1_i2.conjugate() * T_meas.q);
  r.tail<3>() = T_meas.p - x.p_i1_i2;
  R = 0.5 * (cov + cov.transpose());
}

}  // namespace flexstereo::filter
