// Second-order wing terms: identification recovers a known parabola and the residuals' correlations,
// the residual's Jacobian matches finite differences, the terms survive the prior YAML and the
// BaselinePrior message, bad terms are refused with the reason, and the filter's prior update with
// them equals the dense EKF update.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <random>

#include "flexstereo/calib/wing_model.hpp"
#include "flexstereo/core/convert.hpp"
#include "flexstereo/filter/ekf_core.hpp"

namespace flexstereo {
namespace {

const Pose kMean(quat_from_rpy(Vec3(-0.0089, 0.0, 0.0)), Vec3(0.0, -3.0, 0.0134));
const Vec6 kSigma = (Vec6() << 0.035, 1.2e-4, 1.2e-4, 1.7e-4, 3.0e-3, 0.05).finished();
constexpr double kNoiseY = 2e-6, kNoiseZ = 1e-5;

// A wing tip on a curve: y shortens with roll^2 (a 1.5 m lever), z lifts with roll and curves away.
Vec6 on_curve(double roll) {
  Vec6 d = Vec6::Zero();
  d(0) = roll;
  d(4) = -0.75 * roll * roll;
  d(5) = -1.5 * roll + 0.4 * roll * roll;
  return d;
}

std::vector<Pose> curve_samples(int n, double roll_sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Pose> out;
  for (int k = 0; k < n; ++k) {
    Vec6 d = on_curve(roll_sigma * g(rng));
    for (int i : {1, 2, 3}) d(i) = kSigma(i) * g(rng);
    d(4) += kNoiseY * g(rng);
    d(5) += kNoiseZ * g(rng);
    out.push_back(pose_perturb(kMean, d));
  }
  return out;
}

QuadraticWingTerms some_terms() {
  QuadraticWingTerms t;
  t.axes = {4, 3};
  t.regressors = {0, 5};
  t.scale = {0.03, 0.05};
  t.coeffs = {1e-4, 2e-4, -3e-4, 4e-3, -1e-3, 2e-3, 5e-5, 1e-5, -2e-5, 3e-5, 4e-5, -6e-5};
  t.residual_sigma = {1e-4, 2e-5};
  // y's residual with roll, x and z; x's with yaw and y (symmetric between the modelled y and x).
  t.residual_correlation = {0.1, 0, 0, 0.3, 1, 0.2, /* x: */ 0, 0, 0.5, 1, 0.3, 0};
  return t;
}

TEST(WingTerms, IdentificationRecoversAParabola) {
  calib::CalibOptions o;  // y and z given roll
  o.quadratic_axes = {4, 5};
  o.min_quadratic_residual_fraction = 1e-6;
  const std::vector<Pose> s = curve_samples(20000, kSigma(0), 3);
  const BaselinePrior p = calib::identify_prior(s, o);
  ASSERT_EQ(p.quadratic.axes, (std::vector<int>{4, 5}));
  // The model's prediction along the curve, out to 3 sigma of roll (T_mu is the samples' mean).
  const Vec6 mu = pose_error(p.T_mu, kMean);
  for (double roll : {-3.0, -1.0, 0.5, 2.0, 3.0}) {
    const Vec6 d = pose_error(p.T_mu, pose_perturb(kMean, on_curve(roll * kSigma(0))));
    const Vec6 h = p.quadratic.residual(d);
    EXPECT_NEAR(h(4), 0.0, 1e-6) << "roll " << roll << " sigma (mean offset " << mu.transpose() << ")";
    EXPECT_NEAR(h(5), 0.0, 2e-6) << "roll " << roll << " sigma";
  }
  EXPECT_NEAR(p.quadratic.residual_sigma[0], kNoiseY * std::sqrt(o.variance_inflation), 0.1 * kNoiseY);
  EXPECT_NEAR(p.quadratic.residual_sigma[1], kNoiseZ * std::sqrt(o.variance_inflation), 0.1 * kNoiseZ);
  // The shipped options (every axis but roll given roll; pitch, yaw and x here have no relation to it,
  // so their terms may go): y at its floor, a fraction of its sigma.
  const BaselinePrior shipped = calib::identify_prior(s, calib::CalibOptions{});
  const std::vector<int>& axes = shipped.quadratic.axes;
  const auto y = std::find(axes.begin(), axes.end(), 4);
  ASSERT_NE(y, axes.end());
  ASSERT_NE(std::find(axes.begin(), axes.end(), 5), axes.end());
  EXPECT_DOUBLE_EQ(shipped.quadratic.residual_sigma[y - axes.begin()],
                   calib::CalibOptions{}.min_quadratic_residual_fraction * shipped.sigma(4));
  EXPECT_NO_THROW(shipped.validate("test"));
}

TEST(WingTerms, IdentificationKeepsTheResidualsCorrelations) {
  // A twisting tip: yaw and x grow with roll^2, and on top they share a twist of their own (one twist
  // moves both) that has nothing to do with the bend.
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  constexpr double kRhoTwist = 0.9;
  std::vector<Pose> samples;
  for (int k = 0; k < 20000; ++k) {
    const double roll = kSigma(0) * g(rng), e = g(rng), e2 = kRhoTwist * e + std::sqrt(1 - kRhoTwist * kRhoTwist) * g(rng);
    Vec6 d = on_curve(roll);
    d(2) = 0.05 * roll * roll + kSigma(2) * e;
    d(3) = 0.1 * roll * roll + kSigma(3) * e2;
    samples.push_back(pose_perturb(kMean, d));
  }
  calib::CalibOptions o;
  o.quadratic_axes = {2, 3};
  const BaselinePrior p = calib::identify_prior(samples, o);
  ASSERT_EQ(p.quadratic.axes, (std::vector<int>{2, 3}));
  ASSERT_EQ(p.quadratic.residual_correlation.size(), 12u);
  const double keep = 1.0 - o.correlation_shrinkage;
  // Row yaw: with x (the shared twist), not with roll (least squares leaves the regressor out).
  EXPECT_NEAR(p.quadratic.residual_correlation[3], keep * kRhoTwist, 0.01);
  EXPECT_NEAR(p.quadratic.residual_correlation[6 + 2], keep * kRhoTwist, 0.01);
  EXPECT_NEAR(p.quadratic.residual_correlation[0], 0.0, 0.02);
  EXPECT_DOUBLE_EQ(p.quadratic.residual_correlation[2], 1.0);
  // The yaw residual is the twist alone: the parabola is gone from it.
  EXPECT_NEAR(p.quadratic.residual_sigma[0], kSigma(2) * std::sqrt(o.variance_inflation), 0.03 * kSigma(2));
  const Mat6 S = p.conditional_covariance();
  EXPECT_NEAR(S(2, 3) / std::sqrt(S(2, 2) * S(3, 3)), keep * kRhoTwist, 0.01);
  EXPECT_EQ(Eigen::LLT<Mat6>(S).info(), Eigen::Success);
  // A diagonal model keeps the residuals independent too.
  o.correlated = false;
  const BaselinePrior diag = calib::identify_prior(samples, o);
  EXPECT_DOUBLE_EQ(diag.quadratic.residual_correlation[3], 0.0);
}

TEST(WingTerms, AStillRegressorGivesNoTerms) {
  // A rigid recording: roll does not move, so nothing can be learned of how y and z follow it.
  const BaselinePrior p = calib::identify_prior(curve_samples(2000, 0.0, 4), calib::CalibOptions{});
  EXPECT_TRUE(p.quadratic.empty());
  calib::CalibOptions none;
  none.quadratic_axes.clear();
  EXPECT_TRUE(calib::identify_prior(curve_samples(2000, kSigma(0), 4), none).quadratic.empty());
}

TEST(WingTerms, CalibOptionsReadTheShippedTermsAndRefuseBadOnes) {
  const calib::CalibOptions o = calib::CalibOptions::load(std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/calib.yaml");
  const calib::CalibOptions d;
  EXPECT_EQ(o.quadratic_axes, d.quadratic_axes);
  EXPECT_EQ(o.quadratic_regressors, d.quadratic_regressors);
  EXPECT_DOUBLE_EQ(o.min_quadratic_residual_fraction, d.min_quadratic_residual_fraction);
  EXPECT_DOUBLE_EQ(o.quadratic_max_information_share, d.quadratic_max_information_share);
  const std::string bad = ::testing::TempDir() + "/calib_bad_terms.yaml";
  std::ofstream(bad) << "quadratic: {axes: [y, roll], regressors: [roll]}\n";
  EXPECT_THROW(calib::CalibOptions::load(bad), ConfigError);
  std::ofstream(bad) << "quadratic: {axes: [span], regressors: [roll]}\n";
  EXPECT_THROW(calib::CalibOptions::load(bad), ConfigError);
  std::ofstream(bad) << "quadratic: {axes: []}\n";
  EXPECT_TRUE(calib::CalibOptions::load(bad).quadratic_axes.empty());
}

TEST(WingTerms, ResidualJacobianMatchesFiniteDifferences) {
  const QuadraticWingTerms t = some_terms();
  const Vec6 d = (Vec6() << 0.02, -1e-4, 2e-4, 1e-4, -2e-3, -0.03).finished();
  Mat6 G;
  t.residual(d, &G);
  Mat6 G_num;
  for (int j = 0; j < 6; ++j) {
    const double h = 1e-6 * std::max(1e-3, std::abs(d(j)));
    Vec6 a = d, b = d;
    a(j) += h;
    b(j) -= h;
    G_num.col(j) = (t.residual(a) - t.residual(b)) / (2 * h);
  }
  EXPECT_LT((G - G_num).cwiseAbs().maxCoeff(), 1e-7) << G << "\n" << G_num;
  // The unmodelled rows are the identity; the modelled ones touch only their regressors.
  EXPECT_TRUE(G.row(0).isApprox(Mat6::Identity().row(0)));
  EXPECT_DOUBLE_EQ(G(4, 4), 1.0);
  EXPECT_DOUBLE_EQ(G(4, 1), 0.0);
}

TEST(WingTerms, SurviveTheYamlAndTheMessage) {
  BaselinePrior p;
  p.T_mu = kMean;
  p.sigma = kSigma;
  p.quadratic = some_terms();
  const std::string path = ::testing::TempDir() + "/prior_with_terms.yaml";
  p.save(path);
  const BaselinePrior back = BaselinePrior::load(path);
  EXPECT_EQ(back.quadratic.axes, p.quadratic.axes);
  EXPECT_EQ(back.quadratic.regressors, p.quadratic.regressors);
  const Vec6 d = (Vec6() << 0.01, 0, 0, 0, 0, 0.02).finished();
  EXPECT_LT((back.quadratic.residual(d) - p.quadratic.residual(d)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(back.quadratic.residual_sigma, p.quadratic.residual_sigma);
  EXPECT_EQ(back.quadratic.residual_correlation, p.quadratic.residual_correlation);

  StereoRig rig;
  const BaselinePrior from_msg = core::from_prior_msg(core::to_prior_msg(p, rig, 0));
  EXPECT_EQ(from_msg.quadratic.axes, p.quadratic.axes);
  EXPECT_EQ(from_msg.quadratic.regressors, p.quadratic.regressors);
  EXPECT_EQ(from_msg.quadratic.scale, p.quadratic.scale);
  EXPECT_EQ(from_msg.quadratic.coeffs, p.quadratic.coeffs);
  EXPECT_EQ(from_msg.quadratic.residual_sigma, p.quadratic.residual_sigma);
  EXPECT_EQ(from_msg.quadratic.residual_correlation, p.quadratic.residual_correlation);
  BaselinePrior plain = p;
  plain.quadratic = {};
  EXPECT_TRUE(core::from_prior_msg(core::to_prior_msg(plain, rig, 0)).quadratic.empty());
}

TEST(WingTerms, BadTermsAreRefusedWithTheReason) {
  auto refused = [](BaselinePrior p, const std::string& why) {
    try {
      p.validate("prior.yaml");
      ADD_FAILURE() << "accepted; expected: " << why;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  };
  BaselinePrior p;
  p.T_mu = kMean;
  p.quadratic = some_terms();
  EXPECT_NO_THROW(p.validate("prior.yaml"));
  BaselinePrior q = p;
  q.quadratic.regressors = {0, 4};
  refused(q, "is also a regressor");
  q = p;
  q.quadratic.coeffs.pop_back();
  refused(q, "values per axis");
  q = p;
  q.quadratic.residual_sigma[1] = 0.0;
  refused(q, "finite and > 0");
  q = p;
  q.quadratic.axes = {4, 9};
  refused(q, "axes 0..5");
  q = p;
  q.frames = PriorFrames::kC1C2;
  refused(q, "model of T_i1_i2");
  q = p;
  q.quadratic.residual_correlation[3] = 0.31;  // y with x, against x with y at 0.3
  refused(q, "symmetric between modelled axes");
  q = p;
  q.quadratic.residual_correlation[4] = 0.9;
  refused(q, "1 on its own axis");
  q = p;
  q.quadratic.residual_correlation.pop_back();
  refused(q, "6 values per axis");
  q = p;  // y with x at 0.99, y with roll at 0.9, x with roll at -0.9: no such Gaussian
  q.quadratic.residual_correlation = {0.9, 0, 0, 0.99, 1, 0, /* x: */ -0.9, 0, 0, 1, 0.99, 0};
  refused(q, "not positive definite");
  // A message from outside: the same checks, as std::invalid_argument.
  msg::BaselinePrior m = core::to_prior_msg(p, StereoRig{}, 0);
  m.quadratic_coeffs().resize(3);
  EXPECT_THROW(core::from_prior_msg(m), std::invalid_argument);
  // An unknown axis name in YAML names the key.
  const std::string path = ::testing::TempDir() + "/prior_bad_axis.yaml";
  p.save(path);
  std::string text;
  {
    std::ifstream f(path);
    text.assign(std::istreambuf_iterator<char>(f), {});
  }
  text.replace(text.find("regressors: [roll"), 17, "regressors: [rol");
  std::ofstream(path) << text;
  try {
    BaselinePrior::load(path);
    ADD_FAILURE() << "an unknown axis was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("quadratic.regressors"), std::string::npos) << e.what();
  }
}

TEST(WingTerms, PriorUpdateWithTermsEqualsTheDenseUpdate) {
  // The filter's prior update holds h(delta) with Jacobian G; it is applied as update_pose (H = I) on
  // G^-1 r with noise G^-1 R G^-T. That must equal the dense EKF update with H = G.
  using namespace filter;
  std::mt19937 rng(9);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd A(kErrorDim, kErrorDim);
  for (int i = 0; i < A.size(); ++i) A(i) = g(rng);
  const ErrMat P0 = A * A.transpose() * 1e-4 + ErrMat::Identity() * 1e-6;
  BaselinePrior prior;
  prior.T_mu = kMean;
  prior.sigma = kSigma;
  prior.quadratic = some_terms();
  const Vec6 d = (Vec6() << 0.02, -1e-4, 2e-4, 1e-4, -2e-3, -0.03).finished();
  Mat6 G;
  const Vec6 r = -prior.quadratic.residual(d, &G);
  const Mat6 R = prior.conditional_covariance();
  const Mat6 G_inv = 2.0 * Mat6::Identity() - G;
  EXPECT_LT((G_inv * G - Mat6::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  EkfState x;
  ErrMat P = P0;
  const Mat6 R_pose = G_inv * R * G_inv.transpose();
  const double nis = update_pose(x, P, G_inv * r, 0.5 * (R_pose + R_pose.transpose()));
  Eigen::Matrix<double, 6, kErrorDim> Hf = Eigen::Matrix<double, 6, kErrorDim>::Zero();
  Hf.block<6, 3>(0, kTheta) = G.leftCols<3>();
  Hf.block<6, 3>(0, kPos) = G.rightCols<3>();
  const Mat6 S = Hf * P0 * Hf.transpose() + R;
  const Eigen::Matrix<double, kErrorDim, 6> K = P0 * Hf.transpose() * S.inverse();
  const ErrMat P_dense = (ErrMat::Identity() - K * Hf) * P0;
  EXPECT_NEAR(nis, r.dot(S.ldlt().solve(r)), 1e-9 * nis);
  EXPECT_LT((P - P_dense).cwiseAbs().maxCoeff(), 1e-12);
  const EkfState x_dense = EkfState().boxplus(K * r);
  EXPECT_LT((x.p_i1_i2 - x_dense.p_i1_i2).norm(), 1e-12);
  EXPECT_LT(x.q_i1_i2.angularDistance(x_dense.q_i1_i2), 1e-12);
  // The conditional covariance: the modelled axes hold their residual, with its correlations; without
  // them, alone.
  EXPECT_DOUBLE_EQ(R(4, 4), 1e-8);
  EXPECT_DOUBLE_EQ(R(4, 5), 0.2 * 1e-4 * kSigma(5));
  EXPECT_DOUBLE_EQ(R(4, 3), 0.3 * 1e-4 * 2e-5);
  EXPECT_DOUBLE_EQ(R(0, 5), prior.covariance()(0, 5));
  prior.quadratic.residual_correlation.clear();
  EXPECT_DOUBLE_EQ(prior.conditional_covariance()(4, 5), 0.0);
  EXPECT_DOUBLE_EQ(prior.conditional_covariance()(4, 4), 1e-8);
}

}  // namespace
}  // namespace flexstereo
