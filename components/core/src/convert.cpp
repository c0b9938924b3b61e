#include "flexstereo/core/convert.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace flexstereo::core {

namespace gm = geometry_msgs::msg::dds_;

// The status enums travel as their values: they must be the messages' constants.
namespace vc = flexstereo_msgs::msg::dds_::VisualRelativePose_Constants;
namespace bc = flexstereo_msgs::msg::dds_::BaselineEstimate_Constants;
static_assert(uint8_t(VisionStatus::kAccepted) == vc::ACCEPTED && uint8_t(VisionStatus::kRejectedGate) == vc::REJECTED_GATE &&
              uint8_t(VisionStatus::kFeaturePoor) == vc::FEATURE_POOR && uint8_t(VisionStatus::kDegenerate) == vc::DEGENERATE &&
              uint8_t(VisionStatus::kInvalidInput) == vc::INVALID_INPUT);
static_assert(uint8_t(HealthStatus::kUninitialized) == bc::UNINITIALIZED && uint8_t(HealthStatus::kOk) == bc::OK &&
              uint8_t(HealthStatus::kDegraded) == bc::DEGRADED && uint8_t(HealthStatus::kReset) == bc::RESET);

gm::Pose_ to_pose_msg(const Pose& T) {
  gm::Pose_ m;
  m.position().x(T.p.x());
  m.position().y(T.p.y());
  m.position().z(T.p.z());
  m.orientation().w(T.q.w());
  m.orientation().x(T.q.x());
  m.orientation().y(T.q.y());
  m.orientation().z(T.q.z());
  return m;
}

static Pose checked_pose(const Quat& q, const Vec3& p, const char* what) {
  if (!q.coeffs().allFinite() || !p.allFinite()) throw std::invalid_argument(std::string(what) + " is not finite");
  const double n = q.norm();
  if (std::abs(n - 1.0) > 1e-3) throw std::invalid_argument(std::string(what) + " quaternion is not unit length");
  return Pose(q.normalized(), p);
}

Pose from_pose_msg(const gm::Pose_& m) {
  const auto& o = m.orientation();
  const auto& p = m.position();
  return checked_pose(Quat(o.w(), o.x(), o.y(), o.z()), Vec3(p.x(), p.y(), p.z()), "pose");
}

gm::Transform_ to_transform_msg(const Pose& T) {
  gm::Transform_ m;
  m.translation().x(T.p.x());
  m.translation().y(T.p.y());
  m.translation().z(T.p.z());
  m.rotation().w(T.q.w());
  m.rotation().x(T.q.x());
  m.rotation().y(T.q.y());
  m.rotation().z(T.q.z());
  return m;
}

Pose from_transform_msg(const gm::Transform_& m) {
  const auto& r = m.rotation();
  const auto& t = m.translation();
  return checked_pose(Quat(r.w(), r.x(), r.y(), r.z()), Vec3(t.x(), t.y(), t.z()), "transform");
}

std::array<double, 36> to_ros_covariance(const Mat6& c) {
  // Permutation [theta, p] -> [p, theta].
  static constexpr int perm[6] = {3, 4, 5, 0, 1, 2};
  std::array<double, 36> out{};
  for (int r = 0; r < 6; ++r)
    for (int k = 0; k < 6; ++k) out[r * 6 + k] = c(perm[r], perm[k]);
  return out;
}

Mat6 from_ros_covariance(const std::array<double, 36>& ros) {
  static constexpr int perm[6] = {3, 4, 5, 0, 1, 2};
  Mat6 c;
  for (int r = 0; r < 6; ++r)
    for (int k = 0; k < 6; ++k) c(perm[r], perm[k]) = ros[r * 6 + k];
  return c;
}

