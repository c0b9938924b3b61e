// The paper's relative kinematics hold on the simulated ground truth and the noiseless IMUs, and the
// wing model gives the paper's order of magnitude of baseline deviations.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "flexstereo/sim/simulator.hpp"

using namespace flexstereo;
using namespace flexstereo::sim;

namespace {

SimOptions short_flight() {
  SimOptions o;
  o.duration_s = 6.0;
  o.imu.rate_hz = 1000.0;  // every physics step: finite differences at h = 1 ms
  o.camera.enabled = false;
  o.disturbance.gust_start_s = 1.0;
  o.disturbance.gust_period_s = 2.0;
  o.trajectory.legs = {{2.0, 0.0}, {20.0, 8.0}};  // a turn entry at t = 2 s (blend 2..3 s)
  o.trajectory.transition_s = 1.0;
  return o;
}

Eigen::Vector4d qvec(const Quat& q) { return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()); }

}  // namespace

TEST(Kinematics, RelativeStateEquationsHoldOnTruth) {
  const SimOptions o = short_flight();
  FlightSimulator sim(o);
  std::vector<SimEvent> ev;
  SimEvent e;
  while (sim.next(e)) ev.push_back(e);
  ASSERT_EQ(ev.size(), 6001u);

  // Where the true accelerations jump (gust edges, ends of the turn-rate blend) the stencil is skipped.
  std::vector<double> jumps = {2.0, 3.0};
  for (double t = o.disturbance.gust_start_s; t < o.duration_s; t += o.disturbance.gust_period_s) {
    jumps.push_back(t);
    jumps.push_back(t + o.disturbance.gust_duration_s);
  }
  const double h = 1e-3;
  auto rel = [&](size_t k, Quat& q, Vec3& p, Vec3& v) {
    const auto& s = ev[k].state;
    const Mat3 R1t = s.rig1.T_w_i.q.toRotationMatrix().transpose();
    q = s.rig1.T_w_i.q.conjugate() * s.rig2.T_w_i.q;
    p = R1t * (s.rig2.T_w_i.p - s.rig1.T_w_i.p);
    v = R1t * (s.rig2.v_w - s.rig1.v_w);  // the paper's v: p_dot = v - [w1]x p
  };
  double max_q = 0, max_p = 0, max_v = 0;
  int checked = 0;
  for (size_t k = 2; k + 2 < ev.size(); k += 7) {
    const double t = 1e-9 * double(ev[k].t_ns);
    bool near_jump = false;
    for (double j : jumps) near_jump |= std::abs(t - j) < 3.5 * h;
    if (near_jump) continue;
    Quat q[5];
    Vec3 p[5], v[5];
    for (int i = 0; i < 5; ++i) rel(k + i - 2, q[i], p[i], v[i]);
    for (int i = 0; i < 5; ++i) {
      if (q[i].coeffs().dot(q[2].coeffs()) < 0) q[i].coeffs() *= -1.0;
    }
    // Five-point central differences (error O(h^4)).
    auto d5 = [&](auto f) -> decltype(f(0)) { return (-f(4) + 8.0 * f(3) - 8.0 * f(1) + f(0)) / (12.0 * h); };
    const Eigen::Vector4d q_dot = d5([&](int i) { return qvec(q[i]); });
    const Vec3 p_dot = d5([&](int i) { return p[i]; });
    const Vec3 v_dot = d5([&](int i) { return v[i]; });

    const Vec3 w1 = ev[k].imu1_true.omega, w2 = ev[k].imu2_true.omega;
    const Vec3 a1 = ev[k].imu1_true.specific_force, a2 = ev[k].imu2_true.specific_force;
    const Quat Q1(0, w1.x(), w1.y(), w1.z()), Q2(0, w2.x(), w2.y(), w2.z());
    const Eigen::Vector4d q_dot_model = 0.5 * (qvec(q[2] * Q2) - qvec(Q1 * q[2]));
    const Vec3 p_dot_model = v[2] - w1.cross(p[2]);
    const Vec3 v_dot_model = q[2].toRotationMatrix() * a2 - a1 - w1.cross(v[2]);
    max_q = std::max(max_q, (q_dot - q_dot_model).cwiseAbs().maxCoeff());
    max_p = std::max(max_p, (p_dot - p_dot_model).cwiseAbs().maxCoeff());
    max_v = std::max(max_v, (v_dot - v_dot_model).cwiseAbs().maxCoeff());
    ++checked;
  }
  std::printf("max error: q_dot %.2e 1/s, p_dot %.2e m/s, v_dot %.2e m/s^2 over %d stamps\n", max_q, max_p, max_v,
              checked);
  EXPECT_GT(checked, 700);
  EXPECT_LT(max_q, 1e-6);
  EXPECT_LT(max_p, 1e-6);
  EXPECT_LT(max_v, 1e-4);
}

