// Kalibr import: camchain files written from the shared KITTI and BoofCV calibrations, a two-camera
// one-IMU rig, the IMU overlay, and refusals that name the model.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "flexstereo/calib/kalibr.hpp"
#include "flexstereo/common/baseline_prior.hpp"

namespace fs = std::filesystem;
using namespace flexstereo;
using namespace flexstereo::calib;

namespace {

const std::string kData = std::string(FLEXSTEREO_SOURCE_DIR) + "/tests/calib/data";

std::string read_text(const std::string& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("flexstereo_kalibr_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// The KITTI imucam file with one substring replaced, written to a scratch file.
std::string variant(const std::string& from, const std::string& to, const fs::path& dir) {
  std::string text = read_text(kData + "/kitti_camchain-imucam.yaml");
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  const std::string p = (dir / "camchain.yaml").string();
  std::ofstream(p) << text;
  return p;
}

template <typename F>
std::string config_error(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

double angle_deg(const Quat& q) { return log_so3(q).norm() * 180.0 / M_PI; }

}  // namespace

TEST(Kalibr, KittiCameraOnlyChain) {
  const KalibrCamchain c = read_kalibr_camchain(kData + "/kitti_camchain.yaml");
  EXPECT_EQ(c.rig.imus, RigImus::kNone);
  EXPECT_DOUBLE_EQ(c.rig.cam1.fx, 984.2439);
  EXPECT_DOUBLE_EQ(c.rig.cam1.cy, 233.1966);
  EXPECT_EQ(c.rig.cam1.width, 1392);
  EXPECT_EQ(c.rig.cam1.distortion_model, DistortionModel::kRadTan);
  EXPECT_EQ(c.rig.cam1.distortion.size(), 5u);
  EXPECT_DOUBLE_EQ(c.rig.cam2.distortion[0], -0.3644661);
  // i1 = c1, i2 = c2: the nominal T_i1_i2 is T_c1_c2 = (T_cn_cnm1)^-1, 0.537 m to the right, 2.12 deg.
  EXPECT_TRUE(c.rig.T_i1_c1.p.isZero());
  const Pose T_c1_c2 = c.rig.T_i1_i2_nominal;
  EXPECT_NEAR(T_c1_c2.p.norm(), 0.537, 1e-3);
  EXPECT_GT(T_c1_c2.p.x(), 0.5);
  EXPECT_NEAR(angle_deg(T_c1_c2.q), 2.12, 0.01);
  EXPECT_NEAR(T_c1_c2.inverse().p.x(), -0.537, 1e-9);
}

TEST(Kalibr, BoofcvCameraOnlyChain) {
  const KalibrCamchain c = read_kalibr_camchain(kData + "/boofcv_camchain.yaml");
  EXPECT_DOUBLE_EQ(c.rig.cam1.fx, 524.6141554796689);
  EXPECT_EQ(c.rig.cam2.distortion, (std::vector<double>{-0.35299970494414057, 0.16297446727663975, 0.0, 0.0}));
  // rightToLeft of stereo.yaml: x_left = R x_right + t, t = (120.04, 0.897, -0.915) mm.
  const Pose T_c1_c2 = c.rig.T_i1_i2_nominal;
  EXPECT_NEAR(T_c1_c2.p.x(), 0.12004374261980637, 1e-9);
  EXPECT_NEAR(T_c1_c2.p.z(), -0.0009149583203134171, 1e-9);
  EXPECT_NEAR(T_c1_c2.q.toRotationMatrix()(0, 2), 0.007506591423858594, 1e-9);
}

TEST(Kalibr, TwoCamerasOneImuRigAndOverlay) {
  const fs::path out = scratch("imucam");
  const std::string chain = variant("  timeshift_cam_imu: 0.0\n  camera_model", "  timeshift_cam_imu: 0.0042\n  camera_model", out);
  const auto written = import_kalibr(chain, kData + "/euroc_imu.yaml", (out / "rig").string(),
                                     RigidPriorSigma{0.2 * M_PI / 180.0, 0.005});
  ASSERT_EQ(written.size(), 3u);
  const StereoRig rig = StereoRig::load((out / "rig/sensor.yaml").string());
  // One IMU for both cameras: T_i1_i2 = I, and the cameras' T_cam_imu give the extrinsics.
  EXPECT_EQ(rig.imus, RigImus::kOne);
  EXPECT_NEAR(rig.T_i1_i2_nominal.p.norm(), 0.0, 1e-12);
  EXPECT_NEAR(angle_deg(rig.T_i1_i2_nominal.q), 0.0, 1e-9);
  const Pose T_c1_c2 = rig.T_c1_c2(rig.T_i1_i2_nominal);
  EXPECT_NEAR(T_c1_c2.p.norm(), 0.537, 1e-3);
  EXPECT_NEAR(angle_deg(T_c1_c2.q), 2.12, 0.01);
  // cam0's T_cam_imu translation row 1: the IMU sits 1.08 m behind and 0.71 m below... in cam0: p = -R^T t.
  EXPECT_NEAR(rig.T_i1_c1.inverse().p.x(), -0.329215773857, 1e-9);
  EXPECT_NEAR(rig.timeshift_c1_i1_s, 0.0042, 1e-15);
  EXPECT_EQ(rig.timeshift_c2_i2_s, 0.0);
  EXPECT_EQ(rig.cam1.distortion.size(), 5u);
  const ConfigNode f = ConfigNode::load_file((out / "rig/filter_imu.yaml").string());
  const ConfigNode imu = f.child("imu");
  EXPECT_DOUBLE_EQ(imu.require<double>("rate_hz"), 200.0);
  EXPECT_DOUBLE_EQ(imu.require<double>("gyro_noise_density"), 1.6968e-04);
  EXPECT_DOUBLE_EQ(imu.require<double>("accel_noise_density"), 2.0e-3);
  EXPECT_DOUBLE_EQ(imu.require<double>("gyro_bias_random_walk"), 1.9393e-05);
  EXPECT_DOUBLE_EQ(imu.require<double>("accel_bias_random_walk"), 3.0e-3);
  f.check_all_used();
  // The prior on the cameras, centred on the calibration; in rig frames it is near the identity.
  const BaselinePrior prior = BaselinePrior::load((out / "rig/prior.yaml").string());
  EXPECT_EQ(prior.frames, PriorFrames::kC1C2);
  EXPECT_NEAR((prior.T_mu.p - T_c1_c2.p).norm(), 0.0, 1e-9);
  EXPECT_NEAR(prior.sigma(0), 0.2 * M_PI / 180.0, 1e-12);
  EXPECT_NEAR(prior.sigma(5), 0.005, 1e-12);
  const BaselinePrior in_rig = BaselinePrior::load_for_rig((out / "rig/prior.yaml").string(), rig);
  EXPECT_LT(in_rig.T_mu.p.norm(), 1e-9);
  fs::remove_all(out);
}

TEST(Kalibr, EquidistantIsImported) {
  const fs::path out = scratch("equi");
  std::string text = read_text(kData + "/kitti_camchain-imucam.yaml");
  for (int k = 0; k < 2; ++k) {
    text.replace(text.find("distortion_model: radtan"), 24, "distortion_model: equidistant");
  }
  text.replace(text.find("[-0.3728755, 0.2037299, 0.002219027, 0.001383707, -0.07233722]"), 62, "[0.01, -0.002, 0.0003, -0.00004]");
  text.replace(text.find("[-0.3644661, 0.1790019, 0.001148107, -0.0006298563, -0.05314062]"), 64, "[0.02, -0.001, 0.0002, -0.00003]");
  std::ofstream(out / "c.yaml") << text;
  const KalibrCamchain c = read_kalibr_camchain((out / "c.yaml").string());
  EXPECT_EQ(c.rig.cam1.distortion_model, DistortionModel::kEquidistant);
  EXPECT_EQ(c.rig.cam2.distortion, (std::vector<double>{0.02, -0.001, 0.0002, -0.00003}));
  fs::remove_all(out);
}

TEST(Kalibr, RefusesWhatItCannotRepresentNamingIt) {
  const fs::path out = scratch("bad");
  for (const std::string model : {"omni", "ds", "eucm"}) {
    const std::string e = config_error([&] { read_kalibr_camchain(variant("camera_model: pinhole", "camera_model: " + model, out)); });
    EXPECT_NE(e.find("'" + model + "'"), std::string::npos) << e;
    EXPECT_NE(e.find("cam0.camera_model"), std::string::npos) << e;
  }
  std::string e = config_error([&] { read_kalibr_camchain(variant("distortion_model: radtan", "distortion_model: fov", out)); });
  EXPECT_NE(e.find("'fov'"), std::string::npos) << e;
  // Wrong coefficient count.
  e = config_error([&] {
    read_kalibr_camchain(variant("[-0.3728755, 0.2037299, 0.002219027, 0.001383707, -0.07233722]", "[-0.37, 0.2, 0.002]", out));
  });
  EXPECT_NE(e.find("got 3"), std::string::npos) << e;
  // T_cn_cnm1 that disagrees with the T_cam_imu pair.
  e = config_error([&] { read_kalibr_camchain(variant("-0.537]", "-0.437]", out)); });
  EXPECT_NE(e.find("T_cn_cnm1"), std::string::npos) << e;
  EXPECT_NE(e.find("disagrees"), std::string::npos) << e;
  // One camera with T_cam_imu, the other without.
  e = config_error([&] {
    std::string text = read_text(kData + "/kitti_camchain-imucam.yaml");
    const size_t a = text.find("cam1:\n  T_cam_imu:");
    const size_t b = text.find("  T_cn_cnm1:", a);
    text.erase(a + 6, b - a - 6);
    std::ofstream((out / "half.yaml").string()) << text;
    read_kalibr_camchain((out / "half.yaml").string());
  });
  EXPECT_NE(e.find("T_cam_imu"), std::string::npos) << e;
  // A bad imu.yaml leaves the output folder empty (nothing half-written).
  std::ofstream((out / "imu.yaml").string()) << "update_rate: 200\ngyroscope_noise_density: -1\n";
  e = config_error([&] { import_kalibr(kData + "/kitti_camchain.yaml", (out / "imu.yaml").string(), (out / "o").string()); });
  EXPECT_NE(e.find("gyroscope_noise_density"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(out / "o/sensor.yaml"));
  fs::remove_all(out);
}
