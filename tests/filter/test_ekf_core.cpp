// The EKF math: F_c/G_c against finite differences of the nonlinear continuous model, the sparse
// covariance propagation against the exact integral of the process noise, the IMU and vision updates
// against dense Joseph updates, the vision residual's Jacobian against finite differences, and noise-free
// propagation along an exact trajectory.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "flexstereo/filter/ekf_core.hpp"
#include "synthetic_wing.hpp"

namespace flexstereo::filter {
namespace {

EkfState sample_state() {
  EkfState x;
  x.q_i1_i2 = exp_so3(Vec3(0.3, -0.2, 0.15));
  x.omega_i1 = Vec3(0.2, -0.4, 0.1);
  x.omega_i2 = Vec3(-0.3, 0.25, 0.35);
  x.p_i1_i2 = Vec3(0.05, -3.0, 0.02);
  x.v_i1 = Vec3(0.3, -0.1, 0.4);
  x.a_i1 = Vec3(0.5, -0.2, 9.6);
  x.a_i2 = Vec3(-0.3, 0.4, 10.1);
  x.b_gyro = Vec3(0.004, -0.002, 0.003);
  x.b_accel = Vec3(-0.05, 0.08, 0.02);
  return x;
}

// Flow of the nonlinear model over h (RK4, constant noise input n).
EkfState flow(const EkfState& x0, const NoiseVec& n, double h) {
  auto add = [](const EkfState& x, const Eigen::Vector4d& qd, const RestVec& r, double s) {
    EkfState y = x;
    y.q_i1_i2.coeffs() += s * qd;
    y.omega_i1 += s * r.segment<3>(0);
    y.omega_i2 += s * r.segment<3>(3);
    y.p_i1_i2 += s * r.segment<3>(6);
    y.v_i1 += s * r.segment<3>(9);
    y.a_i1 += s * r.segment<3>(12);
    y.a_i2 += s * r.segment<3>(15);
    y.b_gyro += s * r.segment<3>(18);
    y.b_accel += s * r.segment<3>(21);
    return y;
  };
  Eigen::Vector4d q1, q2, q3, q4;
  RestVec r1, r2, r3, r4;
  continuous_dynamics(x0, n, q1, r1);
  continuous_dynamics(add(x0, q1, r1, h / 2), n, q2, r2);
  continuous_dynamics(add(x0, q2, r2, h / 2), n, q3, r3);
  continuous_dynamics(add(x0, q3, r3, h), n, q4, r4);
  EkfState y = add(x0, (q1 + 2 * q2 + 2 * q3 + q4) / 6.0, (r1 + 2 * r2 + 2 * r3 + r4) / 6.0, h);
  y.q_i1_i2.normalize();
  return y;
}

// d/dt of the error state at t = 0 for the true state x_hat ⊞ dx0 (central difference in time).
ErrVec error_rate(const EkfState& xh, const ErrVec& dx0, const NoiseVec& n, double h) {
  const EkfState x = xh.boxplus(dx0);
  const NoiseVec zero = NoiseVec::Zero();
  return (flow(x, n, h).boxminus(flow(xh, zero, h)) - flow(x, n, -h).boxminus(flow(xh, zero, -h))) / (2 * h);
}

TEST(EkfCore, FcMatchesFiniteDifferences) {
  const EkfState x = sample_state();
  const ErrMat F = error_state_jacobian(x);
  const double h = 1e-4, eps = 1e-4;
  ErrMat F_fd;
  for (int j = 0; j < kErrorDim; ++j) {
    ErrVec e = ErrVec::Zero();
    e(j) = eps;
    F_fd.col(j) = (error_rate(x, e, NoiseVec::Zero(), h) - error_rate(x, -e, NoiseVec::Zero(), h)) / (2 * eps);
  }
  EXPECT_LT((F - F_fd).cwiseAbs().maxCoeff(), 1e-6) << "F_c\n" << F << "\nFD\n" << F_fd;
}

TEST(EkfCore, GcMatchesFiniteDifferences) {
  const EkfState x = sample_state();
  const NoiseGain G = noise_jacobian();
  const double h = 1e-4, eps = 1e-3;
  NoiseGain G_fd;
  for (int k = 0; k < kNoiseDim; ++k) {
    NoiseVec n = NoiseVec::Zero();
    n(k) = eps;
    G_fd.col(k) = error_rate(x, ErrVec::Zero(), n, h) / eps;
  }
  EXPECT_LT((G - G_fd).cwiseAbs().maxCoeff(), 1e-6);
}

// exp(F s) by its Taylor series (|F s| << 1 here).
ErrMat expm(const ErrMat& A) {
  ErrMat out = ErrMat::Identity(), term = ErrMat::Identity();
  for (int k = 1; k < 12; ++k) {
    term = term * A / k;
    out += term;
  }
  return out;
}

// The common-mode model's noise: shared rate noise plus a flex-rate noise of its own per axis, with
// off-diagonal terms so that the frame of Q_rel matters.
ProcessNoise common_mode_noise() {
  ProcessNoise pn{0.7, 3.0, 1e-6, 1e-4};
  pn.omega_common_mode = true;
  pn.omega_rel_psd << 0.09, 0.004, -0.002, 0.004, 0.0016, 0.0003, -0.002, 0.0003, 0.0009;
  return pn;
}

TEST(EkfCore, ProcessNoiseMatchesExactIntegral) {
  // Q_d against ∫_0^dt exp(F s) G Q_c G^T exp(F s)^T ds (Simpson, 200 intervals), block by block, for
  // both rate models (Q_c dense for the common mode): the sparse form keeps, per noise, the path by which
  // it first reaches each state and integrates its powers of s exactly, so what is left is O(|F| dt)
  // relative.
  const EkfState x = sample_state();
  Eigen::Matrix<double, kErrorDim, kErrorDim> A = Eigen::Matrix<double, kErrorDim, kErrorDim>::Random();
  const ErrMat P0 = A * A.transpose() + ErrMat::Identity();
  const ErrMat F = error_state_jacobian(x);
  const NoiseGain G = noise_jacobian();
  for (const ProcessNoise& pn : {ProcessNoise{0.7, 3.0, 1e-6, 1e-4}, common_mode_noise()}) {
    const Eigen::Matrix<double, kNoiseDim, kNoiseDim> Qc = process_noise_psd(x, pn);
    const double min_eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, kNoiseDim, kNoiseDim>>(Qc).eigenvalues()(0);
    ASSERT_GE(min_eig, -1e-12) << "Q_c positive semidefinite";
    for (double dt : {0.005, 0.01, 0.02}) {
      const int n = 200;
      ErrMat Q_ref = ErrMat::Zero();
      for (int k = 0; k <= n; ++k) {
        const double s = dt * k / n, w = (k == 0 || k == n) ? 1.0 : (k % 2 ? 4.0 : 2.0);
        const NoiseGain PhiG = expm(F * s) * G;
        Q_ref += w * PhiG * Qc * PhiG.transpose();
      }
      Q_ref *= dt / (3.0 * n);
      const ErrMat Fd = ErrMat::Identity() + F * dt;
      ErrMat P = P0;
      EkfState y = x;
      propagate(y, P, dt, pn);
      const ErrMat Q = P - Fd * P0 * Fd.transpose();
      for (int i = 0; i < kErrorDim; i += 3) {
        for (int j = 0; j < kErrorDim; j += 3) {
          const double ref = Q_ref.block<3, 3>(i, j).cwiseAbs().maxCoeff();
          const double scale = std::sqrt(Q_ref.block<3, 3>(i, i).trace() * Q_ref.block<3, 3>(j, j).trace());
          if (scale == 0.0) continue;
          // Relative to the block's own size, or for the small cross terms to the geometric mean of the
          // diagonal blocks (what a Kalman gain sees) times |F| dt.
          EXPECT_LT((Q.block<3, 3>(i, j) - Q_ref.block<3, 3>(i, j)).cwiseAbs().maxCoeff(),
                    std::max(0.03 * ref, 1e-12 * P0.maxCoeff() + 0.05 * dt * scale))
              << (pn.omega_common_mode ? "common mode" : "independent") << " dt " << dt << " block (" << i << ", "
              << j << ")\n" << Q.block<3, 3>(i, j) << "\nref\n" << Q_ref.block<3, 3>(i, j);
        }
      }
    }
  }
}

TEST(EkfCore, CommonModeRateNoiseNeverReachesTheRelativeRotation) {
  const EkfState x = sample_state();
  const Mat3 C = x.q_i1_i2.toRotationMatrix();
  // Linear model: a common-mode rate error (d_omega1, d_omega2) = (e, C^T e) drives theta through
  // -C^T e + C^T e = 0, so exp(F s) G [I; C^T] has zero theta rows at every s.
  const ErrMat F = error_state_jacobian(x);
  Eigen::Matrix<double, kNoiseDim, 3> L = Eigen::Matrix<double, kNoiseDim, 3>::Zero();
  L.block<3, 3>(0, 0).setIdentity();
  L.block<3, 3>(3, 0) = C.transpose();
  for (double s : {0.005, 0.02, 0.1}) {
    const Eigen::Matrix<double, kErrorDim, 3> PhiGL = expm(F * s) * noise_jacobian() * L;
    const double theta_max = PhiGL.block<3, 3>(kTheta, 0).cwiseAbs().maxCoeff();
    EXPECT_LT(theta_max, 1e-14) << "s " << s;
  }
  // Nonlinear model (finite differences of the flow): the same perturbation moves q only at second order
  // (C turns under it), a flex-rate one by h e.
  const double h = 1e-3, eps = 1e-4;
  const Vec3 e = Vec3(0.3, -0.5, 0.8).normalized() * eps;
  ErrVec common = ErrVec::Zero(), flex = ErrVec::Zero();
  common.segment<3>(kOmega1) = e;
  common.segment<3>(kOmega2) = C.transpose() * e;
  flex.segment<3>(kOmega2) = e;
  const NoiseVec zero = NoiseVec::Zero();
  const Vec3 theta_common = flow(x.boxplus(common), zero, h).boxminus(flow(x, zero, h)).segment<3>(kTheta);
  const Vec3 theta_flex = flow(x.boxplus(flex), zero, h).boxminus(flow(x, zero, h)).segment<3>(kTheta);
  EXPECT_NEAR(theta_flex.norm(), h * eps, 0.01 * h * eps);
  EXPECT_LT(theta_common.norm(), 1e-3 * theta_flex.norm());
  // The integrated Q_d: with no flex noise the theta block stays as it was and omega2 follows omega1,
  // cov(omega1, omega2) = q dt C; a flex noise makes cov(theta, omega_rel) / var(omega_rel) = dt / 2, the
  // trapezoid's half step of the independent model (ThetaOmegaCrossCovarianceIsTheTrapezoidsHalfStep).
  ProcessNoise pn{4.0, 0.0, 0.0, 0.0};
  pn.omega_common_mode = true;
  const double dt = 0.01;
  ErrMat P = ErrMat::Identity() * 1e-12;
  EkfState y = x;
  propagate(y, P, dt, pn);
  const ErrMat P_const = ErrMat::Identity() * 1e-12;
  const double theta_change = (P.block<3, kErrorDim>(kTheta, 0) - P_const.block<3, kErrorDim>(kTheta, 0)).cwiseAbs().maxCoeff();
  EXPECT_LT(theta_change, 1e-13);
  const double cov12_err = (P.block<3, 3>(kOmega1, kOmega2) - pn.omega_psd * dt * C).cwiseAbs().maxCoeff();
  EXPECT_LT(cov12_err, 1e-9);
  pn.omega_rel_psd = Vec3(0.5, 0.02, 0.01).asDiagonal();
  P = ErrMat::Identity() * 1e-12;
  y = x;
  propagate(y, P, dt, pn);
  Eigen::Matrix<double, 3, kErrorDim> J_rel = Eigen::Matrix<double, 3, kErrorDim>::Zero();  // omega2 - C^T omega1
  J_rel.block<3, 3>(0, kOmega1) = -C.transpose();
  J_rel.block<3, 3>(0, kOmega2).setIdentity();
  const Mat3 cov_theta_rel = P.block<3, kErrorDim>(kTheta, 0) * J_rel.transpose();
  const Mat3 var_rel = J_rel * P * J_rel.transpose();
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(var_rel(k, k), pn.omega_rel_psd(k, k) * dt, 1e-3 * pn.omega_rel_psd(k, k) * dt) << "axis " << k;
    EXPECT_NEAR(cov_theta_rel(k, k) / var_rel(k, k), dt / 2, 0.01 * dt) << "axis " << k;
  }
}

TEST(EkfCore, ThetaOmegaCrossCovarianceIsTheTrapezoidsHalfStep) {
  // What the IMU-rate independence rests on: after one step from a state that knows omega2 exactly,
  // cov(theta, omega2) / var(omega2) = dt / 2, so the next IMU 2 update moves theta by half a step.
  const EkfState x = sample_state();
  const double dt = 0.01;
  ErrMat P = ErrMat::Identity() * 1e-12;
  EkfState y = x;
  propagate(y, P, dt, ProcessNoise{4.0, 400.0, 0.0, 0.0});
  EXPECT_NEAR(P(kTheta, kOmega2) / P(kOmega2, kOmega2), dt / 2, 0.01 * dt);
  EXPECT_NEAR(P(kVel, kAcc1) / P(kAcc1, kAcc1), -dt / 2, 0.01 * dt);
}

TEST(EkfCore, BiasStatesFrozenWithoutNoiseOrCovariance) {
  // Bias estimation off: zero bias covariance and PSD leave the bias states out of every update.
  EkfState x = sample_state();
  x.b_gyro.setZero();
  x.b_accel.setZero();
  ErrMat P = ErrMat::Identity() * 1e-4;
  P.block<6, kErrorDim>(kBiasGyro, 0).setZero();
  P.block<kErrorDim, 6>(0, kBiasGyro).setZero();
  propagate(x, P, 0.01, ProcessNoise{4.0, 400.0, 0.0, 0.0});
  ASSERT_TRUE(update_imu(x, P, kOmega2, kBiasGyro, Vec3(0.1, 0.2, 0.3), 1e-5));
  ASSERT_TRUE(update_imu(x, P, kAcc2, kBiasAccel, Vec3(0.1, 0.2, 9.9), 1e-3));
  EXPECT_EQ(x.b_gyro.norm(), 0.0);
  EXPECT_EQ(x.b_accel.norm(), 0.0);
  const double bias_rows_max = P.block<6, kErrorDim>(kBiasGyro, 0).cwiseAbs().maxCoeff();
  EXPECT_EQ(bias_rows_max, 0.0);
}

TEST(EkfCore, ImuUpdateEqualsDenseJoseph) {
  for (int bias_offset : {kNoBias, kBiasGyro}) {
    EkfState x = sample_state();
    Eigen::Matrix<double, kErrorDim, kErrorDim> A = Eigen::Matrix<double, kErrorDim, kErrorDim>::Random();
    ErrMat P = 0.01 * A * A.transpose() + 0.01 * ErrMat::Identity();
    const Vec3 z(0.25, -0.35, 0.2);
    const double r = 1e-3;
    // Dense Joseph reference with H = [I at omega2 (+ I at the bias)].
    Eigen::Matrix<double, 3, kErrorDim> H = Eigen::Matrix<double, 3, kErrorDim>::Zero();
    H.block<3, 3>(0, kOmega2).setIdentity();
    Vec3 z_hat = x.omega_i2;
    if (bias_offset != kNoBias) {
      H.block<3, 3>(0, bias_offset).setIdentity();
      z_hat += x.b_gyro;
    }
    const Mat3 R = r * Mat3::Identity();
    const Eigen::Matrix<double, kErrorDim, 3> K = P * H.transpose() * (H * P * H.transpose() + R).inverse();
    const ErrMat IKH = ErrMat::Identity() - K * H;
    const ErrMat P_ref = IKH * P * IKH.transpose() + K * R * K.transpose();
    const EkfState x_ref = x.boxplus(K * (z - z_hat));
    ASSERT_TRUE(update_imu(x, P, kOmega2, bias_offset, z, r));
    EXPECT_LT((P - P_ref).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT(x.boxminus(x_ref).norm(), 1e-12);
    EXPECT_LT((P - P.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// Holding the biases (Schmidt): the IMU and pose updates leave the bias estimate as it is and give the
// Joseph-form covariance (I-KH)P(I-KH)^T + KRK^T of the optimal gain with its bias rows zeroed, which
// is what makes the held filter's covariance exact rather than optimistic.
TEST(EkfCore, HeldBiasUpdatesAreTheSchmidtJosephForm) {
  for (int which = 0; which < 2; ++which) {
    EkfState x = sample_state();
    x.b_gyro = Vec3(1e-3, -2e-3, 5e-4);
    x.b_accel = Vec3(0.02, 0.01, -0.03);
    Eigen::Matrix<double, kErrorDim, kErrorDim> A = Eigen::Matrix<double, kErrorDim, kErrorDim>::Random();
    ErrMat P = 0.01 * A * A.transpose() + 0.01 * ErrMat::Identity();
    const int m = which == 0 ? 3 : 6;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(m, kErrorDim), R;
    Eigen::VectorXd innov;
    Eigen::Matrix<double, 6, 1> r_pose;
    Eigen::Matrix<double, 6, 6> R_pose;
    const Vec3 z(0.25, -0.35, 0.2);
    if (which == 0) {  // IMU 2's gyro: H = [I at omega2, I at the gyro bias]
      H.block<3, 3>(0, kOmega2).setIdentity();
      H.block<3, 3>(0, kBiasGyro).setIdentity();
      R = 1e-3 * Eigen::MatrixXd::Identity(3, 3);
      innov = z - (x.omega_i2 + x.b_gyro);
    } else {  // a pose pseudo-measurement: H = I over [theta, p]
      H.block<3, 3>(0, kTheta).setIdentity();
      H.block<3, 3>(3, kPos).setIdentity();
      const Pose T_meas{exp_so3(Vec3(0.31, -0.18, 0.16)), Vec3(0.07, -2.95, 0.05)};
      pose_residual(x, T_meas, 1e-3 * Eigen::Matrix<double, 6, 6>::Identity(), r_pose, R_pose);
      R = R_pose;
      innov = r_pose;
    }
    const Eigen::MatrixXd K_opt = P * H.transpose() * (H * P * H.transpose() + R).inverse();
    const Eigen::MatrixXd P_opt = P - K_opt * H * P;
    Eigen::MatrixXd K = K_opt;
    K.middleRows(kBiasGyro, 6).setZero();
    const Eigen::MatrixXd IKH = Eigen::MatrixXd::Identity(kErrorDim, kErrorDim) - K * H;
    const Eigen::MatrixXd P_ref = IKH * P * IKH.transpose() + K * R * K.transpose();
    const EkfState x_ref = x.boxplus(ErrVec(K * innov));
    const Vec3 b_gyro = x.b_gyro, b_accel = x.b_accel;
    if (which == 0) {
      ASSERT_TRUE(update_imu(x, P, kOmega2, kBiasGyro, z, 1e-3, true));
    } else {
      ASSERT_GE(update_pose(x, P, r_pose, R_pose, true), 0.0);
    }
    EXPECT_EQ(x.b_gyro, b_gyro);
    EXPECT_EQ(x.b_accel, b_accel);
    EXPECT_LT((P - P_ref).cwiseAbs().maxCoeff(), 1e-12) << (which == 0 ? "imu" : "pose");
    EXPECT_LT(x.boxminus(x_ref).norm(), 1e-12);
    EXPECT_LT((P - P.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    // The held update is sub-optimal, never optimistic: each variance at least the optimal update's.
    EXPECT_GE((P.diagonal() - P_opt.diagonal()).minCoeff(), -1e-12);
    EXPECT_GT((P.diagonal() - P_opt.diagonal()).segment<6>(kBiasGyro).maxCoeff(), 1e-9) << "the biases learn nothing";
  }
}

// The vision residual r(x) = z - h(x): dr/d(dx) = -H over [delta_theta, delta_p] (central differences
// through boxplus), and zero for every other state.
// A vision measurement near sample_state() with isotropic covariance `var`, and its residual there.
struct VisionResidual {
  Eigen::Matrix<double, 5, 1> r;
  Eigen::Matrix<double, 5, 6> H;
  Eigen::Matrix<double, 5, 5> R;
};
VisionResidual vision_residual(const EkfState& x, double var) {
  const Pose T_meas{exp_so3(Vec3(0.31, -0.18, 0.16)), Vec3(0.07, -2.95, 0.05)};
  VisionResidual v;
  rotation_direction_residual(x, T_meas, Eigen::Matrix<double, 6, 6>::Identity() * var, v.r, v.H, v.R);
  return v;
}

TEST(EkfCore, VisionResidualJacobianMatchesFiniteDifferences) {
  const EkfState x = sample_state();
  const Eigen::Matrix<double, 5, 6> H = vision_residual(x, 1e-4).H;
  const double h = 1e-6;
  for (int k = 0; k < kErrorDim; ++k) {
    ErrVec d = ErrVec::Zero();
    d(k) = h;
    const Eigen::Matrix<double, 5, 1> fd =
        -(vision_residual(x.boxplus(d), 1e-4).r - vision_residual(x.boxplus(-d), 1e-4).r) / (2 * h);
    Eigen::Matrix<double, 5, 1> analytic = Eigen::Matrix<double, 5, 1>::Zero();
    if (k >= kTheta && k < kTheta + 3) analytic = H.col(k - kTheta);
    if (k >= kPos && k < kPos + 3) analytic = H.col(3 + k - kPos);
    // The rotation rows of the analytic H are the small-residual approximation (J_r^-1 ~ I).
    EXPECT_LT((fd - analytic).norm(), 0.05 * std::max(1.0, analytic.norm())) << "state " << k;
  }
}

// The theta/p update against the dense Joseph form with the full-size H and the dense reset G P G^T.
TEST(EkfCore, ThetaPUpdateEqualsDenseJosephWithReset) {
  EkfState x = sample_state();
  Eigen::Matrix<double, kErrorDim, kErrorDim> A = Eigen::Matrix<double, kErrorDim, kErrorDim>::Random();
  ErrMat P = 0.01 * A * A.transpose() + 0.01 * ErrMat::Identity();
  const auto [r, H6, R] = vision_residual(x, 1e-3);
  Eigen::Matrix<double, 5, kErrorDim> H = Eigen::Matrix<double, 5, kErrorDim>::Zero();
  H.block<5, 3>(0, kTheta) = H6.leftCols<3>();
  H.block<5, 3>(0, kPos) = H6.rightCols<3>();
  const Eigen::Matrix<double, 5, 5> S = H * P * H.transpose() + R;
  const Eigen::Matrix<double, kErrorDim, 5> K = P * H.transpose() * S.inverse();
  const ErrMat IKH = ErrMat::Identity() - K * H;
  ErrMat P_ref = IKH * P * IKH.transpose() + K * R * K.transpose();
  const ErrVec dx = K * r;
  ErrMat G = ErrMat::Identity();
  G.block<3, 3>(kTheta, kTheta) -= 0.5 * skew(dx.segment<3>(kTheta));
  P_ref = G * P_ref * G.transpose();
  const EkfState x_ref = x.boxplus(dx);
  const double nis_ref = r.dot(S.inverse() * r);
  const double nis = update_theta_p<5>(x, P, r, H6, R, 0.0);
  EXPECT_NEAR(nis, nis_ref, 1e-9 * nis_ref);
  EXPECT_LT((P - P_ref).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(x.boxminus(x_ref).norm(), 1e-12);
  EXPECT_LT((P - P.transpose()).cwiseAbs().maxCoeff(), 1e-15);
  // Past the gate nothing changes.
  const ErrMat P_before = P;
  EXPECT_GT(update_theta_p<5>(x, P, Eigen::Matrix<double, 5, 1>::Constant(10.0), H6, R, 1.0), 1.0);
  EXPECT_EQ((P - P_before).cwiseAbs().maxCoeff(), 0.0);
}

TEST(EkfCore, BoxplusBoxminusRoundTrip) {
  const EkfState x = sample_state();
  ErrVec d = ErrVec::Random() * 0.1;
  EXPECT_LT((x.boxplus(d).boxminus(x) - d).norm(), 1e-12);
}

// Prediction along the exact trajectory, with omega and a set to the truth at the start of each step
// (a perfect IMU, no updates): the inputs held over a step make it first order, to the true q, p, v.
double propagation_error(double dt) {
  testing::WingFlight f;
  const double t0 = 2.0, T = 1.0;
  EkfState x = f.truth(t0);
  ErrMat P = ErrMat::Identity() * 1e-6;
  const int n = static_cast<int>(std::lround(T / dt));
  for (int k = 0; k < n; ++k) {
    const EkfState tr = f.truth(t0 + k * dt);
    x.omega_i1 = tr.omega_i1; x.omega_i2 = tr.omega_i2; x.a_i1 = tr.a_i1; x.a_i2 = tr.a_i2;
    propagate(x, P, dt, ProcessNoise{1e-4, 1e-4, 0.0, 0.0});
  }
  const ErrVec e = x.boxminus(f.truth(t0 + T));
  return std::max({e.segment<3>(kTheta).norm(), e.segment<3>(kPos).norm(), e.segment<3>(kVel).norm()});
}

TEST(EkfCore, NoiseFreePropagationConverges) {
  const double e1 = propagation_error(1e-3), e2 = propagation_error(5e-4);
  EXPECT_LT(e1, 2e-3);
  EXPECT_GT(e1 / e2, 1.7);  // first order: halving dt halves the error
  EXPECT_LT(e1 / e2, 2.3);
}

TEST(EkfCore, SyntheticKinematicsSatisfyThePaperModel) {
  // The generator's truth must obey p_dot = v - w1 x p and v_dot = C a2 - a1 - w1 x v exactly.
  testing::WingFlight f;
  const double t = 3.7, h = 1e-5;
  const EkfState x = f.truth(t);
  const Mat3 C = x.q_i1_i2.toRotationMatrix();
  const Vec3 p_dot = (f.truth(t + h).p_i1_i2 - f.truth(t - h).p_i1_i2) / (2 * h);
  const Vec3 v_dot = (f.truth(t + h).v_i1 - f.truth(t - h).v_i1) / (2 * h);
  EXPECT_LT((p_dot - (x.v_i1 - x.omega_i1.cross(x.p_i1_i2))).norm(), 1e-6);
  EXPECT_LT((v_dot - (C * x.a_i2 - x.a_i1 - x.omega_i1.cross(x.v_i1))).norm(), 1e-5);
  const Vec3 q_rate = log_so3(f.truth(t - h).q_i1_i2.conjugate() * f.truth(t + h).q_i1_i2) / (2 * h);
  EXPECT_LT((q_rate - (x.omega_i2 - C.transpose() * x.omega_i1)).norm(), 1e-6);
}

}  // namespace
}  // namespace flexstereo::filter
