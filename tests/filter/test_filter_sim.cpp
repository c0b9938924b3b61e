// The filter on a short flight of the real simulator (flexstereo_sim, no rendering): IMU+prior must
// beat the fixed baseline by far in roll and halve the z error (issue 4 floors are measured by the
// eval tool on the default flight; this is the quick check).
#include <gtest/gtest.h>

#include <cstdio>

#include "flexstereo/calib/wing_model.hpp"
#include "flexstereo/filter/run.hpp"
#include "flexstereo/sim/simulator.hpp"

namespace flexstereo::filter {
namespace {

TEST(FilterOnSimulator, ImuPriorBeatsFixedOnShortFlight) {
  sim::SimOptions so;
  so.duration_s = 12.0;
  sim::FlightSimulator simulator(so);
  std::vector<ImuSample> imu;
  std::vector<Pose> gt;
  std::vector<int64_t> gt_t;
  sim::SimEvent ev;
  while (simulator.next(ev)) {
    if (!ev.has_imu) continue;
    imu.push_back(ev.imu1);
    imu.push_back(ev.imu2);
    gt.push_back(ev.truth.T_i1_i2);
    gt_t.push_back(ev.t_ns);
  }
  ASSERT_GT(gt.size(), 1000u);
  const BaselinePrior prior = calib::identify_prior(gt, 1.1);
  RelativeEkfOptions opt;
  opt.imu_rate_hz = so.imu.rate_hz;
  auto rmse = [&](Mode mode, double& roll, double& z) {
    Diagnostics d;
    const auto est = run_filter_on(prior, imu, {}, mode, opt, &d);
    std::printf("%s: imu rejected %lu (saturated %lu), resets %lu, prior updates %lu, last: %s\n", to_string(mode),
                (unsigned long)d.imu_rejected(), (unsigned long)d.imu_rejected_saturated, (unsigned long)d.resets(),
                (unsigned long)d.prior_applied, d.last_message.c_str());
    roll = z = 0;
    size_t n = 0, j = 0;
    for (const auto& e : est) {
      while (j < gt_t.size() && gt_t[j] < e.t_ns) ++j;
      if (j >= gt_t.size() || gt_t[j] != e.t_ns || e.t_ns < gt_t.front() + 2000000000LL) continue;
      const double dr = rpy_from_quat(gt[j].q).x() - rpy_from_quat(e.T_i1_i2.q).x();
      const double dz = gt[j].p.z() - e.T_i1_i2.p.z();
      roll += dr * dr;
      z += dz * dz;
      ++n;
    }
    ASSERT_GT(n, 500u);
    roll = std::sqrt(roll / n) * 180.0 / M_PI;
    z = std::sqrt(z / n) * 1e3;
  };
  double roll_fixed, z_fixed, roll_imu, z_imu;
  rmse(Mode::kFixed, roll_fixed, z_fixed);
  rmse(Mode::kImuPrior, roll_imu, z_imu);
  std::printf("simulator 12 s: roll RMSE fixed %.4f deg, imu_prior %.4f deg; z RMSE fixed %.2f mm, imu_prior %.2f mm\n",
              roll_fixed, roll_imu, z_fixed, z_imu);
  EXPECT_LT(roll_imu, roll_fixed / 10.0);
  EXPECT_LT(z_imu, z_fixed / 2.0);
}

TEST(FilterOnSimulator, NoiselessImuSatisfiesRelativeKinematics) {
  // The paper's model: p_dot = v - w1 x p, v_dot = C a2 - a1 - w1 x v with the IMU readings (design
  // notes §2). Checked by central differences of the ground truth at the IMU stamps.
  sim::SimOptions so;
  so.duration_s = 6.0;
  sim::FlightSimulator simulator(so);
  std::vector<sim::SimEvent> evs;
  sim::SimEvent ev;
  while (simulator.next(ev)) if (ev.has_imu) evs.push_back(ev);
  const double dt = 1.0 / so.imu.rate_hz;
  double worst = 0, worst_t = 0, sum = 0;
  int n = 0;
  auto vel = [&](size_t k) {  // v = p_dot + w1 x p
    const Vec3 pd = (evs[k + 1].truth.T_i1_i2.p - evs[k - 1].truth.T_i1_i2.p) / (2 * dt);
    return Vec3(pd + evs[k].imu1_true.omega.cross(evs[k].truth.T_i1_i2.p));
  };
  for (size_t k = 2; k + 2 < evs.size(); ++k) {
    const Vec3 vd = (vel(k + 1) - vel(k - 1)) / (2 * dt);
    const Mat3 C = evs[k].truth.T_i1_i2.q.toRotationMatrix();
    const Vec3 model = C * evs[k].imu2_true.specific_force - evs[k].imu1_true.specific_force -
                       evs[k].imu1_true.omega.cross(vel(k));
    const double e = (vd - model).norm();
    sum += e;
    ++n;
    if (e > worst) { worst = e; worst_t = evs[k].t_ns * 1e-9; }
  }
  std::printf("relative kinematics residual: mean %.4f m/s^2, worst %.4f m/s^2 at t = %.3f s\n", sum / n, worst, worst_t);
  EXPECT_LT(sum / n, 0.05);
}

}  // namespace
}  // namespace flexstereo::filter
