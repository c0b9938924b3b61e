// Format detection, file access and the small PNM (P5/P6) reader.
#include "flexstereo/imageio/image_io.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgproc.hpp>

#include "internal.hpp"

namespace flexstereo::imageio {
namespace detail {

void fail(const std::string& name, const std::string& reason) { throw ImageError(name + ": " + reason); }

void check_size(const std::string& name, const char* format, int64_t width, int64_t height) {
  if (width <= 0 || height <= 0 || width > kMaxImagePixels / height) {
    fail(name, std::string(format) + " size " + std::to_string(width) + "x" + std::to_string(height) +
                   " is empty or above the " + std::to_string(kMaxImagePixels) + "-pixel limit");
  }
}

namespace {

bool is_pnm_space(uint8_t c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

/// Header fields of a binary PNM: whitespace and '#' comments, then a decimal number.
class PnmHeader {
 public:
  PnmHeader(const uint8_t* data, size_t size, const std::string& name) : d_(data), n_(size), name_(name) {}

  int64_t number(const char* what) {
    while (pos_ < n_ && (is_pnm_space(d_[pos_]) || d_[pos_] == '#')) {
      if (d_[pos_] == '#') {
        while (pos_ < n_ && d_[pos_] != '\n' && d_[pos_] != '\r') ++pos_;
      } else {
        ++pos_;
      }
    }
    if (pos_ >= n_ || d_[pos_] < '0' || d_[pos_] > '9') fail(name_, std::string("PNM header: bad or missing ") + what);
    int64_t v = 0;
    while (pos_ < n_ && d_[pos_] >= '0' && d_[pos_] <= '9') {
      v = v * 10 + (d_[pos_++] - '0');
      if (v > kMaxImagePixels) fail(name_, std::string("PNM header: ") + what + " too large");
    }
    return v;
  }

  /// Exactly one whitespace byte separates maxval from the samples.
  size_t data_start() {
    if (pos_ >= n_ || !is_pnm_space(d_[pos_])) fail(name_, "PNM header: no whitespace after maxval");
    return pos_ + 1;
  }

 private:
  const uint8_t* d_;
  size_t n_;
  const std::string& name_;
  size_t pos_ = 2;  // after "P5" / "P6"
};

}  // namespace

cv::Mat decode_pnm(const uint8_t* data, size_t size, ReadMode mode, const std::string& name) {
  const bool colour = data[1] == '6';
  PnmHeader header(data, size, name);
  const int64_t width = header.number("width");
  const int64_t height = header.number("height");
  const int64_t maxval = header.number("maxval");
  const size_t start = header.data_start();
  check_size(name, "PNM", width, height);
  constexpr int64_t kMaxPnmMaxval = 65535;
  if (maxval < 1 || maxval > kMaxPnmMaxval) {
    fail(name, "PNM maxval " + std::to_string(maxval) + " outside 1.." + std::to_string(kMaxPnmMaxval));
  }
  const bool wide = maxval > 255;
  const int channels = colour ? 3 : 1;
  const size_t need = size_t(width) * size_t(height) * channels * (wide ? 2 : 1);
  if (size - start < need) {
    fail(name, "truncated PNM: the header says " + std::to_string(width) + "x" + std::to_string(height) + " (" +
                   std::to_string(need) + " bytes of samples), the file has " + std::to_string(size - start));
  }
  cv::Mat m(int(height), int(width), CV_MAKETYPE(wide ? CV_16U : CV_8U, channels));
  const uint8_t* src = data + start;
  if (wide) {
    // Samples are big-endian.
    for (int r = 0; r < m.rows; ++r) {
      uint16_t* row = m.ptr<uint16_t>(r);
      for (int i = 0; i < m.cols * channels; ++i, src += 2) row[i] = uint16_t(src[0] << 8 | src[1]);
    }
  } else {
    for (int r = 0; r < m.rows; ++r, src += size_t(m.cols) * channels) std::memcpy(m.ptr(r), src, size_t(m.cols) * channels);
  }
  if (colour) cv::cvtColor(m, m, mode == ReadMode::kGrayscale ? cv::COLOR_RGB2GRAY : cv::COLOR_RGB2BGR);
  if (mode == ReadMode::kGrayscale && wide) m.convertTo(m, CV_8U, 255.0 / double(maxval));
  return m;
}

}  // namespace detail

cv::Mat decode_image(const uint8_t* data, size_t size, ReadMode mode, const std::string& name) {
  using detail::fail;
  if (size == 0) fail(name, "empty file");
  static const uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (size >= sizeof(kPng) && std::memcmp(data, kPng, sizeof(kPng)) == 0) return detail::decode_png(data, size, mode, name);
  if (size >= 3 && data[0] == 0xff && data[1] == 0xd8 && data[2] == 0xff) return detail::decode_jpeg(data, size, mode, name);
  // Classic TIFF (42) and BigTIFF (43), either byte order.
  if (size >= 4 && ((data[0] == 'I' && data[1] == 'I' && (data[2] == 42 || data[2] == 43) && data[3] == 0) ||
                    (data[0] == 'M' && data[1] == 'M' && data[2] == 0 && (data[3] == 42 || data[3] == 43)))) {
    return detail::decode_tiff(data, size, mode, name);
  }
  if (size >= 2 && data[0] == 'P' && (data[1] == '5' || data[1] == '6')) return detail::decode_pnm(data, size, mode, name);
  if (size >= 2 && data[0] == 'P' && data[1] >= '1' && data[1] <= '4') {
    fail(name, std::string("PNM P") + char(data[1]) + " (ASCII or bitmap) is not supported, only binary P5/P6");
  }
  std::string head;
  for (size_t i = 0; i < std::min<size_t>(size, 4); ++i) {
    char b[4];
    std::snprintf(b, sizeof(b), "%02x ", data[i]);
    head += b;
  }
  head.pop_back();
  fail(name, "not a PNG, JPEG, TIFF or PNM image (starts with " + head + ")");
}

cv::Mat read_image(const std::string& path, ReadMode mode) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) detail::fail(path, "is a directory, not an image file");
  std::ifstream f(path, std::ios::binary);
  if (!f) detail::fail(path, std::string("cannot open: ") + std::strerror(errno));
  const std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) detail::fail(path, std::string("read error: ") + std::strerror(errno));
  return decode_image(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), mode, path);
}

void write_png(const std::string& path, const cv::Mat& image, int compression_level) {
  std::vector<uint8_t> bytes;
  try {
    bytes = encode_png(image, compression_level);
  } catch (const ImageError& e) {
    detail::fail(path, e.what());
  }
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) detail::fail(path, std::string("cannot create: ") + std::strerror(errno));
  f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  f.close();
  if (!f) detail::fail(path, std::string("write error: ") + std::strerror(errno));
}

}  // namespace flexstereo::imageio
