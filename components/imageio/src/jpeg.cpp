// JPEG through the TurboJPEG API, which reports errors by return code (no setjmp on our side).
#include <turbojpeg.h>

#include "internal.hpp"

namespace flexstereo::imageio {
namespace {

class TjHandle {
 public:
  explicit TjHandle(tjhandle h) : h_(h) {}
  TjHandle(const TjHandle&) = delete;
  TjHandle& operator=(const TjHandle&) = delete;
  ~TjHandle() {
    if (h_) tjDestroy(h_);
  }
  tjhandle get() const { return h_; }

 private:
  tjhandle h_;
};

class TjBuffer {
 public:
  TjBuffer() = default;
  TjBuffer(const TjBuffer&) = delete;
  TjBuffer& operator=(const TjBuffer&) = delete;
  ~TjBuffer() { tjFree(data); }
  unsigned char* data = nullptr;
  unsigned long size = 0;
};

}  // namespace

namespace detail {

cv::Mat decode_jpeg(const uint8_t* data, size_t size, ReadMode mode, const std::string& name) {
  const TjHandle tj(tjInitDecompress());
  if (!tj.get()) fail(name, std::string("cannot create a JPEG decoder: ") + tjGetErrorStr2(nullptr));
  int width = 0, height = 0, subsampling = 0, colourspace = 0;
  if (tjDecompressHeader3(tj.get(), data, static_cast<unsigned long>(size), &width, &height, &subsampling, &colourspace) != 0) {
    fail(name, std::string("corrupt JPEG: ") + tjGetErrorStr2(tj.get()));
  }
  check_size(name, "JPEG", width, height);
  // A gray request gets the file's luma (Y) channel, as libjpeg gives it to cv::imread(IMREAD_GRAYSCALE).
  const bool gray = mode == ReadMode::kGrayscale || colourspace == TJCS_GRAY;
  cv::Mat m(height, width, gray ? CV_8UC1 : CV_8UC3);
  // A warning (e.g. "Premature end of JPEG file": the rest of the image filled in) fails too: the pixels
  // are not the file's.
  if (tjDecompress2(tj.get(), data, static_cast<unsigned long>(size), m.data, width, static_cast<int>(m.step[0]), height,
                    gray ? TJPF_GRAY : TJPF_BGR, 0) != 0) {
    fail(name, std::string("corrupt or unsupported JPEG: ") + tjGetErrorStr2(tj.get()));
  }
  return m;
}

}  // namespace detail

std::vector<uint8_t> encode_jpeg(const cv::Mat& image, int quality) {
  using detail::fail;
  if (image.empty() || (image.type() != CV_8UC1 && image.type() != CV_8UC3)) {
    fail("encode_jpeg", image.empty() ? std::string("cannot encode an empty image")
                                      : "cannot encode a " + cv::typeToString(image.type()) + " image (CV_8UC1 or CV_8UC3)");
  }
  if (quality < 1 || quality > 100) fail("encode_jpeg", "quality " + std::to_string(quality) + " outside 1..100");
  const TjHandle tj(tjInitCompress());
  if (!tj.get()) fail("encode_jpeg", std::string("cannot create a JPEG encoder: ") + tjGetErrorStr2(nullptr));
  const bool gray = image.channels() == 1;
  // The accurate integer DCT (TurboJPEG defaults to the fast one): the bytes cv::imencode gave.
  TjBuffer out;
  if (tjCompress2(tj.get(), image.data, image.cols, static_cast<int>(image.step[0]), image.rows, gray ? TJPF_GRAY : TJPF_BGR,
                  &out.data, &out.size, gray ? TJSAMP_GRAY : TJSAMP_420, quality, TJFLAG_ACCURATEDCT) != 0) {
    fail("encode_jpeg", std::string("TurboJPEG: ") + tjGetErrorStr2(tj.get()));
  }
  return std::vector<uint8_t>(out.data, out.data + out.size);
}

}  // namespace flexstereo::imageio
