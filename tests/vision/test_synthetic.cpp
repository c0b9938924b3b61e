// End-to-end checks of the vision stage on rendered synthetic scenes with known truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "synthetic_scene.hpp"
#include "test_helpers.hpp"

namespace flexstereo::vision::test {
namespace {

std::string to_str(const Vec3& v) {
  char b[128];
  std::snprintf(b, sizeof b, "(%.2f %.2f %.2f)", v.x(), v.y(), v.z());
  return b;
}

Pose sample_truth(const BaselinePrior& prior, std::mt19937& rng, double scale = 1.0) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec6 d;
  for (int i = 0; i < 6; ++i) d(i) = scale * prior.sigma(i) * n(rng);
  return pose_perturb(prior.T_mu, d);
}

TEST(VisionSynthetic, RecoversRotationAndDirection) {
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  std::mt19937 rng(1);
  for (SolverType solver : {SolverType::kOpenGv, SolverType::kOpenCv}) {
    VisionRelativePose stage(seeded_options(solver), rig, prior);
    std::vector<double> rot_err, dir_err, roll_err;
    for (int trial = 0; trial < 6; ++trial) {
      const SyntheticScene scene = make_scene(rig.cam1, 100 + trial);
      const RenderedPair pair = render_pair(scene, rig, sample_truth(prior, rng), 1.5, rng);
      const VisionResult r = stage.process(pair.left, pair.right, trial);
      ASSERT_TRUE(r.has_solution) << r.message;
      rot_err.push_back(rad2deg(rotation_error_rad(pair.T_c1_c2.q, r.q_c1_c2)));
      // Roll (about rig x, nearly the optical axis) is what vision adds to the prior.
      const Quat q_i1_i2 = rig.T_i1_i2(Pose(r.q_c1_c2, r.t_dir_c1_c2)).q;
      roll_err.push_back(std::abs(rad2deg(log_so3(pair.T_i1_i2.q.conjugate() * q_i1_i2).x())));
      dir_err.push_back(rad2deg(std::acos(std::clamp(pair.T_c1_c2.p.normalized().dot(r.t_dir_c1_c2), -1.0, 1.0))));
      const Vec3 e = log_so3(r.q_c1_c2.conjugate() * pair.T_c1_c2.q);
      const double nees = e.transpose() * r.Sigma_cam.topLeftCorner<3, 3>().inverse() * e;
      std::printf("   err %s mdeg, sigma %s mdeg, res %.2e nees %.2f\n",
                  to_str(Vec3(rad2deg(1) * 1e3 * e)).c_str(),
                  to_str(Vec3(rad2deg(1) * 1e3 * r.Sigma_cam.diagonal().head<3>().cwiseSqrt())).c_str(),
                  r.residual_sigma_rad, nees);
      std::printf("   parallax %.2e rad = %.1f residual sigmas\n", r.parallax_rad, r.parallax_rad / r.residual_sigma_rad);
      std::printf("[%s] trial %d: %s feats %d/%d matches %d (band -%d) inliers %d rot %.4f deg dir %.3f deg "
                  "t=%.1f/%.1f/%.1f/%.1f ms\n",
                  to_string(solver), trial, to_string(r.status), r.num_features1, r.num_features2, r.num_matches,
                  r.num_band_rejected, r.num_inliers, rot_err.back(), dir_err.back(), r.timings.detect_ms,
                  r.timings.match_ms, r.timings.ransac_ms, r.timings.refine_ms);
    }
    std::sort(rot_err.begin(), rot_err.end());
    std::sort(dir_err.begin(), dir_err.end());
    std::sort(roll_err.begin(), roll_err.end());
    std::printf("[%s] median rotation error %.4f deg (roll %.4f deg), direction error %.3f deg\n",
                to_string(solver), rot_err[rot_err.size() / 2], roll_err[roll_err.size() / 2],
                dir_err[dir_err.size() / 2]);
    EXPECT_LT(rot_err[rot_err.size() / 2], 0.3);
    EXPECT_LT(roll_err[roll_err.size() / 2], 0.06);
    EXPECT_LT(dir_err[dir_err.size() / 2], 2.0);
  }
}

}  // namespace
}  // namespace flexstereo::vision::test

