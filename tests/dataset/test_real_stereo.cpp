// Real stereo readers: KITTI raw and BoofCV open with their calibration as written in the files, and
// malformed folders fail naming what is wrong; BoofCV's calibration agrees with its own board images.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>  // after Eigen's own headers
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "flexstereo/dataset/dataset.hpp"
#include "flexstereo/dataset/real_stereo.hpp"

namespace fs = std::filesystem;
using namespace flexstereo;
using namespace flexstereo::dataset;

namespace {

const std::string kData = std::string(FLEXSTEREO_SHARED_DIR) + "/data";

std::string error_of(const std::string& dir) {
  try {
    RealStereoSequence::open(dir);
  } catch (const DatasetError& e) {
    return e.what();
  }
  return "";
}

double angle_deg(const Quat& q) { return log_so3(q).norm() * 180.0 / M_PI; }

}  // namespace

TEST(RealStereo, KittiRawCalibrationAsInTheFiles) {
  const std::string dir = kData + "/kitti_2011_09_26_raw";
  if (!fs::exists(dir + "/calib/calib_cam_to_cam.txt")) GTEST_SKIP() << "no KITTI data at " << dir;
  const RealStereoSequence s = RealStereoSequence::open(dir);
  EXPECT_EQ(s.name, "kitti_2011_09_26");
  // calib_cam_to_cam.txt: K_00, D_00, K_01, D_01, S_0x.
  EXPECT_EQ(s.cam1.width, 1392);
  EXPECT_EQ(s.cam1.height, 512);
  EXPECT_DOUBLE_EQ(s.cam1.fx, 9.842439e+02);
  EXPECT_DOUBLE_EQ(s.cam1.fy, 9.808141e+02);
  EXPECT_DOUBLE_EQ(s.cam1.cx, 6.900000e+02);
  EXPECT_DOUBLE_EQ(s.cam1.cy, 2.331966e+02);
  EXPECT_EQ(s.cam1.distortion_model, DistortionModel::kRadTan);
  EXPECT_EQ(s.cam1.distortion,
            (std::vector<double>{-3.728755e-01, 2.037299e-01, 2.219027e-03, 1.383707e-03, -7.233722e-02}));
  EXPECT_DOUBLE_EQ(s.cam2.fx, 9.895267e+02);
  EXPECT_DOUBLE_EQ(s.cam2.cy, 2.455590e+02);
  EXPECT_EQ(s.cam2.distortion,
            (std::vector<double>{-3.644661e-01, 1.790019e-01, 1.148107e-03, -6.298563e-04, -5.314062e-02}));
  // R_01, T_01: x_cam1 = R_01 x_cam0 + T_01, so T_c2_c1 = (R_01, T_01): baseline 0.537 m, rotation 2.12 deg.
  const Pose T_c2_c1 = s.T_c1_c2.inverse();
  EXPECT_NEAR(T_c2_c1.p.x(), -5.370000e-01, 1e-9);
  EXPECT_NEAR(T_c2_c1.p.y(), 4.822061e-03, 1e-9);
  EXPECT_NEAR(T_c2_c1.p.z(), -1.252488e-02, 1e-9);
  const Mat3 R = T_c2_c1.q.toRotationMatrix();
  EXPECT_NEAR(R(0, 1), 1.860866e-02, 1e-6);
  EXPECT_NEAR(R(2, 0), 3.067156e-02, 1e-6);
  EXPECT_NEAR(s.T_c1_c2.p.norm(), 0.537, 1e-3);
  EXPECT_NEAR(angle_deg(s.T_c1_c2.q), 2.12, 0.01);
  EXPECT_GT(s.T_c1_c2.p.x(), 0.0);  // camera 2 to the right of camera 1
  // 60 pairs, frames 24..83, raw gray, stamps from timestamps.txt (10 Hz).
  ASSERT_EQ(s.pairs.size(), 60u);
  EXPECT_EQ(s.pairs.front().name, "0000000024");
  EXPECT_EQ(s.pairs.back().name, "0000000083");
  EXPECT_EQ(s.pairs.front().left.type(), CV_8UC1);
  EXPECT_EQ(s.pairs.front().left.size(), cv::Size(1392, 512));
  for (size_t i = 1; i < s.pairs.size(); ++i) {
    const double dt = (s.pairs[i].t_ns - s.pairs[i - 1].t_ns) * 1e-9;
    EXPECT_NEAR(dt, 0.1, 0.01) << s.pairs[i].name;
  }
  // Velodyne: two scans, extrinsics from calib_velo_to_cam.txt.
  const RealLidar lidar = read_kitti_velodyne(dir);
  ASSERT_EQ(lidar.scans.size(), 2u);
  EXPECT_EQ(lidar.scans[0].pair_name, "0000000027");
  EXPECT_GT(lidar.scans[0].points_lidar.size(), 100000u);
  EXPECT_NEAR(lidar.T_c1_lidar.p.z(), -2.717806e-01, 1e-9);
}

