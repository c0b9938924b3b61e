#pragma once
// The measurement types that cross stage boundaries (sim/dataset -> filter, vision -> filter).
#include <cstdint>
#include <optional>
#include <string>

#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/geometry.hpp"

namespace flexstereo {

/// Which rig an IMU sample comes from.
enum class RigId : uint8_t { kRig1 = 1, kRig2 = 2 };

/// One IMU reading in that IMU's own frame: angular rate [rad/s] and specific force [m/s^2], gravity
/// included (an IMU at rest reads +g on its up axis).
struct ImuSample {
  int64_t t_ns = 0;
  RigId rig = RigId::kRig1;
  Vec3 omega = Vec3::Zero();
  Vec3 specific_force = Vec3::Zero();
  // Per-axis variance of this reading when the driver reports one (sensor_msgs/Imu covariance
  // diagonal) [(rad/s)^2, (m/s^2)^2]; 0: the filter's configured noise densities apply.
  double omega_variance = 0.0;
  double specific_force_variance = 0.0;
};

/// Outcome of the vision relative-pose stage for one stereo pair. The values are
/// flexstereo_msgs/VisualRelativePose's `status` codes (ACCEPTED=0 ... INVALID_INPUT=4), and the filter's
/// health below is BaselineEstimate's `status` (UNINITIALIZED=0, OK=1, DEGRADED=2, RESET=3): the messages
/// carry the enums as they are; core/convert.cpp checks both against the generated constants at compile time.
enum class VisionStatus : uint8_t {
  kAccepted = 0,        // vision solution fused with the prior (MAP) and passed the k-sigma gate
  kRejectedGate = 1,    // solution beyond k sigma of the prior on some axis: prior substituted
  kFeaturePoor = 2,     // too few features/matches/inliers (sky, uniform ground): prior substituted
  kDegenerate = 3,      // geometry ill-conditioned (e.g. near-planar/near-pure-rotation): prior substituted
  kInvalidInput = 4,    // image size/encoding wrong: prior substituted
};
const char* to_string(VisionStatus s);  // "accepted" | "rejected_gate" | "feature_poor" | "degenerate" | "invalid_input"
/// The status of a message code; nullopt for a code the message does not define.
std::optional<VisionStatus> vision_status_from_code(uint8_t code);

/// The relative filter's health (BaselineEstimate `status`).
enum class HealthStatus : uint8_t { kUninitialized = 0, kOk = 1, kDegraded = 2, kReset = 3 };
const char* to_string(HealthStatus s);  // "ok" | "degraded" | "reset" | "uninitialized"
/// The status of a message code; nullopt for a code the message does not define.
std::optional<HealthStatus> health_status_from_code(uint8_t code);


/// A relative pose measurement for the EKF, at an image capture stamp, already in rig frames.
/// Vision gives rotation and translation *direction*; `T_i1_i2.p` carries the prior's scale
/// (|p| = |p_mu|), and `covariance` is over the local error [delta_theta (rad), delta_p (m)] of that
/// pose. When `from_vision` is false this is the prior pseudo-measurement (T_mu, Sigma_c).
/// `T_i1_i2`/`covariance` are the paper's MAP fusion with the prior (what visual_prior reports); a filter
/// that applies the prior itself must use the unfused `T_i1_i2_vision`/`covariance_vision` instead, or it
/// counts the prior twice (valid when from_vision).
struct RelativePoseMeasurement {
  int64_t t_ns = 0;
  Pose T_i1_i2;
  Mat6 covariance = Mat6::Identity();
  bool from_vision = false;
  VisionStatus status = VisionStatus::kFeaturePoor;
  int num_matches = 0;
  int num_inliers = 0;
  Vec6 gate_ratio = Vec6::Zero();  // per-axis (delta/sigma)^2 used by the k-sigma gate
  Pose T_i1_i2_vision;             // the vision solution alone (scale |p| = |p_mu|), before fusion
  Mat6 covariance_vision = Mat6::Identity();  // Sigma_v over [delta_theta, delta_p] of T_i1_i2_vision
  // T_i1_i2_vision holds a solution even though the prior's k-sigma gate rejected the fusion (a gust
  // flexes the wing beyond the calm-day model): the full filter gates it against its own prediction.
  bool raw_vision_valid = false;
};


}  // namespace flexstereo
