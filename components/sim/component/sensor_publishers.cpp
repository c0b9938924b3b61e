#include "sensor_publishers.hpp"

#include "flexstereo/core/convert.hpp"

namespace flexstereo::sim {

SensorPublishers::SensorPublishers(core::Context& ctx, const StereoRig& rig, bool ground_truth) : participant_(ctx.participant()), rig_(rig), frames_(ctx.frames()) {
  imu1_ = ctx.create_publisher<msg::Imu>("imu1", "sensor");
  imu2_ = ctx.create_publisher<msg::Imu>("imu2", "sensor");
  pair_ = ctx.create_publisher<msg::StereoImagePair>("stereo/pair", "image_pair");
  const ConfigNode& p = ctx.params();
  const std::string stamps = p.get<std::string>("stamps", "source");
  if (stamps != "source" && stamps != "wall") throw p.error("stamps", "must be `source` or `wall`, not '" + stamps + "'");
  wall_stamps_ = stamps == "wall";
  if (p.get<bool>("publish_clock", true)) {
    clock_ = ctx.create_publisher<msg::Clock>("/clock", "clock");
    clock_period_ns_ = static_cast<int64_t>(1e9 / p.get_in_range("clock_rate_hz", 100.0, 0.1, 10000.0));
  }
  if (ground_truth) {
    gt_i_ = ctx.create_publisher<msg::PoseWithCovarianceStamped>("ground_truth/pose_i1_i2", "state");
    gt_c_ = ctx.create_publisher<msg::PoseWithCovarianceStamped>("ground_truth/pose_c1_c2", "state");
  }
}

size_t SensorPublishers::pair_subscribers_elsewhere() const {
  size_t n = 0;
  for (const core::EndpointInfo& e : participant_.topic_graph().endpoints())
    n += !e.writer && !e.local && e.ros_topic == pair_->ros_topic();
  return n;
}

int64_t SensorPublishers::stamp(int64_t t_ns) {
  if (!have_offset_) {
    offset_ns_ = wall_stamps_ ? core::Context::now_ns() - t_ns : 0;
    have_offset_ = true;
  }
  const int64_t t = t_ns + offset_ns_;
  if (clock_ && (!have_clock_ || t - last_clock_ns_ >= clock_period_ns_)) {
    have_clock_ = true;
    last_clock_ns_ = t;
    msg::Clock c;
    c.clock(msg::to_time(t));
    clock_->publish(c);
  }
  return t;
}

void SensorPublishers::imu(const ImuSample& sample) {
  ImuSample s = sample;
  s.t_ns = stamp(s.t_ns);
  if (s.rig == RigId::kRig1) {
    imu1_->publish(core::to_imu_msg(s, frames_.rig1()));
  } else {
    imu2_->publish(core::to_imu_msg(s, frames_.rig2()));
  }
}

void SensorPublishers::pair(int64_t source_t_ns, const cv::Mat& left, const cv::Mat& right) {
  const int64_t t_ns = stamp(source_t_ns);
  msg::StereoImagePair m;
  m.header().stamp(msg::to_time(t_ns));
  m.header().frame_id(frames_.cam1());
  m.stamp_left(msg::to_time(t_ns));
  m.stamp_right(msg::to_time(t_ns));  // globally shuttered, synchronised cameras
  m.left(core::to_image_msg(left, t_ns, frames_.cam1()));
  m.right(core::to_image_msg(right, t_ns, frames_.cam2()));
  m.left_info(core::to_camera_info_msg(rig_.cam1, t_ns, frames_.cam1()));
  m.right_info(core::to_camera_info_msg(rig_.cam2, t_ns, frames_.cam2()));
  pair_->publish(m);
}

void SensorPublishers::ground_truth(int64_t source_t_ns, const Pose& T_i1_i2) {
  if (!gt_i_) return;
  const int64_t t_ns = stamp(source_t_ns);
  msg::PoseWithCovarianceStamped m;
  m.header().stamp(msg::to_time(t_ns));
  m.header().frame_id(frames_.rig1());
  m.pose().pose(core::to_pose_msg(T_i1_i2));
  gt_i_->publish(m);
  m.header().frame_id(frames_.cam1());
  m.pose().pose(core::to_pose_msg(rig_.T_c1_c2(T_i1_i2)));
  gt_c_->publish(m);
}

}  // namespace flexstereo::sim