TEST(RealStereo, BoofcvBumblebeeCalibrationAsInTheFile) {
  const std::string dir = kData + "/boofcv_bumblebee2";
  if (!fs::exists(dir + "/calibration/stereo.yaml")) GTEST_SKIP() << "no BoofCV data at " << dir;
  const RealStereoSequence s = RealStereoSequence::open(dir);
  EXPECT_EQ(s.name, "boofcv_bumblebee2");
  EXPECT_EQ(s.cam1.width, 640);
  EXPECT_EQ(s.cam1.height, 480);
  EXPECT_DOUBLE_EQ(s.cam1.fx, 524.6141554796689);
  EXPECT_DOUBLE_EQ(s.cam1.cy, 247.40163214599613);
  EXPECT_EQ(s.cam1.distortion_model, DistortionModel::kRadTan);
  EXPECT_EQ(s.cam1.distortion, (std::vector<double>{-0.3625365821238732, 0.17532754393079863, 0.0, 0.0}));
  EXPECT_DOUBLE_EQ(s.cam2.fx, 526.437309515818);
  EXPECT_EQ(s.cam2.distortion, (std::vector<double>{-0.35299970494414057, 0.16297446727663975, 0.0, 0.0}));
  // rightToLeft: x_left = R x_right + t, t in mm.
  EXPECT_NEAR(s.T_c1_c2.p.x(), 0.12004374261980637, 1e-12);
  EXPECT_NEAR(s.T_c1_c2.p.y(), 0.0008974418603859871, 1e-12);
  EXPECT_NEAR(s.T_c1_c2.p.z(), -0.0009149583203134171, 1e-12);
  const Mat3 R = s.T_c1_c2.q.toRotationMatrix();
  EXPECT_NEAR(R(0, 1), -0.002167658916924345, 1e-7);
  EXPECT_NEAR(R(0, 2), 0.007506591423858594, 1e-7);
  EXPECT_NEAR(angle_deg(s.T_c1_c2.q), 0.48, 0.01);
  ASSERT_EQ(s.pairs.size(), 8u);
  EXPECT_EQ(s.pairs.front().name, "chair01");
  EXPECT_EQ(s.pairs.front().left.type(), CV_8UC1);
  EXPECT_EQ(s.pairs.front().right.size(), cv::Size(640, 480));
  EXPECT_TRUE(read_kitti_velodyne(dir).scans.empty());
}

