// CDR off the network: the first byte picks the message type, the rest is the serialized payload
// (encapsulation included) as a DataReader hands it to the type support. fastddsgen's
// PubSubType::deserialize runs first, then what our components do with the sample: the validating
// conversions of components/core convert.hpp, and for IMU and vision the filter's input gating.
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstring>
#include <memory>
#include <stdexcept>

#include "flexstereo/core/convert.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/filter/relative_ekf.hpp"

using namespace flexstereo;

namespace {

BaselinePrior wing_prior() {
  BaselinePrior p;
  p.T_mu = Pose(Quat::Identity(), Vec3(0, -3, 0));
  return p;
}

filter::RelativeEkf& ekf() {
  static filter::RelativeEkf f(wing_prior(), filter::RelativeEkfOptions{});
  return f;
}

/// Deserializes into `out`; false when the type support rejects the bytes (what Fast DDS then drops).
template <class MsgT>
bool deserialize(const uint8_t* d, size_t n, MsgT& out) {
  typename core::TypeSupportOf<MsgT>::type ts;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(n));
  if (n) std::memcpy(payload.data, d, n);
  payload.length = static_cast<uint32_t>(n);
  return ts.deserialize(&payload, &out);
}

template <class MsgT, class F>
void check(const uint8_t* d, size_t n, F&& validate) {
  auto m = std::make_unique<MsgT>();
  if (!deserialize(d, n, *m)) return;
  try {
    validate(*m);
  } catch (const std::invalid_argument&) {
    // the documented rejection: the component reports it on /diagnostics
  }
}

void image(const msg::Image& m) {
  const cv::Mat v = core::view_image_msg(m);
  volatile uint8_t sink = 0;  // touch the last byte of the view: it must lie inside the data
  if (!v.empty()) sink = *(v.ptr<uint8_t>(v.rows - 1) + v.cols * v.elemSize() - 1);
  (void)sink;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t* d = data + 1;
  const size_t n = size - 1;
  switch (data[0] % 10) {
    case 0:
      check<msg::Imu>(d, n, [](const msg::Imu& m) { ekf().add_imu(core::from_imu_msg(m, RigId::kRig1)); });
      break;
    case 1: check<msg::Image>(d, n, image); break;
    case 2: check<msg::CameraInfo>(d, n, [](const msg::CameraInfo& m) { core::from_camera_info_msg(m); }); break;
    case 3:
      check<msg::StereoImagePair>(d, n, [](const msg::StereoImagePair& m) {
        image(m.left());
        image(m.right());
        core::from_camera_info_msg(m.left_info());
        core::from_camera_info_msg(m.right_info());
      });
      break;
    case 4:
      check<msg::BaselinePrior>(d, n, [](const msg::BaselinePrior& m) {
        core::from_prior_msg(m);
        core::rig_from_prior_msg(m);
      });
      break;
    case 5:
      // As baseline_filter::on_vision builds the measurement.
      check<msg::VisualRelativePose>(d, n, [](const msg::VisualRelativePose& m) {
        RelativePoseMeasurement meas;
        meas.t_ns = msg::to_ns(m.stamp_pair());
        meas.T_i1_i2 = core::from_pose_msg(m.pose_i1_i2());
        meas.covariance = core::from_ros_covariance(m.pose_i1_i2_covariance());
        meas.T_i1_i2_vision = core::from_pose_msg(m.pose_i1_i2_vision());
        meas.covariance_vision = core::from_ros_covariance(m.pose_i1_i2_vision_covariance());
        meas.status = static_cast<VisionStatus>(m.status());
        meas.from_vision = meas.status == VisionStatus::kAccepted;
        ekf().add_measurement(meas);
      });
      break;
    case 6:
      check<msg::BaselineEstimate>(d, n, [](const msg::BaselineEstimate& m) {
        core::from_pose_msg(m.pose_c1_c2().pose());
        core::from_pose_msg(m.pose_i1_i2().pose());
      });
      break;
    case 7:
      check<msg::TFMessage>(d, n, [](const msg::TFMessage& m) {
        for (const auto& t : m.transforms()) core::from_transform_msg(t.transform());
      });
      break;
    case 8: check<msg::DiagnosticArray>(d, n, [](const msg::DiagnosticArray&) {}); break;
    case 9: check<msg::ParticipantEntitiesInfo>(d, n, [](const msg::ParticipantEntitiesInfo&) {}); break;
  }
  return 0;
}
