// The EKF math: F_c/G_c against finite differences of the nonlinear continuous model, the sparse
// covariance propagation against the dense formula, the selection update against a dense Joseph
// update, and noise-free propagation along an exact trajectory.
#include <gtest/gtest.h>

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
  return x;
}

// Flow of the nonlinear model over h (RK4, constant noise input n).
EkfState flow(const EkfState& x0, const NoiseVec& n, double h) {
  auto add = [](const EkfState& x, const Eigen::Vector4d& qd, const Eigen::Matrix<double, 18, 1>& r, double s) {
    EkfState y = x;
    y.q_i1_i2.coeffs() += s * qd;
    y.omega_i1 += s * r.segment<3>(0);
    y.omega_i2 += s * r.segment<3>(3);
    y.p_i1_i2 += s * r.segment<3>(6);
    y.v_i1 += s * r.segment<3>(9);
    y.a_i1 += s * r.segment<3>(12);
    y.a_i2 += s * r.segment<3>(15);
    return y;
  };
  Eigen::Vector4d q1, q2, q3, q4;
  Eigen::Matrix<double, 18, 1> r1, r2, r3, r4;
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

TEST(EkfCore, SparsePropagationEqualsDenseFormula) {
  const EkfState x = sample_state();
  Eigen::Matrix<double, kErrorDim, kErrorDim> A = Eigen::Matrix<double, kErrorDim, kErrorDim>::Random();
  ErrMat P = A * A.transpose() + ErrMat::Identity();
  const double dt = 0.01;
  ProcessNoise pn{0.7, 3.0};
  const ErrMat Fd = ErrMat::Identity() + error_state_jacobian(x) * dt;
  const NoiseGain G = noise_jacobian();
  NoiseVec qc;
  qc << Vec3::Constant(pn.omega_psd), Vec3::Constant(pn.omega_psd), Vec3::Constant(pn.accel_psd),
      Vec3::Constant(pn.accel_psd);
  const ErrMat expected = Fd * P * Fd.transpose() + dt * Fd * G * qc.asDiagonal() * G.transpose() * Fd.transpose();
  EkfState y = x;
  propagate(y, P, dt, pn);
  EXPECT_LT((P - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff());
}

TEST(EkfCore, SelectionUpdateEqualsDenseJoseph) {
  EkfState x = sample_state();
  Eigen::Matrix<double, kErrorDim, kErrorDim> A = Eigen::Matrix<double, kErrorDim, kErrorDim>::Random();
  ErrMat P = 0.01 * A * A.transpose() + 0.01 * ErrMat::Identity();
  const Vec3 z(0.25, -0.35, 0.2);
  const double r = 1e-3;
  // Dense Joseph reference.
  Eigen::Matrix<double, 3, kErrorDim> H = Eigen::Matrix<double, 3, kErrorDim>::Zero();
  H.block<3, 3>(0, kOmega1).setIdentity();
  const Mat3 R = r * Mat3::Identity();
  const Eigen::Matrix<double, kErrorDim, 3> K = P * H.transpose() * (H * P * H.transpose() + R).inverse();
  const ErrMat IKH = ErrMat::Identity() - K * H;
  const ErrMat P_ref = IKH * P * IKH.transpose() + K * R * K.transpose();
  const ErrVec dx = K * (z - x.omega_i1);
  const EkfState x_ref = x.boxplus(dx);
  ASSERT_TRUE(update_selected(x, P, kOmega1, z, r));
  EXPECT_LT((P - P_ref).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(x.boxminus(x_ref).norm(), 1e-12);
  EXPECT_LT((P - P.transpose()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(EkfCore, BoxplusBoxminusRoundTrip) {
  const EkfState x = sample_state();
  ErrVec d = ErrVec::Random() * 0.1;
  EXPECT_LT((x.boxplus(d).boxminus(x) - d).norm(), 1e-12);
}

// Zeroth-order prediction along the exact trajectory, with omega and a set to the truth at each step
// (a perfect IMU): first-order convergence to the true q, p, v.
double propagation_error(double dt) {
  testing::WingFlight f;
  const double t0 = 2.0, T = 1.0;
  EkfState x = f.truth(t0);
  ErrMat P = ErrMat::Identity() * 1e-6;
  const int n = static_cast<int>(std::lround(T / dt));
  for (int k = 0; k < n; ++k) {
    const EkfState tr = f.truth(t0 + k * dt);
    x.omega_i1 = tr.omega_i1; x.omega_i2 = tr.omega_i2; x.a_i1 = tr.a_i1; x.a_i2 = tr.a_i2;
    propagate(x, P, dt, ProcessNoise{1e-4, 1e-4});
  }
  const ErrVec e = x.boxminus(f.truth(t0 + T));
  return std::max({e.segment<3>(kTheta).norm(), e.segment<3>(kPos).norm(), e.segment<3>(kVel).norm()});
}

TEST(EkfCore, NoiseFreePropagationConvergesFirstOrder) {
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