// The reference the vision bench scores Bumblebee2 against: the relative pose each calibration board pair
// gives (corners, PnP in each camera with the file's intrinsics) agrees with rightToLeft to a few
// hundredths of a degree on average, and the corners stay within 0.75 of the half-diagonal, so the lens
// model beyond that is extrapolated (docs/vision.md, "Lens-model error").
TEST(RealStereo, BoofcvCalibrationAgreesWithItsBoardImages) {
  const std::string dir = kData + "/boofcv_bumblebee2";
  if (!fs::exists(dir + "/calibration/left01.jpg")) GTEST_SKIP() << "no BoofCV board images at " << dir;
  const RealStereoSequence s = RealStereoSequence::open(dir);
  const cv::Size inner(4, 6);  // calibration_target.yaml: chess, 5 x 7 squares of 30 mm
  std::vector<cv::Point3f> board;
  for (int r = 0; r < inner.height; ++r)
    for (int c = 0; c < inner.width; ++c) board.emplace_back(0.03f * c, 0.03f * r, 0.f);
  const double half_diagonal = 0.5 * std::hypot(s.cam1.width, s.cam1.height);
  Vec3 sum = Vec3::Zero();
  double max_radius = 0.0;
  int n = 0;
  for (int i = 1; i <= 11; ++i) {
    Mat3 R_c_b[2];
    for (int side = 0; side < 2; ++side) {
      const PinholeCamera& cam = side == 0 ? s.cam1 : s.cam2;
      const std::string file = dir + "/calibration/" + (side == 0 ? "left" : "right") + (i < 10 ? "0" : "") + std::to_string(i) + ".jpg";
      const cv::Mat im = cv::imread(file, cv::IMREAD_GRAYSCALE);
      std::vector<cv::Point2f> corners;
      ASSERT_TRUE(cv::findChessboardCorners(im, inner, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) << file;
      cv::cornerSubPix(im, corners, {5, 5}, {-1, -1}, {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3});
      for (const cv::Point2f& c : corners) max_radius = std::max(max_radius, std::hypot(c.x - cam.cx, c.y - cam.cy));
      cv::Mat K, rvec, tvec, R;
      cv::eigen2cv(cam.K(), K);
      cv::solvePnP(board, corners, K, cv::Mat(cam.distortion, true), rvec, tvec);
      cv::Rodrigues(rvec, R);
      cv::cv2eigen(R, R_c_b[side]);
    }
    const Mat3 R_c1_c2 = R_c_b[0] * R_c_b[1].transpose();
    sum += log_so3(Quat(s.T_c1_c2.q.toRotationMatrix().transpose() * R_c1_c2)) * 180.0 / M_PI;
    ++n;
  }
  const Vec3 mean = sum / n;
  std::printf("board pairs %d: mean rotation against rightToLeft %.3f %.3f %.3f deg; corners reach %.0f px of %.0f\n",
              n, mean.x(), mean.y(), mean.z(), max_radius, half_diagonal);
  EXPECT_LT(mean.cwiseAbs().maxCoeff(), 0.1);
  EXPECT_LT(max_radius, 0.75 * half_diagonal);
}

TEST(RealStereo, BadFoldersNameWhatIsWrong) {
  const fs::path root = fs::temp_directory_path() / ("flexstereo_real_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "calib");
  EXPECT_NE(error_of((root / "none").string()).find("not found"), std::string::npos);
  EXPECT_NE(error_of(root.string()).find("neither KITTI"), std::string::npos);
  // KITTI calibration with D_01 missing and a bad K_00.
  std::ofstream(root / "calib/calib_cam_to_cam.txt")
      << "calib_time: 09-Jan-2012 13:57:47\nS_00: 1392 512\nK_00: 984 0 690 0 980 233 0 0 1\n"
         "D_00: -0.37 0.2 0.002 0.001 -0.07\nS_01: 1392 512\nK_01: 989 0 702 0 987 245 0 0 1\n";
  std::string e = error_of(root.string());
  EXPECT_NE(e.find("'D_01' missing"), std::string::npos) << e;
  std::ofstream(root / "calib/calib_cam_to_cam.txt", std::ios::app) << "D_01: 0.1 0.2 0.3\n";
  e = error_of(root.string());
  EXPECT_NE(e.find("got 3"), std::string::npos) << e;
  // BoofCV with an unsupported camera model.
  fs::remove_all(root);
  fs::create_directories(root / "calibration");
  std::ofstream(root / "calibration/stereo.yaml")
      << "left:\n  model: omnidirectional\n  pinhole: {fx: 1, fy: 1, cx: 1, cy: 1, width: 640, height: 480}\n";
  e = error_of(root.string());
  EXPECT_NE(e.find("'omnidirectional'"), std::string::npos) << e;
  fs::remove_all(root);
}
