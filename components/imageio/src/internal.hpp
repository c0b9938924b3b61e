#pragma once
// One decoder and encoder per format behind image_io.hpp; image_io.cpp picks them by magic bytes.
#include <string>

#include "flexstereo/imageio/image_io.hpp"

namespace flexstereo::imageio::detail {

/// ImageError("<name>: <reason>").
[[noreturn]] void fail(const std::string& name, const std::string& reason);

/// Throws when width × height is not a positive size within kMaxImagePixels.
void check_size(const std::string& name, const char* format, int64_t width, int64_t height);

cv::Mat decode_png(const uint8_t* data, size_t size, ReadMode mode, const std::string& name);
cv::Mat decode_jpeg(const uint8_t* data, size_t size, ReadMode mode, const std::string& name);
cv::Mat decode_pnm(const uint8_t* data, size_t size, ReadMode mode, const std::string& name);
cv::Mat decode_tiff(const uint8_t* data, size_t size, ReadMode mode, const std::string& name);

}  // namespace flexstereo::imageio::detail
