#pragma once
// Real calibrated stereo pairs for the vision bench and tests: the KITTI raw (unrectified) and BoofCV
// Bumblebee2 layouts of ../shared/data (their README). Images stay raw (distorted); the calibration
// gives both cameras with their distortion and T_c1_c2 (x_c1 = T_c1_c2 x_c2). Test-side loader only.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "flexstereo/common/camera.hpp"

namespace flexstereo::vision::test {

struct RealPair {
  std::string name;
  cv::Mat left, right;  // 8-bit gray, raw
};

struct RealSequence {
  std::string name;
  PinholeCamera cam1, cam2;
  Pose T_c1_c2;
  std::vector<RealPair> pairs;
};

/// Detects the layout of `dir` (calib/calib_cam_to_cam.txt: KITTI; calibration/stereo.yaml: BoofCV) and
/// loads at most `max_pairs` pairs (0 = all). Throws std::runtime_error naming what is missing.
RealSequence load_real_sequence(const std::string& dir, size_t max_pairs = 0);

/// ../shared/data as compiled in (FLEXSTEREO_SHARED_DIR), or "" when it is absent.
std::string shared_data_dir();

}  // namespace flexstereo::vision::test
