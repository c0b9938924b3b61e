// Unit checks of the vision stage's pieces: options, epipolar error, camera<->rig mapping, fusion, gate.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "flexstereo/vision/guided_matching.hpp"
#include "synthetic_scene.hpp"
#include "test_helpers.hpp"

namespace flexstereo::vision::test {
namespace {

ConfigNode yaml(const std::string& text) { return ConfigNode::from_node(YAML::Load(text), "test.yaml"); }

TEST(VisionOptions, DefaultYamlLoadsAndMatchesDefaults) {
  const VisionOptions o = VisionOptions::load(std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/vision.yaml");
  const VisionOptions d;
  EXPECT_EQ(o.describe(), d.describe());
}

TEST(VisionOptions, BadValuesNameTheKey) {
  try {
    VisionOptions::from_config(yaml("ransac: {solver: magic}"));
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("ransac.solver"), std::string::npos) << e.what();
  }
  EXPECT_THROW(VisionOptions::from_config(yaml("matching: {ratio: 3.0}")), ConfigError);
  // A prior band narrower than the gate would hide deviations the gate accepts.
  EXPECT_THROW(VisionOptions::from_config(yaml("matching: {prior_band_k: 1.0}\ngate: {k: 2.0}")), ConfigError);
  const std::string path = testing::TempDir() + "/vision_typo.yaml";
  std::ofstream(path) << "vision:\n  gate: {kk: 2.0}\n";
  EXPECT_THROW(VisionOptions::load(path), ConfigError);
}

TEST(VisionGeometry, SampsonErrorIsZeroOnExactPairsAndAnAngle) {
  CameraRelativePose T;
  T.q_c1_c2 = exp_so3(Vec3(0.01, -0.2, 0.03));
  T.t_c1_c2 = Vec3(1.0, 0.02, -0.1).normalized();
  const Mat3 E = essential(T);
  const Vec3 X_c2(2.0, -1.0, 30.0);
  const Vec3 f2 = X_c2.normalized();
  const Vec3 f1 = (T.q_c1_c2 * X_c2 + T.t_c1_c2).normalized();
  EXPECT_NEAR(sampson_angular_error(E, f1, f2), 0.0, 1e-12);
  // Rotate f1 by a small angle normal to the epipolar plane: the first-order error spreads the
  // correction over both views, so |r| is eps scaled by |g1| / sqrt(|g1|^2 + |g2|^2) in (0, 1].
  const Vec3 n = T.t_c1_c2.cross(T.q_c1_c2 * f2).normalized();
  const double eps = 1e-4;
  const Vec3 f1p = (f1 + eps * n).normalized();
  const double r = std::abs(sampson_angular_error(E, f1p, f2));
  EXPECT_GT(r, 0.5 * eps);
  EXPECT_LE(r, 1.0001 * eps);
}

// The refinement's Jacobian and the epipolar band both use these derivatives; check them against
// central differences of the error itself, on a pair off its epipolar line (the e/|g|^3 term counts).
TEST(VisionGeometry, SampsonDerivativesMatchFiniteDifferences) {
  CameraRelativePose T;
  T.q_c1_c2 = exp_so3(Vec3(0.02, -0.15, 0.04));
  T.t_c1_c2 = Vec3(1.0, 0.05, -0.2).normalized();
  const Vec3 f2 = Vec3(0.1, -0.05, 1.0).normalized();
  const Vec3 f1 = (T.q_c1_c2 * (25.0 * f2) + T.t_c1_c2 + Vec3(0.0, 0.3, 0.0)).normalized();
  Mat3 dE[5];
  for (int k = 0; k < 5; ++k) dE[k] = essential_derivative(T, k);
  double d[5];
  const double r = sampson_angular_error(essential(T), dE, 5, f1, f2, d);
  EXPECT_DOUBLE_EQ(r, sampson_angular_error(essential(T), f1, f2));
  EXPECT_GT(std::abs(r), 1e-3);
  const double h = 1e-6;
  for (int k = 0; k < 5; ++k) {
    Vec5 x = Vec5::Zero();
    x(k) = h;
    const Mat3 Ep = essential(perturb(T, x)), Em = essential(perturb(T, -x));
    EXPECT_LT(((Ep - Em) / (2.0 * h) - dE[k]).norm(), 1e-8) << "dE/dx_" << k;
    const double fd = (sampson_angular_error(Ep, f1, f2) - sampson_angular_error(Em, f1, f2)) / (2.0 * h);
    EXPECT_NEAR(d[k], fd, 1e-7 * std::max(1.0, std::abs(fd))) << "dr/dx_" << k;
  }
}

TEST(VisionGeometry, PerturbationIsLocalAndKeepsUnitDirection) {
  CameraRelativePose T;
  T.t_c1_c2 = Vec3(0.3, 0.9, 0.1).normalized();
  Vec5 x;
  x << 1e-3, -2e-3, 3e-3, 4e-3, -5e-3;
  const CameraRelativePose P = perturb(T, x);
  EXPECT_NEAR(P.t_c1_c2.norm(), 1.0, 1e-12);
  EXPECT_LT((log_so3(T.q_c1_c2.conjugate() * P.q_c1_c2) - x.head<3>()).norm(), 1e-12);
  const Eigen::Matrix<double, 3, 2> B = tangent_basis(T.t_c1_c2);
  EXPECT_LT((B.transpose() * B - Eigen::Matrix2d::Identity()).norm(), 1e-12);
  EXPECT_LT((B.transpose() * T.t_c1_c2).norm(), 1e-12);
  EXPECT_LT((B.transpose() * P.t_c1_c2 - x.tail<2>()).norm(), 1e-4);  // first order
}

TEST(VisionFusion, CameraToRigRoundTripAndScale) {
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  // The prior mean mapped to camera frames and back is the prior mean: zero deviation.
  const CameraRelativePose c = prior_camera_pose(rig, prior);
  const RigVisionEstimate e = to_rig_frame(c, Mat5::Identity() * 1e-8, rig, prior.T_mu, prior.covariance(), 1e4);
  EXPECT_LT(e.delta_v.norm(), 1e-12);
  // A rolled truth: its direction and rotation come back, its scale is the prior's.
  const Pose T_true = pose_perturb(prior.T_mu, (Vec6() << 0.03, 0, 0, 0, 0, 0.05).finished());
  const Pose T_c = rig.T_c1_c2(T_true);
  CameraRelativePose ct;
  ct.q_c1_c2 = T_c.q;
  ct.t_c1_c2 = T_c.p.normalized();
  const RigVisionEstimate et = to_rig_frame(ct, Mat5::Identity() * 1e-8, rig, prior.T_mu, prior.covariance(), 1e4);
  EXPECT_LT((et.delta_v.head<3>() - Vec3(0.03, 0, 0)).norm(), 1e-9);
  EXPECT_NEAR(et.T_i1_i2.p.norm(), prior.T_mu.p.norm(), 1e-9);
  EXPECT_NEAR(et.delta_v(5), 0.05, 1e-3);  // z offset survives (direction), up to the scale convention
  // Along the baseline Sigma_v is huge: vision says nothing about scale.
  const Vec3 u = et.T_i1_i2.p.normalized();
  const double var_along = u.transpose() * et.Sigma_v.bottomRightCorner<3, 3>() * u;
  EXPECT_GT(var_along, 1e3 * prior.sigma(4) * prior.sigma(4));
}

TEST(VisionFusion, MapFusionMatchesScalarKalmanAndKeepsPriorScale) {
  const Mat6 Sc = (Vec6() << 4, 1, 1, 1, 1, 1).finished().asDiagonal();
  Mat6 Sv = Mat6::Identity();
  Sv(4, 4) = 1e12;  // unobservable axis
  Vec6 dv;
  dv << 1.0, 0.5, -0.5, 0.2, 7.0, -0.1;
  const FusionResult f = fuse_with_prior(dv, Sv, Sc, 100.0, GateMode::kInnovation);
  EXPECT_NEAR(f.delta_f(0), 4.0 / 5.0 * 1.0, 1e-12);
  EXPECT_NEAR(f.Sigma_f(0, 0), 4.0 - 16.0 / 5.0, 1e-12);
  EXPECT_NEAR(f.delta_f(1), 0.25, 1e-12);
  EXPECT_NEAR(f.delta_f(4), 0.0, 1e-9);       // prior kept where vision is blind
  EXPECT_NEAR(f.Sigma_f(4, 4), 1.0, 1e-9);
  EXPECT_TRUE(f.gate_passed);
  EXPECT_LT((f.Sigma_f - f.Sigma_f.transpose()).norm(), 1e-15);
}

TEST(VisionFusion, GateRejectsBeyondKSigmaOnAnyAxis) {
  const Mat6 Sc = Mat6::Identity() * 1.0;
  const Mat6 Sv = Mat6::Identity() * 0.01;
  const double k = 2.0;
  Vec6 dv = Vec6::Zero();
  dv(3) = 0.99 * k * std::sqrt(1.01);
  EXPECT_TRUE(fuse_with_prior(dv, Sv, Sc, k, GateMode::kInnovation).gate_passed);
  dv(3) = 1.01 * k * std::sqrt(1.01);
  const FusionResult f = fuse_with_prior(dv, Sv, Sc, k, GateMode::kInnovation);
  EXPECT_FALSE(f.gate_passed);
  EXPECT_NEAR(f.gate_ratio(3), 1.01 * 1.01 * k * k, 1e-9);
  // The prior-only reading uses Sigma_c alone.
  dv(3) = 1.003 * k;
  EXPECT_FALSE(fuse_with_prior(dv, Sv, Sc, k, GateMode::kPrior).gate_passed);
  EXPECT_TRUE(fuse_with_prior(dv, Sv, Sc, k, GateMode::kInnovation).gate_passed);
  dv(3) = std::nan("");
  EXPECT_FALSE(fuse_with_prior(dv, Sv, Sc, k, GateMode::kInnovation).gate_passed);
}

TEST(VisionStage, InvalidInputIsReportedNotThrown) {
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  VisionRelativePose stage(seeded_options(), rig, prior);
  const cv::Mat good(480, 720, CV_8UC1, cv::Scalar(100));
  for (const cv::Mat& bad : {cv::Mat(), cv::Mat(480, 720, CV_8UC3), cv::Mat(240, 360, CV_8UC1)}) {
    const VisionResult r = stage.process(good, bad, 5);
    EXPECT_EQ(r.status, VisionStatus::kInvalidInput);
    EXPECT_NE(r.message.find("right"), std::string::npos) << r.message;
    EXPECT_FALSE(r.measurement.from_vision);
    EXPECT_EQ(r.measurement.t_ns, 5);
    EXPECT_LT((r.measurement.covariance - prior.covariance()).norm(), 1e-18);
  }
  BaselinePrior broken = prior;
  broken.sigma(2) = -1.0;
  EXPECT_THROW(VisionRelativePose(seeded_options(), rig, broken), ConfigError);
}

TEST(VisionStage, PerPairOptionsChangeWhileRunningTheOthersDoNot) {
  const StereoRig rig = paper_rig();
  VisionRelativePose stage(seeded_options(), rig, paper_prior(rig));
  VisionOptions o = stage.options();
  o.gate_k = 3.0;
  o.min_inliers = 40;
  o.min_matches = 50;
  o.ransac_threshold_rad = 2e-3;
  stage.set_options(o);
  EXPECT_EQ(stage.options().gate_k, 3.0);
  EXPECT_EQ(stage.options().min_inliers, 40);
  VisionOptions built = o;
  built.max_features = 500;  // the detector was built with the old budget
  EXPECT_THROW(stage.set_options(built), ConfigError);
  VisionOptions invalid = o;
  invalid.min_matches = invalid.min_inliers - 1;
  EXPECT_THROW(stage.set_options(invalid), ConfigError);
  EXPECT_EQ(stage.options().min_matches, 50) << "unchanged after a refusal";
}

TEST(GuidedMatching, CandidatesEndAtTheParallaxLimit) {
  // Camera 2 one baseline along camera 1's x. Keypoints in several directions, each at the depth whose
  // parallax is 0.30 or 0.40 rad, with a distinct random descriptor repeated in image 2: a keypoint is
  // matched (to itself) exactly when its parallax is within the limit.
  const CameraRelativePose T;
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> byte(0, 255);
  Bearings f1, f2;
  std::vector<double> parallax;
  // Epipolar lines are the image rows here: one keypoint per row, so no other lies in its band.
  double dir_y = -0.3;
  for (double dir_x : {-0.3, 0.0, 0.3}) {
    for (int k = 0; k < 2; ++k) {
      for (double theta : {0.30, 0.40}) {
        dir_y += 0.05;
        const Vec3 f = Vec3(dir_x, dir_y, 1.0).normalized();
        // Triangle camera 1, camera 2, X = z f: the angle at X is the parallax, so z = sin(a + theta) / sin(theta).
        const double a = std::acos(f.dot(T.t_c1_c2));
        const double z = std::sin(a + theta) / std::sin(theta);
        f1.push_back(f);
        f2.push_back((z * f - T.t_c1_c2).normalized());
        parallax.push_back(theta);
      }
    }
  }
  cv::Mat d1(static_cast<int>(f1.size()), 32, CV_8U);
  for (int r = 0; r < d1.rows; ++r)
    for (int c = 0; c < 32; ++c) d1.at<uchar>(r, c) = static_cast<uchar>(byte(rng));
  const cv::Mat d2 = d1.clone();
  const std::vector<double> half_width(f1.size(), 1e-4);
  BandMatchOptions o;
  o.ratio = 1.0;
  EXPECT_EQ(match_in_epipolar_band(d1, d2, f1, f2, T, half_width, cv::NORM_HAMMING, o).size(), f1.size());
  o.max_parallax_rad = 0.35;
  const std::vector<cv::DMatch> m = match_in_epipolar_band(d1, d2, f1, f2, T, half_width, cv::NORM_HAMMING, o);
  size_t within = 0;
  for (double p : parallax) within += p < 0.35;
  ASSERT_EQ(m.size(), within);
  for (const cv::DMatch& dm : m) {
    EXPECT_EQ(dm.queryIdx, dm.trainIdx);
    EXPECT_LT(parallax[dm.queryIdx], 0.35);
  }
}

}  // namespace
}  // namespace flexstereo::vision::test

