// The filter on flights of the real simulator (flexstereo_sim, no rendering): IMU+prior must beat the
// fixed baseline by far in roll and halve the z error, and on held-out flights it holds in strong gusts,
// at 100 Hz and with biased IMUs (the pipeline's figures come from `flexstereo eval`; these are the
// filter's own checks).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "flexstereo/calib/wing_model.hpp"
#include "flexstereo/filter/run.hpp"
#include "flexstereo/sim/simulator.hpp"
#include "sim_study.hpp"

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

// A flight's mean NEES counted as one chi^2(6) draw (its errors are correlated over the whole flight),
// as the evaluation report reads it: 95 % of draws fall in [1.24, 14.45]; the mean of three such
// draws in [2.74, 10.5].
constexpr double kNeesLow = 1.24, kNeesHigh = 14.45, kNeesThreeFlightHigh = 10.5;

// Held-out flights (seed 11; the parameters were chosen on seeds 101-103), the prior from a separate
// calm calibration flight (seed 7), 40 s, synthetic vision rotations (sigma 0.1 deg, 20 Hz): the
// filter's side of the goals; the DDS path with the real vision stage is measured by `flexstereo eval`.
struct HeldOut : ::testing::Test {
  static BaselinePrior prior() {
    static const BaselinePrior p = [] {
      sim::SimOptions c;
      c.seed = 7;
      c.duration_s = 60.0;
      return study::calibration_prior(c, true);
    }();
    return p;
  }
  static study::Result run(const std::vector<std::string>& scenarios, Mode mode, const std::string& tag,
                           const std::string& overlay = "", int seed = 11) {
    sim::SimOptions so;
    for (const auto& s : scenarios) so = so.overlay(std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/scenarios/" + s + ".yaml");
    so.seed = seed;
    so.duration_s = 40.0;
    const study::Flight f = study::simulate(so);
    RelativeEkfOptions o = RelativeEkfOptions::load(std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/filter.yaml");
    if (!overlay.empty()) o = o.overlay(overlay);
    o.imu_rate_hz = so.imu.rate_hz;
    o.gyro_noise_density = so.imu.gyro_noise_density * so.imu.noise_scale;
    o.accel_noise_density = so.imu.accel_noise_density * so.imu.noise_scale;
    const auto meas = study::synthetic_vision(f, prior(), {0.1 * M_PI / 180.0, 20.0, 0.02, 3});
    Diagnostics d;
    const auto est = run_filter_on(prior(), f.imu, meas, mode, o, &d);
    study::Result r = study::evaluate(f, est, 5.0);
    r.diag = d;
    std::printf("%-28s %-9s roll %.4f deg  pitch %.5f deg  yaw %.5f deg  x %.3f mm  z %.2f mm  NEES %.2f  NRMSE %.3f  bias err %.3f mrad/s %.1f mm/s^2  resets %lu\n",
                tag.c_str(), to_string(mode), r.rmse(0) * 180 / M_PI, r.rmse(1) * 180 / M_PI, r.rmse(2) * 180 / M_PI,
                r.rmse(3) * 1e3, r.rmse(5) * 1e3, r.nees_mean, r.nrmse_median,
                r.bias_gyro_rmse * 1e3, r.bias_accel_rmse * 1e3, (unsigned long)d.resets());
    return r;
  }
};

// The held-out flights 11, 12, 13 in gusts: each one's mean NEES inside one flight's band, their
// mean below the top of the band of a three-flight mean. Covariance matching widens the calm-day prior
// to the day's spread, fast as a gust rises, so the covariance stays honest.
double expect_honest_in_gusts(const std::vector<study::Result>& flights) {
  double sum = 0.0;
  for (const study::Result& r : flights) {
    EXPECT_LT(r.nees_mean, kNeesHigh);
    sum += r.nees_mean;
  }
  const double mean = sum / static_cast<double>(flights.size());
  EXPECT_LT(mean, kNeesThreeFlightHigh);
  return mean;
}

TEST_F(HeldOut, StrongGustsWithTheCalmDayPrior) {
  std::vector<study::Result> flights;
  for (int seed : {11, 12, 13}) {
    const std::string tag = "gusts x2, seed " + std::to_string(seed);
    const study::Result fixed = run({"gusts_x2"}, Mode::kFixed, tag, "", seed);
    const study::Result full = run({"gusts_x2"}, Mode::kFull, tag, "", seed);
    EXPECT_LT(full.rmse(0) * 180 / M_PI, 0.1);
    EXPECT_LT(full.rmse(5), 0.025);
    EXPECT_EQ(full.diag.resets(), 0u) << "a gust is not divergence";
    EXPECT_GT(full.diag.prior_downweighted, 0u) << "the prior is down-weighted in gusts";
    EXPECT_LT(full.rmse(0), fixed.rmse(0) / 20);
    flights.push_back(full);
  }
  std::printf("gusts x2: mean NEES over the three flights %.2f\n", expect_honest_in_gusts(flights));
}

// No axis overconfident (its mean d^2 / P well above 1), and the 6-dof NEES inside the band.
void expect_consistent(const study::Result& r) {
  EXPECT_GT(r.nees_mean, kNeesLow);
  EXPECT_LT(r.nees_mean, kNeesHigh);
  for (int k = 0; k < 6; ++k) EXPECT_LT(r.nees_axis(k), 1.5) << "axis " << k;
}

TEST_F(HeldOut, PaperImuRate) {
  const study::Result full = run({"imu_100hz"}, Mode::kFull, "100 Hz");
  EXPECT_LT(full.rmse(0) * 180 / M_PI, 0.05);
  EXPECT_LT(full.rmse(5), 0.010);
  expect_consistent(full);
}

// The common-mode rate model (off by default, docs/filter.md "Rate model"): at the paper's rate it must
// keep roll, lower z and stay consistent; the small axes are not asserted (they do not improve).
TEST_F(HeldOut, CommonModeRatesKeepRollAndLowerZ) {
  const std::string overlay = ::testing::TempDir() + "/filter_common_mode.yaml";
  // With the calm-air narrowing of the independent model (0.375) it is overconfident in gusts; its own
  // value (tuning flights, docs/filter.md "Rate model") is 0.8.
  std::ofstream(overlay) << "process_noise: {omega_model: common_mode}\nprior: {adapt_min_scale: 0.8}\n";
  const study::Result independent = run({"imu_100hz"}, Mode::kFull, "100 Hz, independent rates");
  const study::Result common = run({"imu_100hz"}, Mode::kFull, "100 Hz, common-mode rates", overlay);
  EXPECT_LT(common.rmse(0), 1.1 * independent.rmse(0));
  EXPECT_LT(common.rmse(5), independent.rmse(5));
  EXPECT_LT(common.nrmse_median, independent.nrmse_median);
  expect_consistent(common);
  std::vector<study::Result> flights;
  for (int seed : {11, 12, 13}) {
    const study::Result gusts = run({"imu_100hz", "gusts_x2"}, Mode::kFull, "100 Hz gusts, common-mode, seed " + std::to_string(seed), overlay, seed);
    EXPECT_LT(gusts.rmse(0) * 180 / M_PI, 0.1);
    EXPECT_LT(gusts.rmse(5), 0.025);
    flights.push_back(gusts);
  }
  expect_honest_in_gusts(flights);
}

TEST_F(HeldOut, BiasedImusAreEstimated) {
  const study::Result clean = run({}, Mode::kFull, "no bias");
  const study::Result biased = run({"imu_bias"}, Mode::kFull, "turn-on bias + walk");
  EXPECT_LT(biased.rmse(0), 1.2 * clean.rmse(0) + 0.002 * M_PI / 180);
  EXPECT_LT(biased.rmse(5), 1.2 * clean.rmse(5) + 0.5e-3);
  // Turn-on biases of 0.0035 rad/s and 0.03 m/s^2 per IMU and axis: the estimate converges to a
  // fraction of them over the flight's second half.
  EXPECT_LT(biased.bias_gyro_rmse, 0.3 * 0.0035 * std::sqrt(2.0 * 3.0));
  EXPECT_LT(biased.bias_accel_rmse, 0.5 * 0.03 * std::sqrt(2.0 * 3.0));
}

TEST_F(HeldOut, WithoutThePriorTheImusDiverge) {
  const study::Result fixed = run({}, Mode::kFixed, "default");
  const study::Result imu_only = run({}, Mode::kImuOnly, "default");
  EXPECT_GT(imu_only.rmse(5), fixed.rmse(5)) << "IMU only should drift beyond the fixed baseline in z";
}

TEST(FilterOnSimulator, NoiselessImuSatisfiesRelativeKinematics) {
  // The paper's model: p_dot = v - w1 x p, v_dot = C a2 - a1 - w1 x v with the IMU readings (design
  // docs/conventions.md). Checked by central differences of the ground truth at the IMU stamps.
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
