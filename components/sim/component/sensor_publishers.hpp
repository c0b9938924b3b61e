#pragma once
// The topics a sensor source (dataset player, live simulator, a real rig driver) publishes, in one place
// so every source looks the same on the wire:
//   imu1, imu2                  sensor_msgs/Imu            sensor       (frames i1, i2)
//   stereo/pair                 flexstereo_msgs/StereoImagePair  image_pair (c1/c2, both CameraInfos)
//   ground_truth/pose_i1_i2     geometry_msgs/PoseWithCovarianceStamped  state (simulated data only)
//   ground_truth/pose_c1_c2     geometry_msgs/PoseWithCovarianceStamped  state
//   /clock                      rosgraph_msgs/Clock        clock        (the data's time, for use_sim_time)
// Parameters of the source component read here: `publish_clock` (true), `clock_rate_hz` (100: /clock
// advances at most this often, and with every sample when slower), `stamps`: `source` (as recorded or
// simulated: a simulated flight starts at t = 0, i.e. 1970) or `wall` (every stamp shifted by one
// offset so the first sample is stamped with the wall clock: time-windowed plots of a replay show it).
// Calls come from one thread (the source's playback thread).
#include <memory>
#include <opencv2/core.hpp>

#include "flexstereo/common/camera.hpp"
#include "flexstereo/common/measurements.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/messages.hpp"

namespace flexstereo::sim {

class SensorPublishers {
 public:
  SensorPublishers(core::Context& ctx, const StereoRig& rig, bool ground_truth);
  void imu(const ImuSample& s);
  void pair(int64_t t_ns, const cv::Mat& left, const cv::Mat& right);
  void ground_truth(int64_t t_ns, const Pose& T_i1_i2);
  /// Readers matched on the stereo pair topic (used to wait for the pipeline before playing).
  size_t pair_subscribers() const { return pair_->matched(); }
  /// Stereo-pair readers on the domain that are not in this process (from discovery).
  size_t pair_subscribers_elsewhere() const;
  uint64_t pairs_published() const { return pair_->published(); }
  /// Paces "as fast as consumers take it": waits until every pair reader acknowledged the last pair.
  bool wait_pair_acknowledged(std::chrono::milliseconds timeout) { return pair_->wait_for_acknowledgments(timeout); }

 private:
  /// The published stamp of source time t; also advances /clock.
  int64_t stamp(int64_t t_ns);

  core::Participant& participant_;
  StereoRig rig_;
  core::Frames frames_;
  bool wall_stamps_ = false, have_offset_ = false, have_clock_ = false;
  int64_t offset_ns_ = 0, clock_period_ns_ = 0, last_clock_ns_ = 0;
  std::unique_ptr<core::Publisher<msg::Clock>> clock_;
  std::unique_ptr<core::Publisher<msg::Imu>> imu1_, imu2_;
  std::unique_ptr<core::Publisher<msg::StereoImagePair>> pair_;
  std::unique_ptr<core::Publisher<msg::PoseWithCovarianceStamped>> gt_i_, gt_c_;
};

}  // namespace flexstereo::sim
