// Wing model identification: recovers a known mean and per-axis sigma from synthetic samples; the CLI
// reads a dataset's ground truth and writes a prior YAML that BaselinePrior::load accepts.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "flexstereo/calib/cli.hpp"
#include "flexstereo/calib/wing_model.hpp"
#include "flexstereo/dataset/dataset.hpp"

namespace flexstereo::calib {
namespace {

const Pose kMean(quat_from_rpy(Vec3(-0.0089, 0.0, 0.0)), Vec3(0.0, -3.0, 0.0134));
const Vec6 kSigma = (Vec6() << 0.033, 1.2e-4, 2.3e-4, 2.7e-4, 3.0e-3, 0.0505).finished();

std::vector<Pose> samples(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Pose> out;
  for (int k = 0; k < n; ++k) {
    Vec6 d;
    for (int i = 0; i < 6; ++i) d(i) = kSigma(i) * g(rng);
    out.push_back(pose_perturb(kMean, d));
  }
  return out;
}

TEST(IdentifyPrior, CorrelatedPriorRecoversTheRollZRelation) {
  // A tip that lifts as the wing rolls: dz = -1.5 m * droll (plus a little independent motion). The
  // correlated prior keeps it (|rho| ~ 0.99, shrunk by correlation_shrinkage), is positive definite and
  // round-trips through its YAML; the diagonal model has an identity correlation.
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Pose> s;
  for (int k = 0; k < 20000; ++k) {
    Vec6 d;
    for (int i = 0; i < 6; ++i) d(i) = kSigma(i) * g(rng);
    d(5) = -1.5 * d(0) + 0.005 * g(rng);
    s.push_back(pose_perturb(kMean, d));
  }
  CalibOptions o;
  o.correlated = true;
  const BaselinePrior p = identify_prior(s, o);
  const double rho = -1.5 * kSigma(0) / std::hypot(1.5 * kSigma(0), 0.005);
  EXPECT_NEAR(p.correlation(0, 5), (1.0 - o.correlation_shrinkage) * rho, 0.01);
  EXPECT_NEAR(p.correlation(5, 0), p.correlation(0, 5), 1e-15);
  EXPECT_LT(std::abs(p.correlation(1, 2)), 0.05);
  EXPECT_NO_THROW(p.validate("test"));
  const std::string path = ::testing::TempDir() + "/correlated_prior.yaml";
  p.save(path);
  const BaselinePrior back = BaselinePrior::load(path);
  EXPECT_LT((back.correlation - p.correlation).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((back.covariance() - p.covariance()).cwiseAbs().maxCoeff(), 1e-12);
  o.correlated = false;
  EXPECT_TRUE(identify_prior(s, o).correlation.isIdentity(0.0));
}

TEST(IdentifyPrior, RejectsAnInvalidCorrelation) {
  BaselinePrior p;
  p.T_mu = kMean;
  p.correlation(0, 5) = p.correlation(5, 0) = 1.5;
  EXPECT_THROW(p.validate("test"), ConfigError);
  p.correlation(0, 5) = 0.5;  // not symmetric
  EXPECT_THROW(p.validate("test"), ConfigError);
}

TEST(IdentifyPrior, RecoversKnownMeanAndSigma) {
  const int n = 20000;
  const BaselinePrior p = identify_prior(samples(n, 3), 1.1);
  EXPECT_EQ(p.num_samples, n);
  EXPECT_DOUBLE_EQ(p.variance_inflation, 1.1);
  const Vec6 err = pose_error(kMean, p.T_mu);
  for (int i = 0; i < 6; ++i) {
    // Mean within 4 standard errors, sigma within 3 % (sampling error of sigma ~ 1/sqrt(2n) = 0.5 %).
    EXPECT_LT(std::abs(err(i)), 4.0 * kSigma(i) / std::sqrt(n)) << "axis " << i;
    EXPECT_NEAR(p.sigma(i) / std::sqrt(1.1), kSigma(i), 0.03 * kSigma(i)) << "axis " << i;
  }
}

TEST(IdentifyPrior, MeanQuaternionIsSignInvariant) {
  auto s = samples(500, 4);
  const BaselinePrior a = identify_prior(s, 1.0);
  for (size_t k = 0; k < s.size(); k += 2) s[k].q.coeffs() *= -1.0;  // same rotations, other hemisphere
  const BaselinePrior b = identify_prior(s, 1.0);
  EXPECT_LT(pose_error(a.T_mu, b.T_mu).norm(), 1e-12);
  EXPECT_LT((a.sigma - b.sigma).norm(), 1e-12);
}

TEST(IdentifyPrior, RejectsBadInput) {
  EXPECT_THROW(identify_prior(samples(3, 1), 1.1), std::invalid_argument);
  auto s = samples(50, 1);
  s[7].p.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(identify_prior(s, 1.1), std::invalid_argument);
  EXPECT_THROW(identify_prior(samples(50, 1), 0.5), std::invalid_argument);
  // A rigid recording (no spread) still gives a valid prior thanks to the sigma floors.
  const BaselinePrior rigid = identify_prior(std::vector<Pose>(20, kMean), 1.1);
  EXPECT_GT(rigid.sigma.minCoeff(), 0.0);
}

TEST(CalibCommand, WritesPriorFromDatasetGroundTruth) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(::testing::TempDir()) / "calib_ds";
  fs::remove_all(dir);
  fs::create_directories(dir / "mav0" / "groundtruth");
  const auto s = samples(400, 5);
  {
    std::ofstream f(dir / "mav0" / "groundtruth" / "T_i1_i2.csv");
    f << "#timestamp_ns, px, py, pz, qw, qx, qy, qz\n";
    f.precision(17);
    for (size_t k = 0; k < s.size(); ++k) {
      const Pose& T = s[k];
      f << 1000000000LL + 10000000LL * k << ", " << T.p.x() << ", " << T.p.y() << ", " << T.p.z() << ", "
        << T.q.w() << ", " << T.q.x() << ", " << T.q.y() << ", " << T.q.z() << "\n";
    }
  }
  const std::string out = (dir / "prior.yaml").string();
  CLI::App app("test");
  add_calib_command(app);
  app.parse("calib --dataset " + dir.string() + " --out " + out + " --inflation 1.2 --use-relative-gt", false);
  const BaselinePrior loaded = BaselinePrior::load(out);
  const BaselinePrior direct = identify_prior(s, 1.2);
  EXPECT_LT(pose_error(direct.T_mu, loaded.T_mu).norm(), 1e-9);
  EXPECT_LT((direct.sigma - loaded.sigma).norm(), 1e-9);
  // Without --use-relative-gt the world poses are needed: a clear error naming the file.
  CLI::App app2("test");
  add_calib_command(app2);
  try {
    app2.parse("calib --dataset " + dir.string() + " --out " + out, false);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("T_w_i"), std::string::npos) << e.what();
  }
  const std::string table = format_prior_table(loaded);
  EXPECT_NE(table.find("mean rpy"), std::string::npos);
}

TEST(CalibCommand, ReadsAFullDatasetThroughTheDatasetReader) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(::testing::TempDir()) / "calib_full_ds";
  fs::remove_all(dir);
  const auto s = samples(300, 6);
  {
    dataset::DatasetWriter w(dir.string(), StereoRig::paper_default());
    for (size_t k = 0; k < s.size(); ++k) {
      const Pose T_w_i1(exp_so3(Vec3(0.01 * k, 0.0, 0.02)), Vec3(20.0 * k, 1.0, 100.0));
      w.add_ground_truth(1000000000LL + 10000000LL * k, T_w_i1, T_w_i1 * s[k]);
    }
    w.close();
  }
  const std::string out = (dir / "prior.yaml").string();
  CLI::App app("test");
  add_calib_command(app);
  app.parse("calib --dataset " + dir.string() + " --out " + out, false);
  const BaselinePrior loaded = BaselinePrior::load(out);
  const BaselinePrior direct = identify_prior(s, 1.1);
  EXPECT_LT(pose_error(direct.T_mu, loaded.T_mu).norm(), 1e-8);
  EXPECT_LT((direct.sigma - loaded.sigma).cwiseQuotient(direct.sigma).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(CalibOptions, LoadsBringupDefaults) {
  const CalibOptions o = CalibOptions::load(std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/calib.yaml");
  EXPECT_DOUBLE_EQ(o.variance_inflation, 1.1);
}

}  // namespace
}  // namespace flexstereo::calib
