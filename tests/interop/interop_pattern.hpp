#pragma once
// Fast DDS twin of cyclone_pattern.h (keep the two in the same field order): the k-th number in field
// order is seed*1000 + k cast to the field type, images are 720x480 mono8 with data[i] = (i*31 + k) mod 256.
#include <cstdint>
#include <string>

#include "flexstereo_msgs/msg/dds_/BaselineEstimate_.h"
#include "flexstereo_msgs/msg/dds_/StereoImagePair_.h"
#include "sensor_msgs/msg/dds_/Imu_.h"

namespace interop {

struct Pat {
  long seed;
  long k = 0;
  long next() { return seed * 1000 + k++; }
  template <class T>
  void num(T& v) { v = static_cast<T>(next()); }
  template <class A>
  void arr(A& a) {
    for (auto& e : a) num(e);
  }
};

inline void fill(Pat& p, builtin_interfaces::msg::dds_::Time_& t) {
  p.num(t.sec());
  p.num(t.nanosec());
}
inline void fill(Pat& p, std_msgs::msg::dds_::Header_& h) {
  fill(p, h.stamp());
  h.frame_id("frame_" + std::to_string(p.seed));
}
inline void fill(Pat& p, geometry_msgs::msg::dds_::Vector3_& v) {
  p.num(v.x());
  p.num(v.y());
  p.num(v.z());
}
inline void fill(Pat& p, geometry_msgs::msg::dds_::Quaternion_& q) {
  p.num(q.x());
  p.num(q.y());
  p.num(q.z());
  p.num(q.w());
}
inline void fill(Pat& p, geometry_msgs::msg::dds_::PoseWithCovariance_& c) {
  p.num(c.pose().position().x());
  p.num(c.pose().position().y());
  p.num(c.pose().position().z());
  fill(p, c.pose().orientation());
  p.arr(c.covariance());
}
inline void fill(Pat& p, sensor_msgs::msg::dds_::Imu_& m) {
  fill(p, m.header());
  fill(p, m.orientation());
  p.arr(m.orientation_covariance());
  fill(p, m.angular_velocity());
  p.arr(m.angular_velocity_covariance());
  fill(p, m.linear_acceleration());
  p.arr(m.linear_acceleration_covariance());
}
inline void fill(Pat& p, flexstereo_msgs::msg::dds_::BaselineEstimate_& m) {
  fill(p, m.header());
  fill(p, m.pose_c1_c2());
  fill(p, m.pose_i1_i2());
  fill(p, m.v());
  fill(p, m.omega_i1());
  fill(p, m.omega_i2());
  p.num(m.sources());
  p.num(m.status());
  p.num(m.nis_vision());
  p.num(m.max_sigma_rot_rad());
  p.num(m.max_sigma_pos_m());
  p.num(m.imu_rejected());
  p.num(m.vision_rejected());
  p.num(m.resets());
  m.mode("full");
}
constexpr uint32_t kWidth = 720, kHeight = 480;
inline void fill(Pat& p, sensor_msgs::msg::dds_::Image_& m) {
  fill(p, m.header());
  m.height(kHeight);
  m.width(kWidth);
  m.encoding("mono8");
  m.is_bigendian(0);
  m.step(kWidth);
  const long k0 = p.next();
  m.data().resize(std::size_t{kWidth} * kHeight);
  for (std::size_t i = 0; i < m.data().size(); ++i)
    m.data()[i] = static_cast<uint8_t>(i * 31u + static_cast<unsigned long>(k0));
}
inline void fill(Pat& p, sensor_msgs::msg::dds_::CameraInfo_& m) {
  fill(p, m.header());
  p.num(m.height());
  p.num(m.width());
  m.distortion_model("plumb_bob");
  m.d().resize(5);
  p.arr(m.d());
  p.arr(m.k());
  p.arr(m.r());
  p.arr(m.p());
  p.num(m.binning_x());
  p.num(m.binning_y());
  p.num(m.roi().x_offset());
  p.num(m.roi().y_offset());
  p.num(m.roi().height());
  p.num(m.roi().width());
  m.roi().do_rectify(true);
}
inline void fill(Pat& p, flexstereo_msgs::msg::dds_::StereoImagePair_& m) {
  fill(p, m.header());
  fill(p, m.stamp_left());
  fill(p, m.stamp_right());
  fill(p, m.left());
  fill(p, m.right());
  fill(p, m.left_info());
  fill(p, m.right_info());
}

}  // namespace interop
