#include "sensor_publishers.hpp"

#include "flexstereo/core/convert.hpp"

namespace flexstereo::sim {

SensorPublishers::SensorPublishers(core::Context& ctx, const StereoRig& rig, bool ground_truth) : rig_(rig) {
  imu1_ = ctx.create_publisher<msg::Imu>("imu1", "sensor");
  imu2_ = ctx.create_publisher<msg::Imu>("imu2", "sensor");
  pair_ = ctx.create_publisher<msg::StereoImagePair>("stereo/pair", "image_pair");
  if (ground_truth) {
    gt_i_ = ctx.create_publisher<msg::PoseWithCovarianceStamped>("ground_truth/pose_i1_i2", "state");
    gt_c_ = ctx.create_publisher<msg::PoseWithCovarianceStamped>("ground_truth/pose_c1_c2", "state");
  }
}

void SensorPublishers::imu(const ImuSample& s) {
  if (s.rig == RigId::kRig1) {
    imu1_->publish(core::to_imu_msg(s, core::kFrameRig1));
  } else {
    imu2_->publish(core::to_imu_msg(s, core::kFrameRig2));
  }
}

void SensorPublishers::pair(int64_t t_ns, const cv::Mat& left, const cv::Mat& right) {
  msg::StereoImagePair m;
  m.header().stamp(msg::to_time(t_ns));
  m.header().frame_id(core::kFrameCam1);
  m.stamp_left(msg::to_time(t_ns));
  m.stamp_right(msg::to_time(t_ns));  // globally shuttered, synchronised cameras
  m.left(core::to_image_msg(left, t_ns, core::kFrameCam1));
  m.right(core::to_image_msg(right, t_ns, core::kFrameCam2));
  m.left_info(core::to_camera_info_msg(rig_.cam1, t_ns, core::kFrameCam1));
  m.right_info(core::to_camera_info_msg(rig_.cam2, t_ns, core::kFrameCam2));
  pair_->publish(m);
}

void SensorPublishers::ground_truth(int64_t t_ns, const Pose& T_i1_i2) {
  if (!gt_i_) return;
  msg::PoseWithCovarianceStamped m;
  m.header().stamp(msg::to_time(t_ns));
  m.header().frame_id(core::kFrameRig1);
  m.pose().pose(core::to_pose_msg(T_i1_i2));
  gt_i_->publish(m);
  m.header().frame_id(core::kFrameCam1);
  m.pose().pose(core::to_pose_msg(rig_.T_c1_c2(T_i1_i2)));
  gt_c_->publish(m);
}

}  // namespace flexstereo::sim
