#pragma once
// Camera images as drivers publish them (sensor_msgs/Image fields, no DDS here) converted to the 8-bit
// grey (mono8) that a flexstereo StereoImagePair carries for vision and depth.
// Encodings: mono8, mono16, rgb8, bgr8, bayer_rggb8, bayer_bggr8, bayer_gbrg8, bayer_grbg8 (debayered
// with OpenCV's bilinear demosaicing straight to grey). Bad size, step, length or an unknown encoding
// throw std::invalid_argument with the reason; nothing is read out of bounds.
#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace flexstereo::sync {

/// A view of a sensor_msgs/Image; `data` must hold `size` bytes while the view is used.
struct RawImage {
  std::string encoding;
  uint32_t width = 0, height = 0;
  uint32_t step = 0;  // bytes per row
  bool is_bigendian = false;
  const uint8_t* data = nullptr;
  size_t size = 0;
};

struct ConvertOptions {
  /// mono16: the sensor value that maps to 255 (4095 for a 12-bit sensor with LSB-aligned data).
  double mono16_max_value = 65535.0;
  /// Largest accepted width or height (px): bounds what a corrupt header can make us allocate.
  uint32_t max_dimension_px = 16384;
};

/// The encodings to_mono8() accepts.
const std::vector<std::string>& supported_encodings();

/// A new CV_8UC1 image (own memory) from `img`.
cv::Mat to_mono8(const RawImage& img, const ConvertOptions& o = {});

}  // namespace flexstereo::sync