msg::Image to_image_msg(const cv::Mat& img, int64_t t_ns, const std::string& frame_id) {
  msg::Image m;
  m.header().stamp(msg::to_time(t_ns));
  m.header().frame_id(frame_id);
  switch (img.type()) {
    case CV_8UC1:
      m.encoding("mono8");
      break;
    case CV_8UC3:
      m.encoding("bgr8");
      break;
    case CV_32FC1:
      m.encoding("32FC1");
      break;
    case CV_16UC1:
      m.encoding("16UC1");
      break;
    default:
      throw std::invalid_argument("to_image_msg: unsupported cv::Mat type " + std::to_string(img.type()));
  }
  m.height(static_cast<uint32_t>(img.rows));
  m.width(static_cast<uint32_t>(img.cols));
  m.is_bigendian(0);
  const size_t row_bytes = img.cols * img.elemSize();
  m.step(static_cast<uint32_t>(row_bytes));
  m.data().resize(row_bytes * img.rows);
  if (img.isContinuous()) {
    std::memcpy(m.data().data(), img.data, m.data().size());
  } else {
    for (int r = 0; r < img.rows; ++r) std::memcpy(m.data().data() + r * row_bytes, img.ptr(r), row_bytes);
  }
  return m;
}

cv::Mat view_image_msg(const msg::Image& m) {
  int type = -1;
  size_t elem = 0;
  const std::string& e = m.encoding();
  if (e == "mono8" || e == "8UC1") {
    type = CV_8UC1;
    elem = 1;
  } else if (e == "bgr8" || e == "rgb8" || e == "8UC3") {
    type = CV_8UC3;
    elem = 3;
  } else if (e == "32FC1") {
    type = CV_32FC1;
    elem = 4;
  } else if (e == "16UC1" || e == "mono16") {
    type = CV_16UC1;
    elem = 2;
  } else
    throw std::invalid_argument("image encoding '" + e + "' not supported (mono8, bgr8, rgb8, 16UC1, 32FC1)");
  if (m.width() == 0 || m.height() == 0 || m.width() > 16384 || m.height() > 16384) {
    throw std::invalid_argument("image size " + std::to_string(m.width()) + "x" + std::to_string(m.height()) +
                                " is not sane");
  }
  if (m.step() < m.width() * elem)
    throw std::invalid_argument("image step " + std::to_string(m.step()) + " shorter than a row");
  if (m.data().size() < size_t(m.step()) * m.height()) {
    throw std::invalid_argument("image data truncated: " + std::to_string(m.data().size()) + " bytes < step*height " +
                                std::to_string(size_t(m.step()) * m.height()));
  }
  if (m.is_bigendian() && elem > 1 && type != CV_8UC3) throw std::invalid_argument("big-endian images not supported");
  return cv::Mat(static_cast<int>(m.height()), static_cast<int>(m.width()), type, const_cast<uint8_t*>(m.data().data()),
                 m.step());
}

msg::TransformStamped to_transform_stamped(const Pose& T_parent_child, const std::string& parent,
                                           const std::string& child, int64_t t_ns) {
  msg::TransformStamped t;
  t.header().stamp(msg::to_time(t_ns));
  t.header().frame_id(parent);
  t.child_frame_id(child);
  t.transform(to_transform_msg(T_parent_child));
  return t;
}

msg::TFMessage static_transforms(const StereoRig& rig, const Frames& f, int64_t t_ns) {
  msg::TFMessage m;
  if (rig.T_b_i1) m.transforms().push_back(to_transform_stamped(*rig.T_b_i1, f.base(), f.rig1(), t_ns));
  m.transforms().push_back(to_transform_stamped(rig.T_i1_c1, f.rig1(), f.cam1(), t_ns));
  m.transforms().push_back(to_transform_stamped(rig.T_i2_c2, f.rig2(), f.cam2(), t_ns));
  return m;
}

