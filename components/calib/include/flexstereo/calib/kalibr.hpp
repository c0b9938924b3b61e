#pragma once
// Import of Kalibr calibrations (camchain.yaml / camchain-imucam.yaml, imu.yaml) into flexstereo's
// sensor.yaml and the filter's IMU noise parameters (docs/real-data.md, "Kalibr calibrations").
//   cam0 -> c1 (left), cam1 -> c2 (right); further cameras are ignored (listed in the notes).
//   camera_model pinhole only; distortion_model radtan | equidistant | none. Other camera models (omni,
//   ds, eucm, ...) and distortion models (fov, ...) are refused by name.
//   With T_cam_imu on both cameras (camchain-imucam): one IMU shared by both cameras, so i1 = i2 = that
//   IMU, T_i1_c1 = T_cam0_imu^-1, T_i2_c2 = T_cam1_imu^-1 and T_i1_i2_nominal = identity; cam1's
//   T_cn_cnm1 (= T_c2_c1), when present, must agree with them.
//   Without T_cam_imu (camchain.yaml of a camera-only rig): i1 = c1, i2 = c2 and T_i1_i2_nominal =
//   T_c1_c2 = T_cn_cnm1^-1.
//   timeshift_cam_imu (t_imu = t_cam + shift, seconds) goes to StereoRig::timeshift_c1_i1_s / _c2_i2_s.
#include <optional>
#include <string>
#include <vector>

#include "flexstereo/common/camera.hpp"

namespace flexstereo::calib {

/// Kalibr imu.yaml (top level or under imu0), in the filter's names.
struct KalibrImu {
  double rate_hz = 0.0;                  // update_rate
  double gyro_noise_density = 0.0;       // gyroscope_noise_density [rad/s/sqrt(Hz)]
  double accel_noise_density = 0.0;      // accelerometer_noise_density [m/s^2/sqrt(Hz)]
  double gyro_bias_random_walk = 0.0;    // gyroscope_random_walk [rad/s^2/sqrt(Hz)]
  double accel_bias_random_walk = 0.0;   // accelerometer_random_walk [m/s^3/sqrt(Hz)]
};

struct KalibrCamchain {
  StereoRig rig;                         // rig.imus: kOne with T_cam_imu on both cameras, else kNone
  std::vector<std::string> notes;        // what was ignored or assumed, for the user
};

/// Throws ConfigError naming the file, the key and the problem.
KalibrCamchain read_kalibr_camchain(const std::string& path);
KalibrImu read_kalibr_imu(const std::string& path);

/// Filter parameter overlay: an `imu:` block with rate_hz, gyro_noise_density, accel_noise_density,
/// gyro_bias_random_walk, accel_bias_random_walk.
void write_filter_imu_overlay(const std::string& path, const KalibrImu& imu, const std::string& source);

/// How far the cameras may move from their calibration: per-axis sigma of the deviation of T_c1_c2.
/// A calibration says nothing of it, so it is the user's statement (0 = write no prior).
struct RigidPriorSigma {
  double rot_rad = 0.0;
  double pos_m = 0.0;
};

/// `flexstereo calib import-kalibr camchain.yaml [--imu imu.yaml] [--prior-sigma-deg D --prior-sigma-mm M]
/// --out DIR`: DIR/sensor.yaml, with --imu DIR/filter_imu.yaml, and with the sigmas DIR/prior.yaml, a
/// model of T_c1_c2 centred on the calibration. Returns the paths written.
std::vector<std::string> import_kalibr(const std::string& camchain, const std::string& imu_yaml,
                                       const std::string& out_dir, const RigidPriorSigma& prior_sigma = {});

}  // namespace flexstereo::calib