namespace flexstereo::vision::test {
namespace {

// Covariance calibration: normalised estimation errors of the 5-DOF camera solution over many rendered
// pairs must look like chi^2 draws (mean = DOF). Also reported per block.
TEST(VisionSynthetic, CovarianceIsCalibrated) {
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  VisionOptions o = seeded_options();
  o.gate_k = 50.0;  // the gate is not under test here
  o.prior_band_k = 50.0;
  // Image-error excess over the Gaussian model depends on the renderer: with subpixel (LK)
  // correspondences 1.0 calibrates this one (exact homographies, sharp texture); flexstereo_sim needs the
  // default 4.5 (see docs/vision.md).
  o.covariance_inflation = 1.0;
  VisionRelativePose stage(o, rig, prior);
  std::mt19937 rng(7);
  std::vector<double> nees_rot, nees_dir, nees_all;
  for (int trial = 0; trial < 30; ++trial) {
    const SyntheticScene scene = make_scene(rig.cam1, 1000 + trial);
    const RenderedPair pair = render_pair(scene, rig, sample_truth(prior, rng), 1.5, rng);
    const VisionResult r = stage.process(pair.left, pair.right, trial);
    if (!r.has_solution) continue;
    Vec5 x;
    x.head<3>() = log_so3(r.q_c1_c2.conjugate() * pair.T_c1_c2.q);
    x.tail<2>() = tangent_basis(r.t_dir_c1_c2).transpose() * pair.T_c1_c2.p.normalized();
    nees_rot.push_back(x.head<3>().transpose() * r.Sigma_cam.topLeftCorner<3, 3>().inverse() * x.head<3>());
    nees_dir.push_back(x.tail<2>().transpose() * r.Sigma_cam.bottomRightCorner<2, 2>().inverse() * x.tail<2>());
    nees_all.push_back(x.transpose() * r.Sigma_cam.inverse() * x);
    std::printf("  trial %d: inliers %d nees rot %.2f dir %.2f\n", trial, r.num_inliers, nees_rot.back(), nees_dir.back());
  }
  ASSERT_GE(nees_all.size(), 27u);
  auto mean = [](const std::vector<double>& v) { double s = 0; for (double x : v) s += x; return s / v.size(); };
  auto med = [](std::vector<double> v) { std::sort(v.begin(), v.end()); return v[v.size() / 2]; };
  std::printf("NEES over %zu pairs: rotation mean %.2f (median %.2f, chi2_3 median 2.37), direction mean %.2f "
              "(median %.2f, chi2_2 median 1.39), all mean %.2f (median %.2f, chi2_5 median 4.35)\n",
              nees_all.size(), mean(nees_rot), med(nees_rot), mean(nees_dir), med(nees_dir), mean(nees_all),
              med(nees_all));
  // Medians are robust to the odd bad frame; bounds: within a factor ~2 of the chi^2 medians.
  EXPECT_GT(med(nees_all), 4.35 / 2.0);
  EXPECT_LT(med(nees_all), 4.35 * 2.0);
  EXPECT_GT(med(nees_rot), 2.37 / 2.0);
  EXPECT_LT(med(nees_rot), 2.37 * 2.0);
}

}  // namespace
}  // namespace flexstereo::vision::test