msg::CameraInfo to_camera_info_msg(const PinholeCamera& cam, int64_t t_ns, const std::string& frame_id) {
  msg::CameraInfo m;
  m.header().stamp(msg::to_time(t_ns));
  m.header().frame_id(frame_id);
  m.width(cam.width);
  m.height(cam.height);
  if (cam.distortion_model == DistortionModel::kEquidistant) {
    m.distortion_model("equidistant");
    m.d(cam.distortion);
  } else {
    // plumb_bob with 5 coefficients (k3 = 0 when the calibration has 4): what ROS tools expect.
    m.distortion_model("plumb_bob");
    std::vector<double> d = cam.distortion_model == DistortionModel::kRadTan ? cam.distortion : std::vector<double>{};
    d.resize(5, 0.0);
    m.d(d);
  }
  m.k({cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1});
  m.r({1, 0, 0, 0, 1, 0, 0, 0, 1});
  m.p({cam.fx, 0, cam.cx, 0, 0, cam.fy, cam.cy, 0, 0, 0, 1, 0});
  return m;
}

PinholeCamera from_camera_info_msg(const msg::CameraInfo& m) {
  PinholeCamera cam;
  try {
    cam.distortion_model = distortion_model_from_string(m.distortion_model());
  } catch (const ConfigError& e) {
    throw std::invalid_argument("camera_info " + m.header().frame_id() + ": " + e.what());
  }
  cam.distortion = m.d();
  // ROS drivers publish plumb_bob with five zeros for an undistorted camera: that is no distortion.
  // Non-zero coefficients (NaN included) are kept and checked against the model by validate() below.
  if (std::all_of(cam.distortion.begin(), cam.distortion.end(), [](double d) { return d == 0.0; })) {
    cam.distortion_model = DistortionModel::kNone;
    cam.distortion.clear();
  }
  cam.width = static_cast<int>(m.width());
  cam.height = static_cast<int>(m.height());
  cam.fx = m.k()[0];
  cam.fy = m.k()[4];
  cam.cx = m.k()[2];
  cam.cy = m.k()[5];
  try {
    cam.validate("camera_info " + m.header().frame_id());
  } catch (const std::exception& e) {
    throw std::invalid_argument(e.what());
  }
  return cam;
}

msg::Imu to_imu_msg(const ImuSample& s, const std::string& frame_id) {
  msg::Imu m;
  m.header().stamp(msg::to_time(s.t_ns));
  m.header().frame_id(frame_id);
  // No orientation estimate: ROS convention is covariance[0] = -1.
  m.orientation().w(1.0);
  std::array<double, 9> no_orientation{};
  no_orientation[0] = -1.0;
  m.orientation_covariance(no_orientation);
  m.angular_velocity().x(s.omega.x());
  m.angular_velocity().y(s.omega.y());
  m.angular_velocity().z(s.omega.z());
  m.linear_acceleration().x(s.specific_force.x());
  m.linear_acceleration().y(s.specific_force.y());
  m.linear_acceleration().z(s.specific_force.z());
  return m;
}

ImuSample from_imu_msg(const msg::Imu& m, RigId rig) {
  ImuSample s;
  s.rig = rig;
  s.t_ns = msg::to_ns(m.header().stamp());
  s.omega = Vec3(m.angular_velocity().x(), m.angular_velocity().y(), m.angular_velocity().z());
  s.specific_force = Vec3(m.linear_acceleration().x(), m.linear_acceleration().y(), m.linear_acceleration().z());
  // sensor_msgs/Imu: an all-zero covariance is "unknown", -1 in element 0 "not provided": both leave the
  // filter's configured densities; otherwise the diagonal's mean is the per-axis variance.
  auto variance = [](const std::array<double, 9>& c) {
    if (c[0] == 0.0 && c[4] == 0.0 && c[8] == 0.0) return 0.0;
    if (c[0] == -1.0) return 0.0;
    return (c[0] + c[4] + c[8]) / 3.0;  // a negative or NaN one is the filter's to reject
  };
  s.omega_variance = variance(m.angular_velocity_covariance());
  s.specific_force_variance = variance(m.linear_acceleration_covariance());
  return s;  // plausibility (NaN, saturation, stamps) is the filter's to judge and count
}

