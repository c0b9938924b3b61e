#pragma once
// Pinhole cameras and the two-rig geometry.
// Frames: camera frames c1 (left rig) and c2 (right rig) are optical (x right, y down, z forward);
// rig/IMU frames i1, i2 are body-aligned at rest (x forward, y left, z up). The toe-in lives in the
// fixed extrinsics T_i1_c1, T_i2_c2; the time-varying part is T_i1_i2 (the filter's state), and
//   T_c1_c2 = T_c1_i1 · T_i1_i2 · T_i2_c2   (docs/conventions.md).
#include <optional>
#include <string>
#include <vector>

#include "flexstereo/common/config.hpp"
#include "flexstereo/common/geometry.hpp"

namespace flexstereo {

/// Lens distortion of a camera. kRadTan is ROS's plumb_bob / Kalibr's radtan / OpenCV's default model;
/// kEquidistant is Kalibr's equidistant / OpenCV's fisheye model. This library only stores the
/// coefficients: each stage undistorts with OpenCV itself (docs/real-data.md).
enum class DistortionModel { kNone, kRadTan, kEquidistant };
/// "none" | "radtan" | "equidistant".
const char* to_string(DistortionModel m);
/// Accepts "none" (and ""), "radtan"/"plumb_bob"/"radial-tangential", "equidistant"/"fisheye";
/// throws ConfigError naming any other model.
DistortionModel distortion_model_from_string(const std::string& s);
/// Number of coefficients a model accepts: radtan 4 or 5, equidistant 4, none 0 (or all-zero of any
/// length up to 5). Throws ConfigError (prefixed with `where`) naming the model and the count otherwise.
void validate_distortion(DistortionModel m, const std::vector<double>& d, const std::string& where);

struct PinholeCamera {
  int width = 720;
  int height = 480;
  double fx = 500.0, fy = 500.0, cx = 359.5, cy = 239.5;
  DistortionModel distortion_model = DistortionModel::kNone;
  /// OpenCV order. radtan: k1 k2 p1 p2 [k3]; equidistant: k1 k2 k3 k4. Images are raw (distorted);
  /// project()/bearing() below are the ideal pinhole only.
  std::vector<double> distortion;

  /// Model is not kNone and some coefficient is non-zero.
  bool has_distortion() const;
  Mat3 K() const;
  /// Pixel of a point in the camera frame (ideal pinhole, no distortion); false if behind the camera.
  bool project(const Vec3& x_c, Eigen::Vector2d& uv) const;
  /// Unit bearing vector of an undistorted pixel (ideal pinhole).
  Vec3 bearing(const Eigen::Vector2d& uv) const;
  /// Throws ConfigError (naming `where`) when the intrinsics or the distortion make no sense.
  void validate(const std::string& where) const;
  /// Keys: camera_model (pinhole), resolution, intrinsics, distortion_model (default radtan when
  /// coefficients are given, else none), distortion_coefficients.
  static PinholeCamera from_config(const ConfigNode& c);
  void to_yaml(YAML::Emitter& out) const;
};

/// The rig's shape: how many IMUs it has. kTwo: one IMU on each camera (the paper's wing-tip rigs).
/// kOne: both cameras share one IMU, so i1 = i2 is that IMU and T_i1_i2_nominal = I; T_i2_c2 is camera
/// 2's calibrated extrinsic, and "i2" is the frame rigidly attached to camera 2 that coincides with the
/// IMU when the rig is unflexed. kNone: no IMU, i1 = c1 and i2 = c2. With fewer than two IMUs the
/// relative IMU filter has nothing to run on (docs/filter.md, "Rigs with fewer than two IMUs").
enum class RigImus { kNone = 0, kOne = 1, kTwo = 2 };

struct StereoRig {
  PinholeCamera cam1, cam2;
  Pose T_i1_c1, T_i2_c2;  // fixed camera-IMU extrinsics
  Pose T_i1_i2_nominal;   // design (unflexed) relative pose of the rigs
  RigImus imus = RigImus::kTwo;  // sensor.yaml `imus: 2 | 1 | 0`
  /// Camera-IMU clock offsets as Kalibr's timeshift_cam_imu: t_imu = t_cam + shift [s] (0: same clock).
  /// sensor.yaml key `timeshift_cam_imu_s: [cam0, cam1]`, written only when non-zero.
  double timeshift_c1_i1_s = 0.0, timeshift_c2_i2_s = 0.0;
  /// Rig 1's unflexed mount on the aircraft body (REP-105 base_link: x forward, y left, z up), only
  /// for the TF tree (base_link -> i1 on /tf_static); nothing estimates the wing's flex against the
  /// body. sensor.yaml key `T_b_i1`, optional: without it the tree is rooted at i1.
  std::optional<Pose> T_b_i1;

  Pose T_c1_c2(const Pose& T_i1_i2) const { return T_i1_c1.inverse() * T_i1_i2 * T_i2_c2; }
  Pose T_i1_i2(const Pose& T_c1_c2) const { return T_i1_c1 * T_c1_c2 * T_i2_c2.inverse(); }

  /// The paper's rig: 3 m baseline along -y of rig 1, each camera toed in by `toe_in_rad` towards the
  /// other, f = 500 px at 720x480; the rigs sit symmetrically about the body's centre line.
  static StereoRig paper_default(double baseline_m = 3.0, double toe_in_rad = 8.0 * M_PI / 180.0);
  /// Throws ConfigError (naming `where`) when the frames contradict `imus`: two IMUs at one place
  /// (T_i1_i2_nominal without baseline), one IMU with T_i1_i2_nominal != I, no IMU with T_i1_c1 or
  /// T_i2_c2 != I.
  void validate_imus(const std::string& where) const;
  /// Reads/writes the `sensor.yaml` layout (see docs/dataset.md).
  static StereoRig load(const std::string& path);
  static StereoRig from_config(const ConfigNode& c);
  void save(const std::string& path) const;
  void to_yaml(YAML::Emitter& out) const;
};

/// Rotation from the optical camera frame to the body-aligned rig frame (no toe-in).
Quat q_rig_optical();

void pose_to_yaml(YAML::Emitter& out, const Pose& T);
/// Reads {p: [x,y,z], q: [w,x,y,z]}.
Pose pose_from_config(const ConfigNode& c);

}  // namespace flexstereo
