#pragma once
// The topic types flexstereo publishes or subscribes, each mapped to its fastddsgen type support, plus
// stamp conversions. Include this (not the generated headers one by one) in components.
#include <cstdint>

#include "builtin_interfaces/msg/dds_/Time_PubSubTypes.h"
#include "diagnostic_msgs/msg/dds_/DiagnosticArray_PubSubTypes.h"
#include "flexstereo/core/participant.hpp"
#include "flexstereo_msgs/msg/dds_/BaselineEstimate_PubSubTypes.h"
#include "flexstereo_msgs/msg/dds_/BaselinePrior_PubSubTypes.h"
#include "flexstereo_msgs/msg/dds_/DepthSummary_PubSubTypes.h"
#include "flexstereo_msgs/msg/dds_/StereoImagePair_PubSubTypes.h"
#include "flexstereo_msgs/msg/dds_/VisualRelativePose_PubSubTypes.h"
#include "geometry_msgs/msg/dds_/PoseWithCovarianceStamped_PubSubTypes.h"
#include "geometry_msgs/msg/dds_/TransformStamped_PubSubTypes.h"
#include "rmw_dds_common/msg/dds_/ParticipantEntitiesInfo_PubSubTypes.h"
#include "rosgraph_msgs/msg/dds_/Clock_PubSubTypes.h"
#include "sensor_msgs/msg/dds_/CameraInfo_PubSubTypes.h"
#include "sensor_msgs/msg/dds_/CompressedImage_PubSubTypes.h"
#include "sensor_msgs/msg/dds_/Image_PubSubTypes.h"
#include "sensor_msgs/msg/dds_/Imu_PubSubTypes.h"
#include "sensor_msgs/msg/dds_/PointCloud2_PubSubTypes.h"
#include "stereo_msgs/msg/dds_/DisparityImage_PubSubTypes.h"
#include "tf2_msgs/msg/dds_/TFMessage_PubSubTypes.h"

#define FLEXSTEREO_TYPE_SUPPORT(NS, NAME)            \
  template <>                                        \
  struct flexstereo::core::TypeSupportOf<NS::NAME> { \
    using type = NS::NAME##PubSubType;               \
  };

FLEXSTEREO_TYPE_SUPPORT(builtin_interfaces::msg::dds_, Time_)
FLEXSTEREO_TYPE_SUPPORT(diagnostic_msgs::msg::dds_, DiagnosticArray_)
FLEXSTEREO_TYPE_SUPPORT(flexstereo_msgs::msg::dds_, BaselineEstimate_)
FLEXSTEREO_TYPE_SUPPORT(flexstereo_msgs::msg::dds_, BaselinePrior_)
FLEXSTEREO_TYPE_SUPPORT(flexstereo_msgs::msg::dds_, DepthSummary_)
FLEXSTEREO_TYPE_SUPPORT(flexstereo_msgs::msg::dds_, StereoImagePair_)
FLEXSTEREO_TYPE_SUPPORT(flexstereo_msgs::msg::dds_, VisualRelativePose_)
FLEXSTEREO_TYPE_SUPPORT(geometry_msgs::msg::dds_, PoseWithCovarianceStamped_)
FLEXSTEREO_TYPE_SUPPORT(geometry_msgs::msg::dds_, TransformStamped_)
FLEXSTEREO_TYPE_SUPPORT(rmw_dds_common::msg::dds_, ParticipantEntitiesInfo_)
FLEXSTEREO_TYPE_SUPPORT(rosgraph_msgs::msg::dds_, Clock_)
FLEXSTEREO_TYPE_SUPPORT(sensor_msgs::msg::dds_, CameraInfo_)
FLEXSTEREO_TYPE_SUPPORT(sensor_msgs::msg::dds_, CompressedImage_)
FLEXSTEREO_TYPE_SUPPORT(sensor_msgs::msg::dds_, Image_)
FLEXSTEREO_TYPE_SUPPORT(sensor_msgs::msg::dds_, Imu_)
FLEXSTEREO_TYPE_SUPPORT(sensor_msgs::msg::dds_, PointCloud2_)
FLEXSTEREO_TYPE_SUPPORT(stereo_msgs::msg::dds_, DisparityImage_)
FLEXSTEREO_TYPE_SUPPORT(tf2_msgs::msg::dds_, TFMessage_)

namespace flexstereo::msg {
using Time = builtin_interfaces::msg::dds_::Time_;
using DiagnosticArray = diagnostic_msgs::msg::dds_::DiagnosticArray_;
using DiagnosticStatus = diagnostic_msgs::msg::dds_::DiagnosticStatus_;
using KeyValue = diagnostic_msgs::msg::dds_::KeyValue_;
using BaselineEstimate = flexstereo_msgs::msg::dds_::BaselineEstimate_;
using BaselinePrior = flexstereo_msgs::msg::dds_::BaselinePrior_;
using DepthSummary = flexstereo_msgs::msg::dds_::DepthSummary_;
using StereoImagePair = flexstereo_msgs::msg::dds_::StereoImagePair_;
using VisualRelativePose = flexstereo_msgs::msg::dds_::VisualRelativePose_;
using PoseWithCovarianceStamped = geometry_msgs::msg::dds_::PoseWithCovarianceStamped_;
using TransformStamped = geometry_msgs::msg::dds_::TransformStamped_;
using ParticipantEntitiesInfo = rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_;
using Clock = rosgraph_msgs::msg::dds_::Clock_;
using CameraInfo = sensor_msgs::msg::dds_::CameraInfo_;
using CompressedImage = sensor_msgs::msg::dds_::CompressedImage_;
using Image = sensor_msgs::msg::dds_::Image_;
using Imu = sensor_msgs::msg::dds_::Imu_;
using PointCloud2 = sensor_msgs::msg::dds_::PointCloud2_;
using DisparityImage = stereo_msgs::msg::dds_::DisparityImage_;
using TFMessage = tf2_msgs::msg::dds_::TFMessage_;

inline Time to_time(int64_t t_ns) {
  Time t;
  // Floor division so negative stamps keep nanosec in [0, 1e9).
  int64_t sec = t_ns / 1000000000;
  int64_t nsec = t_ns % 1000000000;
  if (nsec < 0) {
    nsec += 1000000000;
    --sec;
  }
  t.sec(static_cast<int32_t>(sec));
  t.nanosec(static_cast<uint32_t>(nsec));
  return t;
}
inline int64_t to_ns(const Time& t) { return int64_t(t.sec()) * 1000000000 + int64_t(t.nanosec()); }
}  // namespace flexstereo::msg
