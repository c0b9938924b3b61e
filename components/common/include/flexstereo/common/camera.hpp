#pragma once
// Pinhole cameras and the two-rig geometry.
// Frames: camera frames c1 (left rig) and c2 (right rig) are optical (x right, y down, z forward);
// rig/IMU frames i1, i2 are body-aligned at rest (x forward, y left, z up). The toe-in lives in the
// fixed extrinsics T_i1_c1, T_i2_c2; the time-varying part is T_i1_i2 (the filter's state), and
//   T_c1_c2 = T_c1_i1 · T_i1_i2 · T_i2_c2   (design notes §2).
#include <string>

#include "flexstereo/common/config.hpp"
#include "flexstereo/common/geometry.hpp"

namespace flexstereo {

struct PinholeCamera {
  int width = 720;
  int height = 480;
  double fx = 500.0, fy = 500.0, cx = 359.5, cy = 239.5;

  Mat3 K() const;
  /// Pixel of a point in the camera frame; false if behind the camera.
  bool project(const Vec3& x_c, Eigen::Vector2d& uv) const;
  /// Unit bearing vector of a pixel.
  Vec3 bearing(const Eigen::Vector2d& uv) const;
  /// Throws ConfigError (naming `where`) when the intrinsics make no sense.
  void validate(const std::string& where) const;
  static PinholeCamera from_config(const ConfigNode& c);
  void to_yaml(YAML::Emitter& out) const;
};

struct StereoRig {
  PinholeCamera cam1, cam2;
  Pose T_i1_c1, T_i2_c2;  // fixed camera-IMU extrinsics
  Pose T_i1_i2_nominal;   // design (unflexed) relative pose of the rigs

  Pose T_c1_c2(const Pose& T_i1_i2) const { return T_i1_c1.inverse() * T_i1_i2 * T_i2_c2; }
  Pose T_i1_i2(const Pose& T_c1_c2) const { return T_i1_c1 * T_c1_c2 * T_i2_c2.inverse(); }

  /// The paper's rig: 3 m baseline along -y of rig 1, each camera toed in by `toe_in_rad` towards the
  /// other, f = 500 px at 720x480.
  static StereoRig paper_default(double baseline_m = 3.0, double toe_in_rad = 8.0 * M_PI / 180.0);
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
