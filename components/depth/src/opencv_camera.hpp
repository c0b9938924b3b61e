#pragma once
// A PinholeCamera's lens as OpenCV's functions take it; shared by the depth library's sources.
#include <opencv2/core.hpp>

#include "flexstereo/common/camera.hpp"

namespace flexstereo::depth::detail {

/// OpenCV distortion vector of a camera (empty Mat = none).
inline cv::Mat distortion_of(const PinholeCamera& c) {
  return c.has_distortion() ? cv::Mat(c.distortion, true).reshape(1, 1) : cv::Mat();
}

}  // namespace flexstereo::depth::detail
