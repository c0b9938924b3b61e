#pragma once
// Conversions between the stage libraries' types and the wire types. Every from_msg validates what came
// off the network and throws std::invalid_argument with the reason (size, encoding, NaN, ...).
#include <array>
#include <opencv2/core.hpp>
#include <string>

#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/camera.hpp"
#include "flexstereo/common/measurements.hpp"
#include "flexstereo/core/frames.hpp"
#include "flexstereo/core/messages.hpp"

namespace flexstereo::core {

geometry_msgs::msg::dds_::Pose_ to_pose_msg(const Pose& T);
Pose from_pose_msg(const geometry_msgs::msg::dds_::Pose_& m);
geometry_msgs::msg::dds_::Transform_ to_transform_msg(const Pose& T);
/// One TF edge: frame `child` in frame `parent` (T_parent_child), stamped t_ns.
msg::TransformStamped to_transform_stamped(const Pose& T_parent_child, const std::string& parent,
                                           const std::string& child, int64_t t_ns);
/// The rig's fixed edges for /tf_static: base_link -> i1 (when the rig has T_b_i1), i1 -> c1 and
/// i2 -> c2 optical frames (core/frames.hpp draws the whole tree).
msg::TFMessage static_transforms(const StereoRig& rig, const Frames& frames, int64_t t_ns);
Pose from_transform_msg(const geometry_msgs::msg::dds_::Transform_& m);

/// Our covariances are over [delta_theta, delta_p]; ROS orders PoseWithCovariance as [x y z rx ry rz].
std::array<double, 36> to_ros_covariance(const Mat6& cov_theta_p);
Mat6 from_ros_covariance(const std::array<double, 36>& ros);

/// mono8 (CV_8UC1), bgr8 (CV_8UC3) or 32FC1 (CV_32FC1) images; the data is copied.
msg::Image to_image_msg(const cv::Mat& img, int64_t t_ns, const std::string& frame_id);
/// A cv::Mat viewing the message's data (no copy; valid while the message lives). Validates encoding,
/// size and step against the data length.
cv::Mat view_image_msg(const msg::Image& m);

/// plumb_bob (5 coefficients, k3 = 0 if the camera has 4; zeros without distortion) or equidistant (4).
msg::CameraInfo to_camera_info_msg(const PinholeCamera& cam, int64_t t_ns, const std::string& frame_id);
/// Validates and converts a CameraInfo into a PinholeCamera with its distortion: `distortion_model`
/// plumb_bob (d of 4 or 5: k1 k2 p1 p2 [k3]), equidistant (4: k1..k4), or ""/none with all-zero d.
/// All-zero coefficients of any model give DistortionModel::kNone. Throws std::invalid_argument naming an
/// unsupported model (rational_polynomial, ...) or a wrong coefficient count.
PinholeCamera from_camera_info_msg(const msg::CameraInfo& m);

msg::Imu to_imu_msg(const ImuSample& s, const std::string& frame_id);
ImuSample from_imu_msg(const msg::Imu& m, RigId rig);

/// The message carries the model in rig frames: a T_c1_c2 model is re-expressed with `rig` first.
/// parent_frame/child_frame are `frames`' i1/i2.
msg::BaselinePrior to_prior_msg(const BaselinePrior& p, const StereoRig& rig, int64_t t_ns, const Frames& frames = {});
/// Throws std::invalid_argument when the model is malformed or has no baseline where the rig needs one.
BaselinePrior from_prior_msg(const msg::BaselinePrior& m);
/// The rig geometry the prior message carries: T_i1_c1, T_i2_c2, imus and T_i1_i2_nominal (the
/// identity for a shared IMU, else the prior's mean); the intrinsics are left default. Throws
/// std::invalid_argument on an `imus` other than 0, 1, 2.
StereoRig rig_from_prior_msg(const msg::BaselinePrior& m);

}  // namespace flexstereo::core
