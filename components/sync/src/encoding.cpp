#include "flexstereo/sync/encoding.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <stdexcept>

namespace flexstereo::sync {
namespace {

struct EncodingInfo {
  const char* name;
  int cv_type;       // type of the source view
  int bytes_per_px;  // per pixel, all channels
  int bayer_code;    // cv::COLOR_Bayer*2GRAY, or -1
};

// ROS names the 2x2 pattern from the top-left pixel; OpenCV names it from the second row's second and
// third pixels, so ROS RGGB is OpenCV's BG, and so on (as cv_bridge maps them).
const EncodingInfo kEncodings[] = {
    {"mono8", CV_8UC1, 1, -1},
    {"mono16", CV_16UC1, 2, -1},
    {"rgb8", CV_8UC3, 3, -1},
    {"bgr8", CV_8UC3, 3, -1},
    {"bayer_rggb8", CV_8UC1, 1, cv::COLOR_BayerBG2GRAY},
    {"bayer_bggr8", CV_8UC1, 1, cv::COLOR_BayerRG2GRAY},
    {"bayer_gbrg8", CV_8UC1, 1, cv::COLOR_BayerGR2GRAY},
    {"bayer_grbg8", CV_8UC1, 1, cv::COLOR_BayerGB2GRAY},
};

std::string joined_encodings() {
  std::string s;
  for (const auto& e : kEncodings) s += (s.empty() ? "" : ", ") + std::string(e.name);
  return s;
}

}  // namespace

const std::vector<std::string>& supported_encodings() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& e : kEncodings) v.emplace_back(e.name);
    return v;
  }();
  return names;
}

cv::Mat to_mono8(const RawImage& img, const ConvertOptions& o) {
  const EncodingInfo* enc = nullptr;
  for (const auto& e : kEncodings) {
    if (img.encoding == e.name) enc = &e;
  }
  if (!enc) throw std::invalid_argument("image encoding '" + img.encoding + "' not supported (" + joined_encodings() + ")");
  if (img.width == 0 || img.height == 0 || img.width > o.max_dimension_px || img.height > o.max_dimension_px) {
    throw std::invalid_argument("image size " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                                " outside 1.." + std::to_string(o.max_dimension_px) + " px");
  }
  const uint64_t row_bytes = uint64_t(img.width) * enc->bytes_per_px;
  if (img.step < row_bytes) {
    throw std::invalid_argument("image step " + std::to_string(img.step) + " B shorter than a " + img.encoding +
                                " row of " + std::to_string(row_bytes) + " B");
  }
  const uint64_t needed = uint64_t(img.step) * img.height;
  if (img.data == nullptr || img.size < needed) {
    throw std::invalid_argument("image data " + std::to_string(img.size) + " B shorter than step*height = " +
                                std::to_string(needed) + " B");
  }
  if (enc->bayer_code >= 0 && (img.width < 2 || img.height < 2)) {
    throw std::invalid_argument("a Bayer image needs at least 2x2 px, got " + std::to_string(img.width) + "x" +
                                std::to_string(img.height));
  }
  const cv::Mat view(static_cast<int>(img.height), static_cast<int>(img.width), enc->cv_type,
                     const_cast<uint8_t*>(img.data), img.step);
  cv::Mat out;
  const std::string& e = img.encoding;
  if (e == "mono8") {
    out = view.clone();
  } else if (e == "mono16") {
    if (!(o.mono16_max_value >= 1.0 && o.mono16_max_value <= 65535.0))
      throw std::invalid_argument("mono16_max_value must lie in [1, 65535]");
    cv::Mat v16 = view;
    if (img.is_bigendian) {
      v16 = view.clone();
      for (int r = 0; r < v16.rows; ++r) {
        auto* p = v16.ptr<uint16_t>(r);
        for (int c = 0; c < v16.cols; ++c) p[c] = static_cast<uint16_t>((p[c] >> 8) | (p[c] << 8));
      }
    }
    v16.convertTo(out, CV_8UC1, 255.0 / o.mono16_max_value);  // saturating
  } else if (e == "rgb8") {
    cv::cvtColor(view, out, cv::COLOR_RGB2GRAY);
  } else if (e == "bgr8") {
    cv::cvtColor(view, out, cv::COLOR_BGR2GRAY);
  } else {
    cv::cvtColor(view, out, enc->bayer_code);
  }
  return out;
}

}  // namespace flexstereo::sync