msg::BaselinePrior to_prior_msg(const BaselinePrior& p_any, const StereoRig& rig, int64_t t_ns, const Frames& frames) {
  const BaselinePrior p = p_any.in_rig_frames(rig);
  msg::BaselinePrior m;
  m.header().stamp(msg::to_time(t_ns));
  m.header().frame_id(frames.rig1());
  m.parent_frame(frames.rig1());
  m.child_frame(frames.rig2());
  m.mean_i1_i2(to_transform_msg(p.T_mu));
  m.sigma_rot_rad({p.sigma(0), p.sigma(1), p.sigma(2)});
  m.sigma_pos_m({p.sigma(3), p.sigma(4), p.sigma(5)});
  m.variance_inflation(p.variance_inflation);
  m.num_samples(static_cast<uint32_t>(p.num_samples));
  m.transform_i1_c1(to_transform_msg(rig.T_i1_c1));
  m.transform_i2_c2(to_transform_msg(rig.T_i2_c2));
  m.imus(static_cast<uint8_t>(rig.imus));
  std::array<double, 36> corr{};  // all zero: the diagonal model
  if (p.correlated()) {
    for (int i = 0; i < 36; ++i) corr[i] = p.correlation(i / 6, i % 6);
  }
  m.correlation(corr);
  const QuadraticWingTerms& q = p.quadratic;
  m.quadratic_axes(std::vector<uint8_t>(q.axes.begin(), q.axes.end()));
  m.quadratic_regressors(std::vector<uint8_t>(q.regressors.begin(), q.regressors.end()));
  m.quadratic_scale(q.scale);
  m.quadratic_coeffs(q.coeffs);
  m.quadratic_residual_sigma(q.residual_sigma);
  m.quadratic_residual_correlation(q.residual_correlation);
  return m;
}

BaselinePrior from_prior_msg(const msg::BaselinePrior& m) {
  BaselinePrior p;
  p.T_mu = from_transform_msg(m.mean_i1_i2());
  for (int i = 0; i < 3; ++i) {
    p.sigma(i) = m.sigma_rot_rad()[i];
    p.sigma(3 + i) = m.sigma_pos_m()[i];
  }
  p.variance_inflation = m.variance_inflation();
  p.num_samples = static_cast<int>(m.num_samples());
  const auto& corr = m.correlation();
  if (std::any_of(corr.begin(), corr.end(), [](double c) { return c != 0.0; })) {
    for (int i = 0; i < 36; ++i) p.correlation(i / 6, i % 6) = corr[i];
  }
  QuadraticWingTerms& q = p.quadratic;
  q.axes.assign(m.quadratic_axes().begin(), m.quadratic_axes().end());
  q.regressors.assign(m.quadratic_regressors().begin(), m.quadratic_regressors().end());
  q.scale = m.quadratic_scale();
  q.coeffs = m.quadratic_coeffs();
  q.residual_sigma = m.quadratic_residual_sigma();
  q.residual_correlation = m.quadratic_residual_correlation();
  const RigImus imus = rig_from_prior_msg(m).imus;  // throws std::invalid_argument itself
  try {
    p.validate("baseline prior message");
    p.validate_baseline("baseline prior message", imus);
  } catch (const std::exception& e) {
    throw std::invalid_argument(e.what());
  }
  return p;
}

StereoRig rig_from_prior_msg(const msg::BaselinePrior& m) {
  if (m.imus() > 2) throw std::invalid_argument("baseline prior message: imus " + std::to_string(m.imus()) + " is not 0, 1 or 2");
  StereoRig rig;
  rig.T_i1_c1 = from_transform_msg(m.transform_i1_c1());
  rig.T_i2_c2 = from_transform_msg(m.transform_i2_c2());
  rig.imus = static_cast<RigImus>(m.imus());
  rig.T_i1_i2_nominal = rig.imus == RigImus::kOne ? Pose::identity() : from_transform_msg(m.mean_i1_i2());
  return rig;
}

}  // namespace flexstereo::core
