// Rigs of every shape: a model of T_c1_c2 for a rig whose cameras share one IMU (or have none) is
// re-expressed in rig frames exactly as its samples are; sensor.yaml's `imus` must agree with the frames;
// the filter modes a rig cannot feed are refused by name.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <filesystem>
#include <fstream>
#include <random>

#include "flexstereo/calib/wing_model.hpp"
#include "flexstereo/filter/options.hpp"

namespace flexstereo {
namespace {

/// A shared-IMU rig: the IMU sits between the cameras, behind and below, optical frames toed in.
StereoRig one_imu_rig() {
  StereoRig rig;
  const Quat q_oc = q_rig_optical();
  rig.T_i1_c1 = Pose(q_oc * quat_from_rpy(Vec3(0.0, 0.01, 0.02)), Vec3(0.05, 0.30, -0.08));
  rig.T_i2_c2 = Pose(q_oc * quat_from_rpy(Vec3(0.0, -0.01, -0.02)), Vec3(0.04, -0.31, -0.07));
  rig.T_i1_i2_nominal = Pose::identity();
  rig.imus = RigImus::kOne;
  return rig;
}

BaselinePrior camera_model(const StereoRig& rig) {
  BaselinePrior p;
  p.frames = PriorFrames::kC1C2;
  p.T_mu = rig.T_c1_c2(Pose::identity()) * Pose(quat_from_rpy(Vec3(0.004, -0.002, 0.001)), Vec3(0.001, 0.0, -0.002));
  p.sigma << 0.01, 0.004, 0.002, 0.003, 0.001, 0.004;
  p.correlation(0, 5) = p.correlation(5, 0) = 0.6;  // a roll that lifts camera 2
  return p;
}

TEST(RigShapes, CameraModelInRigFramesMatchesItsSamples) {
  const StereoRig rig = one_imu_rig();
  const BaselinePrior c = camera_model(rig);
  const BaselinePrior r = c.in_rig_frames(rig);
  EXPECT_EQ(r.frames, PriorFrames::kI1I2);
  // The mean is the camera mean seen through the extrinsics.
  EXPECT_LT((rig.T_c1_c2(r.T_mu).p - c.T_mu.p).norm(), 1e-12);
  EXPECT_LT(rig.T_c1_c2(r.T_mu).q.angularDistance(c.T_mu.q), 1e-12);
  // Monte Carlo: deviations drawn in camera frames, mapped to T_i1_i2, have the converted covariance.
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::LLT<Mat6> L(c.covariance());
  const int n = 40000;
  Mat6 S = Mat6::Zero();
  Vec6 mean = Vec6::Zero();
  for (int k = 0; k < n; ++k) {
    Vec6 z;
    for (int i = 0; i < 6; ++i) z(i) = g(rng);
    const Pose T_c = pose_perturb(c.T_mu, L.matrixL() * z);
    const Vec6 d = pose_error(r.T_mu, rig.T_i1_i2(T_c));
    mean += d / n;
    S += d * d.transpose() / n;
  }
  const Mat6 P = r.covariance();
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(std::sqrt(S(i, i)), r.sigma(i), 0.02 * r.sigma(i)) << "axis " << i;
    EXPECT_LT(std::abs(mean(i)), 0.02 * r.sigma(i)) << "axis " << i;
    for (int j = 0; j < i; ++j) {
      EXPECT_NEAR(S(i, j) / std::sqrt(S(i, i) * S(j, j)), P(i, j) / std::sqrt(P(i, i) * P(j, j)), 0.02) << i << "," << j;
    }
  }
  EXPECT_NO_THROW(r.validate("converted"));
  // A model of T_i1_i2 is left as it is.
  EXPECT_EQ(r.in_rig_frames(rig).T_mu.p, r.T_mu.p);
}

TEST(RigShapes, FramesRoundTripAndBaselineRules) {
  const StereoRig rig = one_imu_rig();
  const std::string dir = ::testing::TempDir() + "/rig_shapes";
  std::filesystem::create_directories(dir);
  BaselinePrior c = camera_model(rig);
  c.T_mu = rig.T_c1_c2(Pose::identity());  // centred on the calibration, as import-kalibr writes it
  c.save(dir + "/prior.yaml");
  const BaselinePrior back = BaselinePrior::load(dir + "/prior.yaml");
  EXPECT_EQ(back.frames, PriorFrames::kC1C2);
  const BaselinePrior r = BaselinePrior::load_for_rig(dir + "/prior.yaml", rig);
  EXPECT_EQ(r.frames, PriorFrames::kI1I2);
  EXPECT_LT(r.T_mu.p.norm(), 1e-9);  // the shared IMU: T_i1_i2 is the identity
  EXPECT_NO_THROW(r.validate_baseline("rig frames", RigImus::kOne));
  // The same near-identity T_i1_i2 on a two-IMU rig is a mistake, and the message says what to do.
  try {
    r.validate_baseline("prior.yaml", RigImus::kTwo);
    FAIL() << "a zero T_i1_i2 baseline on a two-IMU rig was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("frames: T_c1_c2"), std::string::npos) << e.what();
  }
  BaselinePrior zero = c;
  zero.T_mu = Pose::identity();
  EXPECT_THROW(zero.validate_baseline("prior.yaml", RigImus::kOne), ConfigError);  // cameras are apart
  // A `frames` that names neither pose is refused.
  std::ofstream(dir + "/bad.yaml") << "frames: T_w_i1\nT_mu: {p: [0, -3, 0], q: [1, 0, 0, 0]}\n"
                                      "sigma_rot_rad: [0.01, 0.01, 0.01]\nsigma_pos_m: [0.01, 0.01, 0.01]\n";
  EXPECT_THROW(BaselinePrior::load(dir + "/bad.yaml"), ConfigError);
}

TEST(RigShapes, SensorYamlImusMustAgreeWithTheFrames) {
  const std::string dir = ::testing::TempDir() + "/rig_shapes";
  std::filesystem::create_directories(dir);
  StereoRig rig = one_imu_rig();
  rig.save(dir + "/one.yaml");
  EXPECT_EQ(StereoRig::load(dir + "/one.yaml").imus, RigImus::kOne);
  rig.imus = RigImus::kTwo;  // two IMUs at one place
  rig.save(dir + "/two.yaml");
  EXPECT_THROW(StereoRig::load(dir + "/two.yaml"), ConfigError);
  StereoRig paper = StereoRig::paper_default();
  paper.save(dir + "/paper.yaml");
  EXPECT_EQ(StereoRig::load(dir + "/paper.yaml").imus, RigImus::kTwo);
  paper.imus = RigImus::kOne;  // one IMU, but a nominal baseline between "them"
  paper.save(dir + "/paper_one.yaml");
  EXPECT_THROW(StereoRig::load(dir + "/paper_one.yaml"), ConfigError);
  paper.imus = RigImus::kNone;  // no IMU, but extrinsics to one
  paper.save(dir + "/paper_none.yaml");
  EXPECT_THROW(StereoRig::load(dir + "/paper_none.yaml"), ConfigError);
}

TEST(RigShapes, ModesARigCannotFeedAreRefusedByName) {
  using filter::Mode;
  EXPECT_EQ(filter::mode_for_rig("auto", RigImus::kTwo), Mode::kFull);
  EXPECT_EQ(filter::mode_for_rig("auto", RigImus::kOne), Mode::kVisualPrior);
  EXPECT_EQ(filter::mode_for_rig("auto", RigImus::kNone), Mode::kVisualPrior);
  EXPECT_EQ(filter::mode_for_rig("fixed", RigImus::kNone), Mode::kFixed);
  for (const char* m : {"full", "imu_prior", "imu_only"}) {
    try {
      filter::mode_for_rig(m, RigImus::kOne);
      FAIL() << m << " accepted on a one-IMU rig";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(m), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("visual_prior"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(filter::mode_for_rig("fulll", RigImus::kTwo), std::invalid_argument);
}

}  // namespace
}  // namespace flexstereo
