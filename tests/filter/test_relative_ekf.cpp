// RelativeEkf on the analytic synthetic flight: consistency (NEES), accuracy against the fixed
// baseline, convergence from a perturbed prior, time handling and robustness to bad inputs.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cstdio>
#include <fstream>

#include "flexstereo/calib/wing_model.hpp"
#include "flexstereo/filter/relative_ekf.hpp"
#include "flexstereo/filter/run.hpp"
#include "synthetic_wing.hpp"

namespace flexstereo::filter {
namespace {

constexpr double kDeg = 180.0 / M_PI;

BaselinePrior make_prior(const testing::WingFlight& f) {
  std::vector<Pose> gt;
  for (int k = 0; k < 6000; ++k) gt.push_back(f.T_i1_i2(1.0 + k * 0.01));
  return calib::identify_prior(gt, 1.1);
}

struct Errors {
  double roll_rmse = 0, z_rmse = 0, nees = 0;
  size_t n = 0;
};

// Errors of estimates after t_skip_s against the analytic truth.
Errors evaluate(const testing::WingFlight& f, const std::vector<Estimate>& est, double t_skip_s) {
  Errors e;
  for (const auto& x : est) {
    const double t = x.t_ns * 1e-9;
    if (t < 1.0 + t_skip_s) continue;
    const Pose T = f.T_i1_i2(t);
    const Vec6 d = pose_error(x.T_i1_i2, T);
    const double droll = rpy_from_quat(T.q).x() - rpy_from_quat(x.T_i1_i2.q).x();
    e.roll_rmse += droll * droll;
    e.z_rmse += d(5) * d(5);
    e.nees += d.dot(x.covariance.ldlt().solve(d));
    ++e.n;
  }
  e.roll_rmse = std::sqrt(e.roll_rmse / e.n);
  e.z_rmse = std::sqrt(e.z_rmse / e.n);
  e.nees /= e.n;
  return e;
}

struct Fixture : ::testing::Test {
  testing::WingFlight flight;
  BaselinePrior prior = make_prior(flight);
  RelativeEkfOptions opt;
  testing::SynthConfig cfg;
};

TEST_F(Fixture, ImuPriorAndFullBeatFixedBaseline) {
  const auto data = testing::make_data(flight, cfg);
  const Errors fixed = evaluate(flight, run_filter_on(prior, data.imu, data.vision, Mode::kFixed, opt), 2.0);
  const Errors imu = evaluate(flight, run_filter_on(prior, data.imu, data.vision, Mode::kImuPrior, opt), 2.0);
  const Errors full = evaluate(flight, run_filter_on(prior, data.imu, data.vision, Mode::kFull, opt), 2.0);
  std::printf("roll RMSE [deg] fixed %.4f imu_prior %.4f full %.4f | z RMSE [mm] fixed %.2f imu_prior %.2f full %.2f\n",
              fixed.roll_rmse * kDeg, imu.roll_rmse * kDeg, full.roll_rmse * kDeg, fixed.z_rmse * 1e3,
              imu.z_rmse * 1e3, full.z_rmse * 1e3);
  std::printf("NEES (6 dof) imu_prior %.2f full %.2f\n", imu.nees, full.nees);
  for (const Errors* e : {&imu, &full}) {
    EXPECT_LT(e->roll_rmse, fixed.roll_rmse / 10.0);
    EXPECT_LT(e->roll_rmse * kDeg, 0.1);
    EXPECT_LT(e->z_rmse, fixed.z_rmse / 2.0);
  }
}

TEST_F(Fixture, FullFilterIsConsistent) {
  // Mean NEES over 5 independent runs (6 dof: expected 6). The errors are time-correlated, so the
  // bound is loose, but an over- or under-confident filter misses it by far.
  // imu_prior is less consistent in roll: the zeroth-order prediction lags by half a sample (at 400 Hz
  // the roll e^2/sigma^2 is ~1), an error the model does not describe.
  for (Mode mode : {Mode::kFull, Mode::kImuPrior}) {
    double nees = 0;
    for (unsigned seed = 1; seed <= 5; ++seed) {
      cfg.seed = seed;
      const auto data = testing::make_data(flight, cfg);
      nees += evaluate(flight, run_filter_on(prior, data.imu, data.vision, mode, opt), 3.0).nees / 5.0;
    }
    std::printf("%s mean NEES %.2f (6 dof)\n", to_string(mode), nees);
    EXPECT_GT(nees, 6.0 / 3.0);
    EXPECT_LT(nees, 6.0 * 3.0);
  }
}

TEST_F(Fixture, ConvergesFromPerturbedPriorWithVisionDirection) {
  // A mean 2 sigma off: for the diagonal prior on roll and z independently; for the correlated prior
  // along its main axis (a wing whose mean flex changed, e.g. with payload: roll and z shift together
  // as the tip's geometry dictates). A shift ACROSS the correlation would be another wing: recalibrate.
  const auto data = testing::make_data(flight, cfg);
  // z is corrected by vision's translation direction here (unbiased synthetic vision), so use it.
  RelativeEkfOptions with_direction = opt;
  with_direction.vision_use_direction = true;
  ASSERT_FALSE(prior.quadratic.empty());
  for (bool correlated : {false, true}) {
    BaselinePrior bad = prior;
    if (!correlated) {
      bad.correlation.setIdentity();
      bad.quadratic = {};  // the paper's model: diagonal, no second-order terms
      bad.T_mu = pose_perturb(prior.T_mu, (Vec6() << 2.0 * prior.sigma(0), 0, 0, 0, 0, 2.0 * prior.sigma(5)).finished());
    } else {
      // Along the wing's main flex, on its curve: the mean moves to where the second-order terms put
      // the wing at +2 sigma of roll, and the terms are re-identified about it (the same curve, seen
      // from the new mean), so only the Gaussian's mean is off.
      const Eigen::SelfAdjointEigenSolver<Mat6> es(prior.covariance());
      Vec6 shift = 2.0 * std::sqrt(es.eigenvalues()(5)) * es.eigenvectors().col(5);
      shift.segment<3>(1).setZero();
      const auto on_curve = [&](double roll) {
        Vec6 d = Vec6::Zero();
        d(0) = roll;
        const Vec6 h = prior.quadratic.residual(d);
        for (int a : prior.quadratic.axes) d(a) = -h(a);  // h = d - f(d) with d(a) = 0
        return d;
      };
      bad.T_mu = pose_perturb(prior.T_mu, on_curve(shift(0)));
      std::vector<Vec6> seen;
      for (int k = -200; k <= 200; ++k) {
        seen.push_back(pose_error(bad.T_mu, pose_perturb(prior.T_mu, on_curve(k * 0.02 * prior.sigma(0)))));
      }
      calib::CalibOptions co;
      co.min_quadratic_residual_fraction = 0.0;
      co.quadratic_axes = prior.quadratic.axes;
      const QuadraticWingTerms refit = calib::identify_quadratic_terms(seen, co, prior.covariance(), Vec6::Zero());
      ASSERT_EQ(refit.axes, prior.quadratic.axes);
      bad.quadratic.coeffs = refit.coeffs;
      bad.quadratic.scale = refit.scale;
    }
    const auto est = run_filter_on(bad, data.imu, data.vision, Mode::kFull, with_direction);
    const Errors late = evaluate(flight, est, 5.0);
    std::printf("perturbed %s prior: roll RMSE after 5 s %.4f deg, z RMSE %.2f mm\n",
                correlated ? "correlated" : "diagonal", late.roll_rmse * kDeg, late.z_rmse * 1e3);
    EXPECT_LT(late.roll_rmse * kDeg, 0.1);
    EXPECT_LT(late.z_rmse, prior.sigma(5) / 2.0);
  }
}

TEST_F(Fixture, MergesOffsetImuStreamsAndLateMeasurementsExactly) {
  cfg.rig2_offset_ns = 4000000;  // rig-2 samples 4 ms after rig 1
  cfg.duration_s = 6.0;
  const auto data = testing::make_data(flight, cfg);
  opt.mode = Mode::kFull;
  // On time: each measurement right after the IMU samples up to its stamp. Late: 80 ms later.
  auto run = [&](int64_t latency_ns, RelativeEkf& ekf) {
    size_t j = 0;
    for (const auto& s : data.imu) {
      while (j < data.vision.size() && data.vision[j].t_ns + latency_ns < s.t_ns) ekf.add_measurement(data.vision[j++]);
      ekf.add_imu(s);
    }
    ekf.flush();
    while (j < data.vision.size()) ekf.add_measurement(data.vision[j++]);
  };
  RelativeEkf a(prior, opt), b(prior, opt);
  run(0, a);
  run(80000000, b);
  EXPECT_GT(b.diagnostics().replays, 50u);
  EXPECT_EQ(a.diagnostics().vision_applied, b.diagnostics().vision_applied);
  EXPECT_LT(a.state().boxminus(b.state()).norm(), 1e-9);
  const int64_t t_img = data.vision.back().t_ns;
  const auto ea = a.estimate_at(t_img), eb = b.estimate_at(t_img);
  ASSERT_TRUE(ea && eb);
  EXPECT_LT(pose_error(ea->T_i1_i2, eb->T_i1_i2).norm(), 1e-9);
  EXPECT_LT(pose_error(ea->T_i1_i2, flight.T_i1_i2(t_img * 1e-9)).head<3>().norm(), 5e-3);
  EXPECT_EQ(a.diagnostics().imu_rejected(), 0u);
}

TEST_F(Fixture, RejectsBadImuSamplesWithoutPoisoningTheState) {
  cfg.duration_s = 10.0;
  auto data = testing::make_data(flight, cfg);
  std::vector<ImuSample> imu;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  int n_nan = 0, n_sat = 0, n_dup = 0, n_ooo = 0, n_jump = 0;
  for (size_t k = 0; k < data.imu.size(); ++k) {
    const ImuSample& s = data.imu[k];
    const double t = s.t_ns * 1e-9;
    if (s.rig == RigId::kRig2 && t > 5.0 && t < 6.0) continue;  // IMU 2 silent for 1 s
    imu.push_back(s);
    if (k % 97 == 0) { ImuSample b = s; b.t_ns += 1000; b.omega.x() = nan; imu.push_back(b); ++n_nan; }
    if (k % 89 == 0) { ImuSample b = s; b.t_ns += 2000; b.specific_force.z() = 1e4; imu.push_back(b); ++n_sat; }
    if (k % 83 == 0) { imu.push_back(s); ++n_dup; }
    if (k % 79 == 0 && k > 4) { ImuSample b = s; b.t_ns -= 15000000; imu.push_back(b); ++n_ooo; }
    if (k == 700) { ImuSample b = s; b.t_ns += 5000000000LL; imu.push_back(b); ++n_jump; }
  }
  opt.mode = Mode::kImuPrior;
  RelativeEkf ekf(prior, opt);
  std::vector<Estimate> est;
  ekf.set_output([&est](const Estimate& e) { est.push_back(e); });
  for (const auto& s : imu) ekf.add_imu(s);  // in the given (corrupted) arrival order
  ekf.flush();
  const Diagnostics d = ekf.diagnostics();
  EXPECT_EQ(d.imu_rejected_nonfinite, static_cast<uint64_t>(n_nan));
  EXPECT_EQ(d.imu_rejected_saturated, static_cast<uint64_t>(n_sat));
  EXPECT_EQ(d.imu_rejected_duplicate, static_cast<uint64_t>(n_dup));
  EXPECT_EQ(d.imu_rejected_out_of_order + d.imu_rejected_late, static_cast<uint64_t>(n_ooo));
  EXPECT_EQ(d.imu_rejected_time_jump, static_cast<uint64_t>(n_jump));
  EXPECT_EQ(d.imu2_silent_events, 1u);
  EXPECT_EQ(d.resets(), 0u);
  bool degraded_seen = false;
  for (const auto& e : est) {
    ASSERT_TRUE(e.T_i1_i2.p.allFinite() && e.covariance.allFinite());
    const double t = e.t_ns * 1e-9;
    if (t > 5.3 && t < 5.9) {
      EXPECT_FALSE(e.sources & kSourceImu2 && t > 5.6);
      degraded_seen |= e.health.status == HealthStatus::kDegraded;
    }
  }
  EXPECT_TRUE(degraded_seen);
  // Outside the IMU-2 outage (where roll rests on one gyro and the prior) accuracy is unaffected.
  std::vector<Estimate> outside;
  for (const auto& e : est) if (e.t_ns < 5000000000LL || e.t_ns > 7000000000LL) outside.push_back(e);
  const Errors err = evaluate(flight, outside, 2.0);
  EXPECT_LT(err.roll_rmse * kDeg, 0.15);
  EXPECT_FALSE(d.last_message.empty());
}

TEST_F(Fixture, GatesOutlierVisionMeasurements) {
  cfg.duration_s = 8.0;
  auto data = testing::make_data(flight, cfg);
  int outliers = 0;
  for (size_t k = 10; k < data.vision.size(); k += 7) {
    auto& m = data.vision[k];
    m.T_i1_i2 = m.T_i1_i2_vision = pose_perturb(m.T_i1_i2, (Vec6() << 0.15, 0, 0.05, 0, 0, 0.3).finished());
    ++outliers;
  }
  RelativePoseMeasurement broken = data.vision[3];
  broken.covariance(0, 0) = -1.0;
  data.vision.push_back(broken);
  Diagnostics d;
  const auto est = run_filter_on(prior, data.imu, data.vision, Mode::kFull, opt, &d);
  EXPECT_GE(d.vision_rejected_nis, static_cast<uint64_t>(outliers));
  EXPECT_LE(d.vision_rejected_nis, static_cast<uint64_t>(outliers) + 2);  // chi^2 99.9 % gate: rare true rejects
  EXPECT_EQ(d.meas_rejected_invalid, 1u);
  EXPECT_EQ(d.resets(), 0u);
  EXPECT_LT(evaluate(flight, est, 2.0).roll_rmse * kDeg, 0.1);
}

TEST_F(Fixture, PersistentOutliersResetToThePrior) {
  cfg.duration_s = 4.0;
  auto data = testing::make_data(flight, cfg);
  for (size_t k = 20; k < 30; ++k) {
    auto& m = data.vision[k];
    m.T_i1_i2 = m.T_i1_i2_vision = pose_perturb(m.T_i1_i2, Vec6::Constant(0.2));
  }
  opt.max_consecutive_nis_rejects = 5;
  Diagnostics d;
  const auto est = run_filter_on(prior, data.imu, data.vision, Mode::kFull, opt, &d);
  EXPECT_GE(d.resets_divergence, 1u);
  bool reset_seen = false;
  for (const auto& e : est) reset_seen |= e.health.status == HealthStatus::kReset && e.health.resets >= 1;
  EXPECT_TRUE(reset_seen);
}

TEST_F(Fixture, RequestedResetRestartsFromThePriorAndIsCounted) {
  cfg.duration_s = 4.0;
  const auto data = testing::make_data(flight, cfg);
  for (Mode mode : {Mode::kImuPrior, Mode::kFixed}) {
    RelativeEkfOptions o = opt;
    o.mode = mode;
    RelativeEkf ekf(prior, o);
    std::vector<Estimate> est;
    ekf.set_output([&](const Estimate& e) { est.push_back(e); });
    const size_t half = data.imu.size() / 2;
    for (size_t i = 0; i < half; ++i) ekf.add_imu(data.imu[i]);
    const size_t before = est.size();
    ASSERT_GT(before, 0u);
    ekf.reset("operator request");
    EXPECT_EQ(ekf.diagnostics().resets_requested, 1u);
    EXPECT_EQ(ekf.diagnostics().resets(), 1u);
    for (size_t i = half; i < data.imu.size(); ++i) ekf.add_imu(data.imu[i]);
    ekf.flush();
    ASSERT_GT(est.size(), before + 10);
    // The first estimate after the reset says so, starts from the prior's covariance, counts it.
    const Estimate& first = est[before];
    EXPECT_EQ(first.health.status, HealthStatus::kReset) << to_string(mode);
    EXPECT_EQ(first.health.resets, 1u);
    if (mode == Mode::kImuPrior) {
      EXPECT_NEAR(first.health.max_sigma_rot_rad, prior.sigma.head<3>().maxCoeff(), 0.5 * prior.sigma.head<3>().maxCoeff());
    }
    EXPECT_NE(est[before + 1].health.status, HealthStatus::kReset) << "only one estimate says RESET";
    EXPECT_NE(ekf.diagnostics().last_message.find("operator request"), std::string::npos);
  }
}

TEST_F(Fixture, ClockJumpOfBothStreamsResynchronises) {
  cfg.duration_s = 6.0;
  auto data = testing::make_data(flight, cfg);
  for (auto& s : data.imu) if (s.t_ns > 3500000000LL) s.t_ns += 10000000000LL;  // +10 s from t = 3.5 s
  Diagnostics d;
  const auto est = run_filter_on(prior, data.imu, {}, Mode::kImuPrior, opt, &d);
  EXPECT_EQ(d.imu_resyncs, 1u);
  EXPECT_EQ(d.resets_resync, 1u);
  EXPECT_EQ(d.imu_rejected_time_jump, static_cast<uint64_t>(opt.resync_samples - 1));
  ASSERT_FALSE(est.empty());
  EXPECT_GT(est.back().t_ns, 13000000000LL);
  EXPECT_TRUE(est.back().T_i1_i2.p.allFinite());
}

TEST_F(Fixture, ModesFixedAndVisualPrior) {
  cfg.duration_s = 2.0;
  const auto data = testing::make_data(flight, cfg);
  const auto fixed = run_filter_on(prior, data.imu, data.vision, Mode::kFixed, opt);
  ASSERT_FALSE(fixed.empty());
  for (const auto& e : fixed) {
    EXPECT_LT(pose_error(prior.T_mu, e.T_i1_i2).norm(), 1e-12);
    EXPECT_EQ(e.sources, kSourcePrior);
  }
  Diagnostics d;
  const auto vis = run_filter_on(prior, data.imu, data.vision, Mode::kVisualPrior, opt, &d);
  ASSERT_EQ(vis.size(), data.vision.size());
  EXPECT_LT(pose_error(vis.back().T_i1_i2, data.vision.back().T_i1_i2).norm(), 1e-12);
  EXPECT_EQ(vis.back().sources, kSourcePrior | kSourceVision);
  Diagnostics di;
  run_filter_on(prior, data.imu, data.vision, Mode::kImuPrior, opt, &di);
  EXPECT_EQ(di.meas_ignored_mode, data.vision.size());
  EXPECT_GT(di.prior_applied, 30u);
  // Full mode: prior substitutes from the vision stage are not applied on top of the filter's prior.
  auto subst = data.vision;
  for (auto& m : subst) { m.from_vision = false; m.T_i1_i2 = prior.T_mu; m.covariance = prior.covariance(); }
  Diagnostics df;
  run_filter_on(prior, data.imu, subst, Mode::kFull, opt, &df);
  EXPECT_EQ(df.meas_ignored_mode, subst.size());
  EXPECT_EQ(df.prior_applied, di.prior_applied);
}

TEST_F(Fixture, VisualPriorHoldsTheLastVisionMeasurementOverAPairWithout) {
  cfg.duration_s = 2.0;
  const auto data = testing::make_data(flight, cfg);
  ASSERT_GE(data.vision.size(), 6u);
  auto meas = data.vision;
  const auto fallback = [&](RelativePoseMeasurement& m) {
    m.from_vision = false;
    m.T_i1_i2 = prior.T_mu;
    m.covariance = prior.covariance();
  };
  fallback(meas[3]);  // one failed pair right after a good one: held
  const int64_t dt = meas[3].t_ns - meas[2].t_ns;
  ASSERT_LT(dt, static_cast<int64_t>(opt.visual_hold_s * 1e9));
  Diagnostics d;
  const auto est = run_filter_on(prior, data.imu, meas, Mode::kVisualPrior, opt, &d);
  ASSERT_EQ(est.size(), meas.size());
  EXPECT_EQ(d.vision_held, 1u);
  EXPECT_LT(pose_error(est[3].T_i1_i2, meas[2].T_i1_i2).norm(), 1e-12);
  const Mat6 grown = meas[2].covariance + (dt / (opt.visual_hold_s * 1e9)) * prior.covariance();
  EXPECT_LT((est[3].covariance - grown).norm(), 1e-9 * grown.norm());
  EXPECT_EQ(est[3].sources, kSourcePrior);  // no vision in this pair
  // Beyond the hold, and with the hold off, the prior.
  RelativeEkfOptions off = opt;
  off.visual_hold_s = 0.0;
  const auto est_off = run_filter_on(prior, data.imu, meas, Mode::kVisualPrior, off);
  EXPECT_LT(pose_error(est_off[3].T_i1_i2, prior.T_mu).norm(), 1e-12);
  RelativeEkfOptions short_hold = opt;
  short_hold.visual_hold_s = 0.5 * dt * 1e-9;
  const auto est_short = run_filter_on(prior, data.imu, meas, Mode::kVisualPrior, short_hold);
  EXPECT_LT(pose_error(est_short[3].T_i1_i2, prior.T_mu).norm(), 1e-12);
}

TEST(RelativeEkfOptions, LoadsTheBringupDefaultsAndRejectsTypos) {
  const std::string path = std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/filter.yaml";
  const RelativeEkfOptions o = RelativeEkfOptions::load(path);
  const RelativeEkfOptions d;
  EXPECT_EQ(o.mode, d.mode);
  EXPECT_DOUBLE_EQ(o.omega_random_walk, d.omega_random_walk);
  EXPECT_DOUBLE_EQ(o.prior_rate_hz, d.prior_rate_hz);
  EXPECT_EQ(o.omega_common_mode, d.omega_common_mode);
  EXPECT_DOUBLE_EQ(o.omega_common_random_walk, d.omega_common_random_walk);
  EXPECT_EQ(o.omega_rel_random_walk, d.omega_rel_random_walk);
  const std::string bad = ::testing::TempDir() + "/filter_bad.yaml";
  std::ofstream(bad) << "mode: full\nprocess_noise: {omega_randomwalk: 1.0}\n";
  EXPECT_THROW(RelativeEkfOptions::load(bad), ConfigError);
  std::ofstream(bad) << "mode: imu\n";
  EXPECT_THROW(RelativeEkfOptions::load(bad), ConfigError);
}

TEST(RelativeEkfOptions, TheRateModelIsSwitchedAndItsFlexRateCheckedPerAxis) {
  const std::string path = ::testing::TempDir() + "/filter_rates.yaml";
  std::ofstream(path) << "process_noise: {omega_model: independent}\n";
  EXPECT_FALSE(RelativeEkfOptions::load(path).omega_common_mode);
  std::ofstream(path) << "process_noise: {omega_model: common_mode, omega_rel_random_walk: [0.2, 0.01, 0]}\n";
  const RelativeEkfOptions o = RelativeEkfOptions::load(path);
  EXPECT_TRUE(o.omega_common_mode);
  EXPECT_EQ(o.omega_rel_random_walk, Vec3(0.2, 0.01, 0.0));
  for (const char* bad : {"process_noise: {omega_model: shared}\n", "process_noise: {omega_rel_random_walk: [0.2, 0.01]}\n",
                          "process_noise: {omega_rel_random_walk: [0.2, -0.01, 0.01]}\n",
                          "process_noise: {omega_common_random_walk: 0}\n"}) {
    std::ofstream(path) << bad;
    EXPECT_THROW(RelativeEkfOptions::load(path), ConfigError) << bad;
  }
}

TEST(RelativeEkfOptions, AnOverlayChangesOnlyItsKeysAndNoiseScaleScalesTheImuFigures) {
  const std::string dir = ::testing::TempDir();
  std::ofstream(dir + "/filter_base.yaml") << "mode: imu_prior\nbias: {estimate: true}\nimu: {gyro_noise_density: 2.0e-4}\n";
  const RelativeEkfOptions base = RelativeEkfOptions::load(dir + "/filter_base.yaml");
  std::ofstream(dir + "/filter_overlay.yaml") << "imu: {noise_scale: 3, rate_hz: 100}\n";
  const RelativeEkfOptions o = base.overlay(dir + "/filter_overlay.yaml");
  EXPECT_EQ(o.mode, Mode::kImuPrior);                                   // inherited, not reset to the default
  EXPECT_EQ(o.bias_estimation, RelativeEkfOptions::BiasEstimation::kOn);
  EXPECT_DOUBLE_EQ(o.imu_rate_hz, 100.0);
  EXPECT_DOUBLE_EQ(o.gyro_noise_density, 3 * 2.0e-4);                   // the inherited density, scaled
  EXPECT_DOUBLE_EQ(o.accel_noise_density, 3 * base.accel_noise_density);
  EXPECT_DOUBLE_EQ(o.gyro_bias_random_walk, 3 * base.gyro_bias_random_walk);
  EXPECT_DOUBLE_EQ(o.accel_bias_random_walk, 3 * base.accel_bias_random_walk);
  EXPECT_DOUBLE_EQ(o.omega_random_walk, base.omega_random_walk);        // process noise is the wing's, not the IMU's
  std::ofstream(dir + "/filter_overlay.yaml") << "imu: {noise_scal: 3}\n";
  EXPECT_THROW(base.overlay(dir + "/filter_overlay.yaml"), ConfigError);
  std::ofstream(dir + "/filter_overlay.yaml") << "imu: {noise_scale: 0}\n";
  EXPECT_THROW(base.overlay(dir + "/filter_overlay.yaml"), ConfigError);
}

}  // namespace
}  // namespace flexstereo::filter