namespace flexstereo::vision::test {
namespace {

// The estimator's own calibration, free of image effects: exact bearings of random points at 40-400 m
// seen by the paper rig, Gaussian angular noise, RANSAC + refinement. NEES must average the DOF.
TEST(VisionGeometry, CovarianceIsChiSquaredOnIdealBearings) {
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  VisionOptions o = seeded_options();
  o.covariance_inflation = 1.0;
  std::mt19937 rng(17);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const double noise = 1e-3;  // rad, ~0.5 px
  double sum_rot = 0.0, sum_all = 0.0;
  const int trials = 200;
  for (int t = 0; t < trials; ++t) {
    Vec6 d;
    for (int i = 0; i < 6; ++i) d(i) = prior.sigma(i) * n01(rng);
    const Pose T_c1_c2 = rig.T_c1_c2(pose_perturb(prior.T_mu, d));
    const Pose T_c2_c1 = T_c1_c2.inverse();
    Bearings f1, f2;
    while (f1.size() < 200) {
      const double z = 40.0 + 360.0 * (0.5 + 0.5 * uni(rng));
      const Vec3 X(0.6 * z * uni(rng), 0.4 * z * uni(rng), z);
      const Vec3 X2 = T_c2_c1.transform(X);
      if (X2.z() < 1.0 || std::abs(X2.x() / X2.z()) > 0.7) continue;
      auto noisy = [&](const Vec3& v) {
        const Eigen::Matrix<double, 3, 2> B = tangent_basis(v.normalized());
        return (v.normalized() + B * Eigen::Vector2d(n01(rng), n01(rng)) * noise).normalized().eval();
      };
      f1.push_back(noisy(X));
      f2.push_back(noisy(X2));
    }
    const RansacResult rr = ransac_relative_pose(f1, f2, o);
    ASSERT_TRUE(rr.ok);
    RefinedPose p = refine_relative_pose(f1, f2, rr.inliers, rr.pose, o);
    ASSERT_TRUE(p.ok);
    enforce_cheirality(f1, f2, p.inliers, p.pose);
    Vec5 x;
    x.head<3>() = log_so3(p.pose.q_c1_c2.conjugate() * T_c1_c2.q);
    x.tail<2>() = tangent_basis(p.pose.t_c1_c2).transpose() * T_c1_c2.p.normalized();
    sum_rot += x.head<3>().transpose() * p.covariance.topLeftCorner<3, 3>().inverse() * x.head<3>();
    sum_all += x.transpose() * p.covariance.inverse() * x;
  }
  std::printf("ideal bearings: mean NEES rotation %.2f (3), all %.2f (5)\n", sum_rot / trials, sum_all / trials);
  // 200 trials: the mean of chi^2_5 has sigma sqrt(10/200) = 0.22; allow the small-sample inflation.
  EXPECT_NEAR(sum_all / trials, 5.0, 1.2);
  EXPECT_NEAR(sum_rot / trials, 3.0, 0.9);
}

TEST(PositionGate, JudgesThePositionByTheRotationItCameWith) {
  // A tip whose z follows roll by a 1.45 m lever arm.
  Vec6 sigma;
  sigma << 0.035, 0.0002, 0.0002, 0.0002, 0.004, 0.05;
  Mat6 corr = Mat6::Identity();
  corr(0, 5) = corr(5, 0) = -0.99;
  const Mat6 Sc = sigma.asDiagonal() * corr * sigma.asDiagonal();
  const double slope = Sc(5, 0) / Sc(0, 0);  // E[z | roll] = slope * roll
  Mat6 Sv = Mat6::Zero();
  Sv.diagonal() << 1e-5, 1e-5, 1e-5, 1e-2, 1e-2, 1e-2;
  Vec6 ok = Vec6::Zero();
  ok(0) = 0.05;
  ok(5) = slope * 0.05;  // the position the rotation implies
  EXPECT_LT(position_gate(ok, Sv, Sc).nis, 0.01);
  // A direction error correlated across axes: each axis alone is within 1 sigma of vision's, the
  // combination is far outside.
  Mat6 Sv_corr = Sv;
  Sv_corr.bottomRightCorner<3, 3>() << 1.0, 0.9, -0.9, 0.9, 1.0, -0.9, -0.9, -0.9, 1.0;
  Sv_corr.bottomRightCorner<3, 3>() *= 0.25;
  Vec6 wrong = ok;
  wrong.tail<3>() += Vec3(0.4, -0.4, 0.3);
  const PositionGate g = position_gate(wrong, Sv_corr, Sc);
  EXPECT_LT(g.ratio.maxCoeff(), 1.0);
  EXPECT_GT(g.nis, 8.0);
}

}  // namespace
}  // namespace flexstereo::vision::test