TEST(Kinematics, WorldVelocityAndAccelerationAreDerivativesOfPoses) {
  SimOptions o = short_flight();
  o.duration_s = 1.0;  // before the first gust edge; inside the straight leg
  FlightSimulator sim(o);
  std::vector<SimEvent> ev;
  SimEvent e;
  while (sim.next(e)) ev.push_back(e);
  const double h = 1e-3, g = o.imu.gravity_mps2;
  double max_v = 0, max_f = 0, max_w = 0;
  for (size_t k = 2; k + 2 < ev.size(); k += 5) {
    auto pos = [&](size_t i) { return ev[i].state.rig2.T_w_i.p; };
    const Vec3 v = (-pos(k + 2) + 8.0 * pos(k + 1) - 8.0 * pos(k - 1) + pos(k - 2)) / (12.0 * h);
    const Vec3 a = (-pos(k + 2) + 16.0 * pos(k + 1) - 30.0 * pos(k) + 16.0 * pos(k - 1) - pos(k - 2)) / (12.0 * h * h);
    const auto& r = ev[k].state.rig2;
    max_v = std::max(max_v, (v - r.v_w).norm());
    const Vec3 f = r.T_w_i.q.conjugate() * (a + Vec3(0, 0, g));
    max_f = std::max(max_f, (f - ev[k].imu2_true.specific_force).norm());
    // omega from the rotation: R^T R_dot = [w]x
    const Quat dq = ev[k - 1].state.rig2.T_w_i.q.conjugate() * ev[k + 1].state.rig2.T_w_i.q;
    max_w = std::max(max_w, (log_so3(dq) / (2 * h) - ev[k].imu2_true.omega).norm());
  }
  EXPECT_LT(max_v, 1e-6);
  EXPECT_LT(max_f, 1e-3);  // second difference of positions: rounding-limited
  EXPECT_LT(max_w, 5e-4);  // first-order rotation difference over 2 ms
}

TEST(Kinematics, ImuAtRestReadsGravityUp) {
  SimOptions o;
  o.duration_s = 0.5;
  o.trajectory.speed_mps = 0.0;
  o.trajectory.altitude_amplitude_m = 0.0;
  o.trajectory.pitch_trim_deg = 0.0;
  o.disturbance.periodic_amplitude_n = 0.0;
  o.disturbance.gust_mean_n = o.disturbance.gust_sigma_n = 0.0;
  o.camera.enabled = false;
  FlightSimulator sim(o);
  SimEvent e;
  ASSERT_TRUE(sim.next(e));
  EXPECT_LT((e.imu1_true.specific_force - Vec3(0, 0, 9.81)).norm(), 1e-12);
  EXPECT_LT(e.imu2_true.omega.norm(), 1e-12);
  EXPECT_NEAR(e.truth.T_i1_i2.p.y(), -3.0, 1e-12);
}

TEST(Kinematics, ImuNoiseMatchesDensityTimesSqrtRate) {
  SimOptions o;
  o.duration_s = 20.0;
  o.camera.enabled = false;
  o.imu.noise_scale = 4.0;
  FlightSimulator sim(o);
  SimEvent e;
  double sg = 0, sa = 0;
  int n = 0;
  while (sim.next(e)) {
    sg += (e.imu1.omega - e.imu1_true.omega).squaredNorm();
    sa += (e.imu2.specific_force - e.imu2_true.specific_force).squaredNorm();
    ++n;
  }
  const double sigma_g = std::sqrt(sg / (3.0 * n)), sigma_a = std::sqrt(sa / (3.0 * n));
  EXPECT_NEAR(sigma_g, 4.0 * 3.5e-4 * std::sqrt(200.0), 0.03 * sigma_g);
  EXPECT_NEAR(sigma_a, 4.0 * 4.0e-3 * std::sqrt(200.0), 0.03 * sigma_a);
}

TEST(Kinematics, DefaultWingMatchesPaperOrderOfMagnitude) {
  SimOptions o;
  o.duration_s = 64.0;
  o.camera.enabled = false;
  FlightSimulator sim(o);
  std::vector<Pose> rel;
  SimEvent e;
  while (sim.next(e)) rel.push_back(e.truth.T_i1_i2);
  const BaselineStats s = baseline_stats(rel);
  // Paper Table gt: sigma_roll 1.9 deg, sigma_z 50.5 mm, mean p = (~0, -3000, 13.4) mm, tiny pitch/yaw.
  EXPECT_GT(s.sigma_rpy_deg.x(), 1.0);
  EXPECT_LT(s.sigma_rpy_deg.x(), 3.5);
  EXPECT_GT(s.sigma_p_mm.z(), 25.0);
  EXPECT_LT(s.sigma_p_mm.z(), 100.0);
  EXPECT_LT(s.sigma_rpy_deg.y(), 0.05);
  EXPECT_LT(s.sigma_rpy_deg.z(), 0.05);
  EXPECT_NEAR(s.mean_p_mm.y(), -3000.0, 10.0);
  EXPECT_LT(s.mean_rpy_deg.x(), 0.0);  // gusts push both tips up on average: relative roll < 0
  EXPECT_GT(s.mean_p_mm.z(), 0.0);
}
