#pragma once
// The topics a sensor source (dataset player, live simulator, a real rig driver) publishes, in one place
// so every source looks the same on the wire:
//   imu1, imu2                  sensor_msgs/Imu            sensor       (frames i1, i2)
//   stereo/pair                 flexstereo_msgs/StereoImagePair  image_pair (c1/c2, both CameraInfos)
//   ground_truth/pose_i1_i2     geometry_msgs/PoseWithCovarianceStamped  state (simulated data only)
//   ground_truth/pose_c1_c2     geometry_msgs/PoseWithCovarianceStamped  state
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
  uint64_t pairs_published() const { return pair_->published(); }
  /// Paces "as fast as consumers take it": waits until every pair reader acknowledged the last pair.
  bool wait_pair_acknowledged(std::chrono::milliseconds timeout) { return pair_->wait_for_acknowledgments(timeout); }

 private:
  StereoRig rig_;
  std::unique_ptr<core::Publisher<msg::Imu>> imu1_, imu2_;
  std::unique_ptr<core::Publisher<msg::StereoImagePair>> pair_;
  std::unique_ptr<core::Publisher<msg::PoseWithCovarianceStamped>> gt_i_, gt_c_;
};

}  // namespace flexstereo::sim
