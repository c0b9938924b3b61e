#pragma once
// Image files in and out of cv::Mat on libpng, TurboJPEG and libtiff directly: the formats flexstereo
// reads and writes, without OpenCV's imgcodecs (whose Debian build links GDAL, poppler, HDF5, ... and
// would triple the runtime image). Channel order is OpenCV's (BGR, BGRA).
//
// Reading picks the format by its magic bytes, never by the extension:
//   PNG   1/2/4/8/16-bit gray, gray+alpha, RGB, RGBA, palette
//   JPEG  baseline and progressive, gray or colour
//   PNM   binary P5 (gray) / P6 (RGB), maxval up to 65535 (> 255: 16-bit samples, kept as stored)
//   TIFF  single-channel 32-bit float (the depth maps), any compression libtiff decodes, strips
// Every failure (missing or truncated file, corrupt data, a format or depth outside that list) throws
// ImageError naming the file and the reason; no function returns an empty Mat.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace flexstereo::imageio {

class ImageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What read_image() returns, as cv::imread's IMREAD_UNCHANGED / IMREAD_GRAYSCALE would.
enum class ReadMode {
  /// Depth and channels as stored: gray CV_8UC1/CV_16UC1, colour CV_8UC3/CV_16UC3 (BGR), with alpha
  /// (or a palette's transparency) CV_8UC4/CV_16UC4 (BGRA), float TIFF CV_32FC1.
  kUnchanged,
  /// CV_8UC1 always: 16-bit samples keep their high byte, alpha is dropped, colour becomes luma with
  /// the weights OpenCV's own decoders use (JPEG: the file's Y channel). A float TIFF has no such form.
  kGrayscale,
};

/// Images larger than this (width × height) are refused before any pixel buffer is allocated, so a
/// corrupt header cannot ask for gigabytes. 64 Mpixel is far above any camera flexstereo reads.
constexpr int64_t kMaxImagePixels = int64_t(1) << 26;

/// Reads and decodes `path`. Throws ImageError("<path>: <reason>").
cv::Mat read_image(const std::string& path, ReadMode mode);

/// Decodes an image held in memory; `name` stands for the source in error messages.
cv::Mat decode_image(const uint8_t* data, size_t size, ReadMode mode, const std::string& name);

/// PNG of a CV_8UC1, CV_8UC3 (BGR), CV_8UC4 (BGRA), CV_16UC1 or CV_16UC3 image; zlib
/// `compression_level` 0 (none) … 9 (smallest). Lossless.
std::vector<uint8_t> encode_png(const cv::Mat& image, int compression_level);
void write_png(const std::string& path, const cv::Mat& image, int compression_level);

/// Baseline JPEG of a CV_8UC1 or CV_8UC3 (BGR) image; `quality` 1 … 100. Colour is 4:2:0 subsampled.
std::vector<uint8_t> encode_jpeg(const cv::Mat& image, int quality);

/// Uncompressed single-channel 32-bit float TIFF of a CV_32FC1 image: bit-exact (NaN and inf too).
void write_float_tiff(const std::string& path, const cv::Mat& image);

}  // namespace flexstereo::imageio
