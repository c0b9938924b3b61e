#pragma once
// Real, unrectified and distorted stereo recordings with their calibration (docs/real-data.md):
//   KITTI raw:  DIR/calib/calib_cam_to_cam.txt (K_0x, D_0x, R_01, T_01, S_0x), DIR/data/image_00|01/data/*.png
//               (+ timestamps.txt), optional DIR/calib/calib_velo_to_cam.txt + DIR/data/velodyne_points/data/*.txt
//   BoofCV:     DIR/calibration/stereo.yaml (left/right pinhole + radial_tangential, rightToLeft in mm),
//               DIR/pairs/<name>_left.<ext> + <name>_right.<ext> (jpg or png, colour or gray)
// Cameras are the unrectified ones, with their lens distortion; images are returned raw, as recorded.
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "flexstereo/common/camera.hpp"
#include "flexstereo/common/geometry.hpp"

namespace flexstereo::dataset {

/// One capture. t_ns: capture time of the left image (KITTI timestamps.txt, UTC ns since the epoch); a
/// data set without capture times (BoofCV single shots) numbers its pairs 1 s apart from 0.
struct RealStereoPair {
  std::string name;   // KITTI: frame number "0000000027"; BoofCV: "chair01"
  int64_t t_ns = 0;
  cv::Mat left, right;  // raw (distorted) 8-bit gray (CV_8UC1), as recorded
};

struct RealStereoSequence {
  std::string name;            // "kitti_2011_09_26" / "boofcv_bumblebee2"
  PinholeCamera cam1, cam2;    // with distortion, as calibrated
  Pose T_c1_c2;                // calibration: x_c1 = T_c1_c2 * x_c2 (optical frames)
  std::vector<RealStereoPair> pairs;
  /// Detects the layout (KITTI raw calib + images; BoofCV calibration + pairs); throws DatasetError
  /// naming what is missing or malformed (file, key, value).
  static RealStereoSequence open(const std::string& dir);
};

/// The rig of a real sequence for the stages: i1 = c1, i2 = c2 (no IMU), T_i1_i2_nominal = T_c1_c2.
StereoRig to_stereo_rig(const RealStereoSequence& seq);

/// A lidar scan in its own frame, associated with the pair of the same name (nearest in time: KITTI's
/// scans here are not triggered with the cameras).
struct LidarScan {
  std::string pair_name;
  std::vector<Vec3> points_lidar;  // metres
};

struct RealLidar {
  Pose T_c1_lidar;  // x_c1 = T_c1_lidar * x_lidar (KITTI calib_velo_to_cam.txt, unrectified cam 0)
  std::vector<LidarScan> scans;
};

/// KITTI raw only: Velodyne scans (data/velodyne_points/data/<frame>.txt, "x y z reflectance" per line) and
/// their extrinsics. Empty `scans` when the folder has none; throws DatasetError on malformed files.
RealLidar read_kitti_velodyne(const std::string& dir);

/// KITTI raw only: the official rectification of cameras 00/01 (R_rect_0x, P_rect_0x, S_rect_00), for
/// comparisons. `available` false when the file has no such keys.
struct KittiRectification {
  bool available = false;
  Mat3 R_rect_00 = Mat3::Identity(), R_rect_01 = Mat3::Identity();
  Eigen::Matrix<double, 3, 4> P_rect_00 = Eigen::Matrix<double, 3, 4>::Zero(), P_rect_01 = P_rect_00;
  int width = 0, height = 0;
};
KittiRectification read_kitti_rectification(const std::string& dir);

}  // namespace flexstereo::dataset
