#include "flexstereo/filter/ekf_core.hpp"

#include <Eigen/Cholesky>
#include <cmath>

namespace flexstereo::filter {

StateVec EkfState::vector() const {
  StateVec s;
  s << q_i1_i2.w(), q_i1_i2.x(), q_i1_i2.y(), q_i1_i2.z(), omega_i1, omega_i2, p_i1_i2, v_i1, a_i1, a_i2;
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
  return o;
}

ErrVec EkfState::boxminus(const EkfState& ref) const {
  ErrVec d;
  d << log_so3(ref.q_i1_i2.conjugate() * q_i1_i2), omega_i1 - ref.omega_i1, omega_i2 - ref.omega_i2,
      p_i1_i2 - ref.p_i1_i2, v_i1 - ref.v_i1, a_i1 - ref.a_i1, a_i2 - ref.a_i2;
  return d;
}

bool EkfState::all_finite() const {
  return q_i1_i2.coeffs().allFinite() && omega_i1.allFinite() && omega_i2.allFinite() && p_i1_i2.allFinite() &&
         v_i1.allFinite() && a_i1.allFinite() && a_i2.allFinite();
}

void continuous_dynamics(const EkfState& x, const NoiseVec& n, Eigen::Vector4d& q_dot,
                         Eigen::Matrix<double, 18, 1>& rest) {
  const Quat w1(0.0, x.omega_i1.x(), x.omega_i1.y(), x.omega_i1.z());
  const Quat w2(0.0, x.omega_i2.x(), x.omega_i2.y(), x.omega_i2.z());
  q_dot = 0.5 * ((x.q_i1_i2 * w2).coeffs() - (w1 * x.q_i1_i2).coeffs());
  const Mat3 C = x.q_i1_i2.toRotationMatrix();
  rest << n.segment<3>(0), n.segment<3>(3), x.v_i1 - x.omega_i1.cross(x.p_i1_i2),
      C * x.a_i2 - x.a_i1 - x.omega_i1.cross(x.v_i1), n.segment<3>(6), n.segment<3>(9);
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
  return G;
}

namespace {

using Rows = Eigen::Matrix<double, 3, kErrorDim>;
using Cols = Eigen::Matrix<double, kErrorDim, 3>;

// Q_d += dt * sum over the noise block's non-zero F_d column entries B_r, B_c: B_r (s I) B_c^T.
template <int N>
void add_noise(ErrMat& P, const int (&rows)[N], const Mat3 (&B)[N], double s_dt) {
  for (int i = 0; i < N; ++i) {
    for (int j = i; j < N; ++j) {
      const Mat3 Q = s_dt * B[i] * B[j].transpose();
      P.block<3, 3>(rows[i], rows[j]) += Q;
      if (i != j) P.block<3, 3>(rows[j], rows[i]) += Q.transpose();
    }
  }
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
  // Q_d = dt F_d G_c Q_c G_c^T F_d^T; F_d G_c selects F_d's columns omega1, omega2, a1, a2.
  {
    const int r1[4] = {kTheta, kOmega1, kPos, kVel};
    const Mat3 b1[4] = {dt * A01, I, dt * A31, dt * A41};
    add_noise(P, r1, b1, noise.omega_psd * dt);
    const int r2[2] = {kTheta, kOmega2};
    const Mat3 b2[2] = {dt * I, I};
    add_noise(P, r2, b2, noise.omega_psd * dt);
    const int r5[2] = {kVel, kAcc1};
    const Mat3 b5[2] = {-dt * I, I};
    add_noise(P, r5, b5, noise.accel_psd * dt);
    const int r6[2] = {kVel, kAcc2};
    const Mat3 b6[2] = {dt * C, I};
    add_noise(P, r6, b6, noise.accel_psd * dt);
  }
  P = 0.5 * (P + P.transpose()).eval();

  // Zeroth-order state prediction (paper: "State Prediction"), quaternion renormalised.
  const Quat w1(0.0, x.omega_i1.x(), x.omega_i1.y(), x.omega_i1.z());
  const Quat w2(0.0, x.omega_i2.x(), x.omega_i2.y(), x.omega_i2.z());
  Quat q = x.q_i1_i2;
  q.coeffs() += 0.5 * dt * ((x.q_i1_i2 * w2).coeffs() - (w1 * x.q_i1_i2).coeffs());
  const Vec3 p_dot = x.v_i1 - x.omega_i1.cross(x.p_i1_i2);
  const Vec3 v_dot = C * x.a_i2 - x.a_i1 - x.omega_i1.cross(x.v_i1);
  x.q_i1_i2 = q.normalized();
  x.p_i1_i2 += p_dot * dt;
  x.v_i1 += v_dot * dt;
}

bool update_selected(EkfState& x, ErrMat& P, int offset, const Vec3& z, double r) {
  const Cols U = P.block<kErrorDim, 3>(0, offset);  // P H^T
  Mat3 S = P.block<3, 3>(offset, offset);
  S.diagonal().array() += r;
  Eigen::LLT<Mat3> llt(S);
  if (llt.info() != Eigen::Success) return false;
  const Mat3 S_inv = llt.solve(Mat3::Identity());
  const Cols K = U * S_inv;
  Vec3 x_sel;
  switch (offset) {
    case kOmega1: x_sel = x.omega_i1; break;
    case kOmega2: x_sel = x.omega_i2; break;
    case kAcc1: x_sel = x.a_i1; break;
    default: x_sel = x.a_i2; break;
  }
  const ErrVec dx = K * (z - x_sel);
  // With the exact gain K = U S^-1 the Joseph form (I-KH)P(I-KH)^T + KRK^T equals P - U S^-1 U^T;
  // written as K U^T and symmetrised it stays symmetric PSD up to round-off.
  P.noalias() -= K * U.transpose();  // symmetrised once per step in propagate()
  // The selected states change most; the small rotation increment needs no covariance reset.
  x = x.boxplus(dx);
  return true;
}

template <int M>
double update_joseph(EkfState& x, ErrMat& P, const Eigen::Matrix<double, M, 1>& r,
                     const Eigen::Matrix<double, M, kErrorDim>& H, const Eigen::Matrix<double, M, M>& R,
                     double gate) {
  using MatM = Eigen::Matrix<double, M, M>;
  const Eigen::Matrix<double, kErrorDim, M> PHt = P * H.transpose();
  const MatM S = H * PHt + R;
  Eigen::LLT<MatM> llt(S);
  if (llt.info() != Eigen::Success) return -1.0;
  const double nis = r.dot(llt.solve(r));
  if (!std::isfinite(nis)) return -1.0;
  if (gate > 0.0 && nis > gate) return nis;
  const Eigen::Matrix<double, kErrorDim, M> K = llt.solve(PHt.transpose()).transpose();
  const ErrVec dx = K * r;
  const ErrMat A = ErrMat::Identity() - K * H;
  ErrMat P_new = A * P * A.transpose() + K * R * K.transpose();
  // Covariance reset for q = q_new ⊗ Exp(dtheta'): dtheta' ≈ (I - [dtheta/2]x) dtheta.
  ErrMat G = ErrMat::Identity();
  G.template block<3, 3>(kTheta, kTheta) -= 0.5 * skew(dx.template segment<3>(kTheta));
  P_new = G * P_new * G.transpose();
  P = 0.5 * (P_new + P_new.transpose());
  x = x.boxplus(dx);
  return nis;
}

template <int M>
double innovation_nis(const ErrMat& P, const Eigen::Matrix<double, M, 1>& r,
                      const Eigen::Matrix<double, M, kErrorDim>& H, const Eigen::Matrix<double, M, M>& R) {
  using MatM = Eigen::Matrix<double, M, M>;
  const MatM S = H * P * H.transpose() + R;
  Eigen::LLT<MatM> llt(S);
  if (llt.info() != Eigen::Success) return -1.0;
  return r.dot(llt.solve(r));
}
template double innovation_nis<6>(const ErrMat&, const Eigen::Matrix<double, 6, 1>&,
                                  const Eigen::Matrix<double, 6, kErrorDim>&, const Eigen::Matrix<double, 6, 6>&);

template double update_joseph<3>(EkfState&, ErrMat&, const Eigen::Matrix<double, 3, 1>&,
                                 const Eigen::Matrix<double, 3, kErrorDim>&, const Eigen::Matrix<double, 3, 3>&,
                                 double);
template double update_joseph<5>(EkfState&, ErrMat&, const Eigen::Matrix<double, 5, 1>&,
                                 const Eigen::Matrix<double, 5, kErrorDim>&, const Eigen::Matrix<double, 5, 5>&,
                                 double);
template double update_joseph<6>(EkfState&, ErrMat&, const Eigen::Matrix<double, 6, 1>&,
                                 const Eigen::Matrix<double, 6, kErrorDim>&, const Eigen::Matrix<double, 6, 6>&,
                                 double);

void rotation_direction_residual(const EkfState& x, const Pose& T_meas, const Eigen::Matrix<double, 6, 6>& cov,
                                 Eigen::Matrix<double, 5, 1>& r, Eigen::Matrix<double, 5, kErrorDim>& H,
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
  H.block<3, 3>(0, kTheta).setIdentity();
  H.block<2, 3>(3, kPos) = B.transpose() * (Mat3::Identity() - u_hat * u_hat.transpose()) / scale_hat;
  // The measured pose's position error maps onto the tangent as B^T dp / |p_meas|.
  Eigen::Matrix<double, 5, 6> J = Eigen::Matrix<double, 5, 6>::Zero();
  J.block<3, 3>(0, 0).setIdentity();
  J.block<2, 3>(3, 3) = B.transpose() / scale_meas;
  R = J * cov * J.transpose();
  R = 0.5 * (R + R.transpose()).eval();
}

void pose_residual(const EkfState& x, const Pose& T_meas, const Eigen::Matrix<double, 6, 6>& cov,
                   Eigen::Matrix<double, 6, 1>& r, Eigen::Matrix<double, 6, kErrorDim>& H,
                   Eigen::Matrix<double, 6, 6>& R) {
  r.head<3>() = log_so3(x.q_i1_i2.conjugate() * T_meas.q);
  r.tail<3>() = T_meas.p - x.p_i1_i2;
  H.setZero();
  H.block<3, 3>(0, kTheta).setIdentity();
  H.block<3, 3>(3, kPos).setIdentity();
  R = 0.5 * (cov + cov.transpose());
}

}  // namespace flexstereo::filter