namespace flexstereo::vision::test {
namespace {

double o_parallax_ratio() { return VisionOptions{}.min_parallax_ratio; }

void expect_prior_substituted(const VisionResult& r, const BaselinePrior& prior) {
  EXPECT_FALSE(r.measurement.from_vision);
  EXPECT_EQ(r.measurement.status, r.status);
  EXPECT_LT(pose_error(prior.T_mu, r.measurement.T_i1_i2).norm(), 1e-15);
  EXPECT_LT((r.measurement.covariance - prior.covariance()).norm(), 1e-18);
}

TEST(VisionSynthetic, SeedMakesRunsReproducible) {
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  std::mt19937 rng(3);
  const RenderedPair pair = render_pair(make_scene(rig.cam1, 11), rig, prior.T_mu, 1.5, rng);
  VisionRelativePose a(seeded_options(), rig, prior), b(seeded_options(), rig, prior);
  const VisionResult ra = a.process(pair.left, pair.right), rb = b.process(pair.left, pair.right);
  ASSERT_TRUE(ra.has_solution);
  EXPECT_EQ(ra.num_inliers, rb.num_inliers);
  EXPECT_EQ(ra.q_c1_c2.coeffs(), rb.q_c1_c2.coeffs());
}

TEST(VisionSynthetic, FeaturePoorSkyIsReportedAndPriorSubstituted) {
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  VisionRelativePose stage(seeded_options(), rig, prior);
  std::mt19937 rng(5);
  // Uniform sky with sensor noise only: FAST finds next to nothing repeatable.
  SyntheticScene sky;
  sky.texture = cv::Mat(64, 64, CV_8U, cv::Scalar(190));
  TexturedPlane bg;
  bg.u_c1 = Vec3(10, 0, 0);
  bg.v_c1 = Vec3(0, 10, 0);
  bg.origin_c1 = Vec3(-320, -320, 1e4);
  bg.infinite = true;
  bg.roi = cv::Rect(0, 0, 64, 64);
  sky.planes.push_back(bg);
  const RenderedPair pair = render_pair(sky, rig, prior.T_mu, 1.0, rng);
  const VisionResult r = stage.process(pair.left, pair.right, 9);
  EXPECT_EQ(r.status, VisionStatus::kFeaturePoor) << to_string(r.status) << ": " << r.message;
  expect_prior_substituted(r, prior);
}

TEST(VisionSynthetic, PointsAtInfinityGiveRotationOnly) {
  // Only a textured plane 50 km away: parallax 3 m / 50 km ~ 0.03 px, the translation direction is
  // unobservable. Rotation is fine: it is published alone, the direction with no information.
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  VisionOptions o = seeded_options();
  VisionRelativePose stage(o, rig, prior);
  std::mt19937 rng(6);
  SyntheticScene scene = make_scene(rig.cam1, 21, 0, 40, 200, 5e4);
  const RenderedPair pair = render_pair(scene, rig, prior.T_mu, 1.5, rng);
  const VisionResult r = stage.process(pair.left, pair.right);
  std::printf("at infinity: %s (%s), inliers %d\n", to_string(r.status), r.direction_message.c_str(), r.num_inliers);
  EXPECT_EQ(r.status, VisionStatus::kAccepted) << r.message;
  ASSERT_TRUE(r.has_solution);
  EXPECT_TRUE(r.rotation_only);
  EXPECT_LT(rad2deg(rotation_error_rad(pair.T_c1_c2.q, r.q_c1_c2)), 0.1);
  EXPECT_LT(r.parallax_rad, o_parallax_ratio() * r.residual_sigma_rad);
  // No direction information: the direction block is the flag value, uncorrelated with the rotation.
  const double v = o.rotation_only_direction_sigma_rad * o.rotation_only_direction_sigma_rad;
  EXPECT_DOUBLE_EQ(r.Sigma_cam(3, 3), v);
  EXPECT_DOUBLE_EQ(r.Sigma_cam(4, 4), v);
  EXPECT_EQ((r.Sigma_cam.topRightCorner<3, 2>().norm()), 0.0);
  // The fused position stays near the prior's. It moves by a fraction of its sigma that depends on the
  // RANSAC draw: under 5 % with gcc, up to 17 % (y, 0.53 mm) and 8 % (z, 4.0 mm) with clang, for a
  // rotation only 0.005 deg from the prior's. The direction's flag sigma is not the cause (10 rad gives
  // the same pull); docs/vision.md, known limitations.
  const Vec6 d = pose_error(prior.T_mu, r.measurement.T_i1_i2);
  for (int k = 3; k < 6; ++k) EXPECT_LT(std::abs(d(k)), 0.25 * prior.sigma(k)) << k << ": " << d.transpose();

  o.rotation_only = false;  // the all-or-nothing behaviour: degenerate, prior substituted
  const VisionResult r2 = VisionRelativePose(o, rig, prior).process(pair.left, pair.right);
  EXPECT_EQ(r2.status, VisionStatus::kDegenerate) << r2.message;
  expect_prior_substituted(r2, prior);
}

TEST(VisionSynthetic, UnrelatedRightImageIsRejected) {
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  VisionRelativePose stage(seeded_options(), rig, prior);
  std::mt19937 rng(8);
  const RenderedPair a = render_pair(make_scene(rig.cam1, 31), rig, prior.T_mu, 1.5, rng);
  const RenderedPair b = render_pair(make_scene(rig.cam1, 42), rig, prior.T_mu, 1.5, rng);
  const VisionResult r = stage.process(a.left, b.right);
  std::printf("unrelated pair: %s (%s) matches %d inliers %d\n", to_string(r.status), r.message.c_str(),
              r.num_matches, r.num_inliers);
  EXPECT_NE(r.status, VisionStatus::kAccepted);
  expect_prior_substituted(r, prior);
}

TEST(VisionSynthetic, DeviationBeyondKSigmaIsGated) {
  // A true roll of 4 prior sigmas: vision measures it correctly, the paper's gate (k = 2) throws it away.
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  VisionOptions o = seeded_options();
  o.gate_k = 2.0;
  o.gate_max_dropped_rotation_axes = 0;  // all or nothing (one axis left to the prior: the next test)
  o.prior_band = false;  // with the band on, the same frame may already fail earlier (also not accepted)
  VisionRelativePose stage(o, rig, prior);
  std::mt19937 rng(9);
  const Pose T_true = pose_perturb(prior.T_mu, (Vec6() << 4.0 * prior.sigma(0), 0, 0, 0, 0, 0).finished());
  const RenderedPair pair = render_pair(make_scene(rig.cam1, 51), rig, T_true, 1.5, rng);
  const VisionResult r = stage.process(pair.left, pair.right);
  ASSERT_TRUE(r.has_solution) << r.message;
  EXPECT_NEAR(r.delta_v(0), 4.0 * prior.sigma(0), 0.2 * prior.sigma(0));
  EXPECT_EQ(r.status, VisionStatus::kRejectedGate) << r.message;
  EXPECT_GT(r.measurement.gate_ratio(0), o.gate_k * o.gate_k);
  expect_prior_substituted(r, prior);
  // The same deviation at 1 sigma is accepted and pulls the fused roll towards the truth.
  const Pose T_in = pose_perturb(prior.T_mu, (Vec6() << 1.0 * prior.sigma(0), 0, 0, 0, 0, 0).finished());
  const RenderedPair p2 = render_pair(make_scene(rig.cam1, 51), rig, T_in, 1.5, rng);
  const VisionResult r2 = stage.process(p2.left, p2.right);
  ASSERT_EQ(r2.status, VisionStatus::kAccepted) << r2.message;
  EXPECT_TRUE(r2.measurement.from_vision);
  const Vec6 d = pose_error(prior.T_mu, r2.measurement.T_i1_i2);
  EXPECT_NEAR(d(0), prior.sigma(0), 0.1 * prior.sigma(0));
  EXPECT_LT(r2.measurement.covariance(0, 0), 0.01 * prior.covariance()(0, 0));  // roll well observed
}

TEST(VisionSynthetic, OneAxisBeyondItsGateIsLeftToThePrior) {
  // The same 4-sigma roll with gate.max_dropped_rotation_axes 1: the pair still measures pitch and yaw
  // (rotation only), roll stays the prior's in the fused measurement, and the raw solution (the full
  // filter's) keeps it.
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  VisionOptions o = seeded_options();
  o.gate_k = 2.0;
  o.prior_band = false;
  VisionRelativePose stage(o, rig, prior);
  std::mt19937 rng(9);
  const Pose T_true = pose_perturb(prior.T_mu, (Vec6() << 4.0 * prior.sigma(0), 0, 0, 0, 0, 0).finished());
  const RenderedPair pair = render_pair(make_scene(rig.cam1, 51), rig, T_true, 1.5, rng);
  const VisionResult r = stage.process(pair.left, pair.right);
  ASSERT_EQ(r.status, VisionStatus::kAccepted) << r.message;
  EXPECT_EQ(r.dropped_rotation_axes, 1);  // roll only
  EXPECT_TRUE(r.rotation_only);            // the direction's gate needs the dropped axis: left out too
  EXPECT_TRUE(r.measurement.from_vision);
  const Vec6 d = pose_error(prior.T_mu, r.measurement.T_i1_i2);
  EXPECT_LT(std::abs(d(0)), 0.05 * prior.sigma(0));                                   // roll: the prior's
  EXPECT_NEAR(r.measurement.covariance(0, 0), prior.covariance()(0, 0), 0.05 * prior.covariance()(0, 0));
  EXPECT_LT(r.measurement.covariance(1, 1), prior.covariance()(1, 1));                 // pitch: measured
  const Vec6 d_raw = pose_error(prior.T_mu, r.measurement.T_i1_i2_vision);
  EXPECT_NEAR(d_raw(0), 4.0 * prior.sigma(0), 0.2 * prior.sigma(0));                   // raw: the true roll
  EXPECT_LT(r.measurement.covariance_vision(0, 0), 0.01 * prior.covariance()(0, 0));
  // Two axes beyond their gates: the pair is rejected.
  const Pose T_two = pose_perturb(prior.T_mu, (Vec6() << 4.0 * prior.sigma(0), 6.0 * prior.sigma(1), 0, 0, 0, 0).finished());
  const RenderedPair p2 = render_pair(make_scene(rig.cam1, 51), rig, T_two, 1.5, rng);
  const VisionResult r2 = stage.process(p2.left, p2.right);
  std::printf("two axes: %s, dropped %d, gate ratios %.1f %.1f %.1f\n", to_string(r2.status), r2.dropped_rotation_axes,
              r2.measurement.gate_ratio(0), r2.measurement.gate_ratio(1), r2.measurement.gate_ratio(2));
  EXPECT_EQ(r2.status, VisionStatus::kRejectedGate) << r2.message;
}

TEST(VisionSynthetic, AGustierDayWidensTheGateWithinAFewPairs) {
  // The wing held at 8 calm-day sigmas of roll, pairs at 20 Hz: beyond the prior's band (the first pair
  // is matched without the prior) and its gate (refused), until the day-matched prior has caught up.
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  VisionOptions o = seeded_options();
  o.gate_max_dropped_rotation_axes = 0;  // a refused pair, not one with its roll left to the prior
  VisionRelativePose stage(o, rig, prior);
  const Pose T_true = pose_perturb(prior.T_mu, (Vec6() << 8.0 * prior.sigma(0), 0, 0, 0, 0, 0).finished());
  std::mt19937 rng(10);
  int first_accepted = -1;
  bool any_prior_free = false;  // some pair's band held too few matches (at 8 sigma, the band's edge)
  for (int i = 0; i < 10 && first_accepted < 0; ++i) {
    const RenderedPair pair = render_pair(make_scene(rig.cam1, 52 + i), rig, T_true, 1.5, rng);
    const VisionResult r = stage.process(pair.left, pair.right, 1'000'000'000LL + i * 50'000'000LL);
    std::printf("pair %d: %s, prior-free matching %d, alpha %.2f, roll deviation %.2f sigma\n", i, to_string(r.status),
                r.prior_free_matching, r.prior_scale, r.delta_v(0) / prior.sigma(0));
    any_prior_free = any_prior_free || r.prior_free_matching;
    if (i == 0) {
      ASSERT_TRUE(r.has_solution) << r.message;
      EXPECT_EQ(r.status, VisionStatus::kRejectedGate) << r.message;
    }
    if (r.status == VisionStatus::kAccepted) {
      first_accepted = i;
      EXPECT_NEAR(pose_error(prior.T_mu, r.measurement.T_i1_i2)(0), 8.0 * prior.sigma(0), 0.5 * prior.sigma(0));
    }
  }
  // Measured: refused at alpha 1.0, accepted at the 3rd pair (alpha 5.0, 0.1 s after the first).
  EXPECT_GE(first_accepted, 1);
  EXPECT_LE(first_accepted, 4);
  EXPECT_TRUE(any_prior_free);
  EXPECT_GT(stage.day_prior().scale(), 2.0);
  // A new prior starts the day again.
  stage.set_prior(prior);
  EXPECT_DOUBLE_EQ(stage.day_prior().scale(), 1.0);
}

TEST(VisionSynthetic, SiftAndAkazeWork) {
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  std::mt19937 rng(10);
  const Pose T_true = pose_perturb(prior.T_mu, (Vec6() << 0.5 * prior.sigma(0), 0, 0, 0, 0, 0).finished());
  const RenderedPair pair = render_pair(make_scene(rig.cam1, 61), rig, T_true, 1.5, rng);
  for (FeatureType f : {FeatureType::kSift, FeatureType::kAkaze}) {
    for (MatcherType m : {MatcherType::kBruteForce, MatcherType::kFlann}) {
      VisionOptions o = seeded_options();
      o.feature = f;
      o.matcher = m;
      const VisionResult r = VisionRelativePose(o, rig, prior).process(pair.left, pair.right);
      const double err = rad2deg(rotation_error_rad(pair.T_c1_c2.q, r.q_c1_c2));
      std::printf("%s/%s: %s inliers %d rotation error %.4f deg\n", to_string(f), to_string(m), to_string(r.status),
                  r.num_inliers, err);
      EXPECT_EQ(r.status, VisionStatus::kAccepted) << r.message;
      EXPECT_LT(err, 0.3);
    }
  }
}

}  // namespace
}  // namespace flexstereo::vision::test
