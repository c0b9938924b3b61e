// Image I/O: lossless round trips, JPEG within a small error, every PNG colour type from hand-built
// files, the shared data's real images against the sizes, types and pixel sums cv::imread gave for
// them, and corrupt input failing with an ImageError that names the source.
#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "flexstereo/imageio/image_io.hpp"

namespace fs = std::filesystem;
using namespace flexstereo::imageio;

namespace {

constexpr int kFastPng = 1;
constexpr int kSmallestPng = 9;

std::string scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("flexstereo_test_imageio_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& b) {
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

std::vector<uint8_t> prefix(const std::vector<uint8_t>& b, size_t n) { return std::vector<uint8_t>(b.begin(), b.begin() + n); }

bool identical(const cv::Mat& a, const cv::Mat& b) {
  if (a.type() != b.type() || a.size() != b.size()) return false;
  for (int r = 0; r < a.rows; ++r) {
    if (std::memcmp(a.ptr(r), b.ptr(r), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

cv::Mat random_image(int rows, int cols, int type) {
  cv::Mat m(rows, cols, type);
  cv::randu(m, 0, CV_MAT_DEPTH(type) == CV_16U ? 65536 : 256);
  return m;
}

/// The message of the ImageError `f` throws ("" when it throws nothing).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const ImageError& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_IMAGE_ERROR(call, name, reason)                                 \
  do {                                                                         \
    const std::string msg_ = error_of([&] { (void)(call); });                  \
    EXPECT_EQ(msg_.rfind(std::string(name) + ": ", 0), 0u) << "'" << msg_ << "'"; \
    EXPECT_NE(msg_.find(reason), std::string::npos) << "'" << msg_ << "'";     \
  } while (0)

cv::Mat decode(const std::vector<uint8_t>& b, ReadMode mode = ReadMode::kUnchanged) {
  return decode_image(b.data(), b.size(), mode, "mem");
}

// ---- hand-built PNG (zlib for the deflate stream and the CRCs) -----------------------------------

void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(uint8_t(v >> s));
}

void chunk(std::vector<uint8_t>& png, const char* type, const std::vector<uint8_t>& data) {
  put_u32(png, uint32_t(data.size()));
  std::vector<uint8_t> body(type, type + 4);
  body.insert(body.end(), data.begin(), data.end());
  png.insert(png.end(), body.begin(), body.end());
  put_u32(png, uint32_t(crc32(0, body.data(), uInt(body.size()))));
}

/// A PNG from raw scanlines (each with its filter byte 0) and optional PLTE / tRNS chunks.
std::vector<uint8_t> make_png(uint32_t w, uint32_t h, uint8_t depth, uint8_t colour_type,
                              const std::vector<std::vector<uint8_t>>& rows, const std::vector<uint8_t>& plte = {},
                              const std::vector<uint8_t>& trns = {}) {
  std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<uint8_t> ihdr;
  put_u32(ihdr, w);
  put_u32(ihdr, h);
  ihdr.insert(ihdr.end(), {depth, colour_type, 0, 0, 0});
  chunk(png, "IHDR", ihdr);
  if (!plte.empty()) chunk(png, "PLTE", plte);
  if (!trns.empty()) chunk(png, "tRNS", trns);
  std::vector<uint8_t> raw;
  for (const auto& r : rows) {
    raw.push_back(0);
    raw.insert(raw.end(), r.begin(), r.end());
  }
  uLongf n = compressBound(uLong(raw.size()));
  std::vector<uint8_t> z(n);
  EXPECT_EQ(compress(z.data(), &n, raw.data(), uLong(raw.size())), Z_OK);
  z.resize(n);
  chunk(png, "IDAT", z);
  chunk(png, "IEND", {});
  return png;
}

}  // namespace

// ---- round trips ---------------------------------------------------------------------------------

TEST(ImageIo, PngRoundTripsExactly) {
  for (const int type : {CV_8UC1, CV_16UC1, CV_8UC3, CV_8UC4, CV_16UC3}) {
    for (const int level : {0, kFastPng, kSmallestPng}) {
      const cv::Mat m = random_image(37, 53, type);
      const std::string path = scratch("rt.png");
      write_png(path, m, level);
      EXPECT_TRUE(identical(read_image(path, ReadMode::kUnchanged), m)) << cv::typeToString(type) << " level " << level;
    }
  }
  // A view into a larger image (rows not contiguous) is written as the view.
  const cv::Mat big = random_image(40, 60, CV_8UC3);
  const cv::Mat roi = big(cv::Rect(5, 7, 31, 20));
  EXPECT_TRUE(identical(decode(encode_png(roi, kFastPng)), roi));
}

TEST(ImageIo, PngGrayscaleModeMatchesImreadConversions) {
  const cv::Mat wide = random_image(8, 9, CV_16UC1);
  const cv::Mat g = decode(encode_png(wide, kFastPng), ReadMode::kGrayscale);
  ASSERT_EQ(g.type(), CV_8UC1);
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) EXPECT_EQ(g.at<uint8_t>(r, c), wide.at<uint16_t>(r, c) >> 8);
  }
  // Colour to luma: within one level of cvtColor (libpng computes it in its own fixed point).
  const cv::Mat bgr = random_image(16, 16, CV_8UC3);
  cv::Mat luma;
  cv::cvtColor(bgr, luma, cv::COLOR_BGR2GRAY);
  const cv::Mat gray = decode(encode_png(bgr, kFastPng), ReadMode::kGrayscale);
  ASSERT_EQ(gray.type(), CV_8UC1);
  EXPECT_LE(cv::norm(gray, luma, cv::NORM_INF), 1.0);
}

TEST(ImageIo, PngColourTypesDecodeAsOpenCvDoes) {
  // Palette: red, green, blue; the second file makes green half transparent.
  const std::vector<uint8_t> plte = {255, 0, 0, 0, 255, 0, 0, 0, 255};
  const std::vector<std::vector<uint8_t>> idx = {{0, 1}, {2, 0}};
  const cv::Mat pal = decode(make_png(2, 2, 8, 3, idx, plte));
  ASSERT_EQ(pal.type(), CV_8UC3);
  EXPECT_EQ(pal.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 255));  // BGR
  EXPECT_EQ(pal.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 255, 0));
  EXPECT_EQ(pal.at<cv::Vec3b>(1, 0), cv::Vec3b(255, 0, 0));
  const cv::Mat pal_a = decode(make_png(2, 2, 8, 3, idx, plte, {255, 128}));
  ASSERT_EQ(pal_a.type(), CV_8UC4);
  EXPECT_EQ(pal_a.at<cv::Vec4b>(0, 1), cv::Vec4b(0, 255, 0, 128));
  EXPECT_EQ(pal_a.at<cv::Vec4b>(1, 0), cv::Vec4b(255, 0, 0, 255));
  EXPECT_EQ(decode(make_png(2, 2, 8, 3, idx, plte), ReadMode::kGrayscale).type(), CV_8UC1);

  // Gray + alpha becomes BGRA with B = G = R.
  const cv::Mat ga = decode(make_png(2, 1, 8, 4, {{10, 200, 20, 100}}));
  ASSERT_EQ(ga.type(), CV_8UC4);
  EXPECT_EQ(ga.at<cv::Vec4b>(0, 0), cv::Vec4b(10, 10, 10, 200));
  EXPECT_EQ(ga.at<cv::Vec4b>(0, 1), cv::Vec4b(20, 20, 20, 100));
  const cv::Mat ga_gray = decode(make_png(2, 1, 8, 4, {{10, 200, 20, 100}}), ReadMode::kGrayscale);
  ASSERT_EQ(ga_gray.type(), CV_8UC1);
  EXPECT_EQ(ga_gray.at<uint8_t>(0, 1), 20);

  // 16-bit RGBA, big-endian samples.
  const cv::Mat rgba16 = decode(make_png(1, 1, 16, 6, {{0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0xff, 0xfe}}));
  ASSERT_EQ(rgba16.type(), CV_16UC4);
  EXPECT_EQ(rgba16.at<cv::Vec4w>(0, 0), cv::Vec4w(0x0506, 0x0304, 0x0102, 0xfffe));

  // 1-bit gray expands to 0 / 255.
  const cv::Mat bits = decode(make_png(10, 1, 1, 0, {{0xa5, 0x80}}));
  ASSERT_EQ(bits.type(), CV_8UC1);
  const uint8_t expect[10] = {255, 0, 255, 0, 0, 255, 0, 255, 255, 0};
  for (int c = 0; c < 10; ++c) EXPECT_EQ(bits.at<uint8_t>(0, c), expect[c]) << c;
}

TEST(ImageIo, FloatTiffRoundTripsBitExact) {
  cv::Mat d(23, 41, CV_32FC1);
  cv::randu(d, -1000.0, 1000.0);
  d.at<float>(0, 0) = std::numeric_limits<float>::quiet_NaN();
  d.at<float>(1, 1) = std::numeric_limits<float>::infinity();
  d.at<float>(2, 2) = -std::numeric_limits<float>::infinity();
  d.at<float>(3, 3) = std::numeric_limits<float>::denorm_min();
  d.at<float>(4, 4) = -0.0f;
  uint32_t payload_nan = 0x7fc12345;  // a NaN with a payload keeps it
  std::memcpy(&d.at<float>(5, 5), &payload_nan, sizeof(float));
  const std::string path = scratch("d.tiff");
  write_float_tiff(path, d);
  const cv::Mat back = read_image(path, ReadMode::kUnchanged);
  EXPECT_TRUE(identical(back, d));
  EXPECT_TRUE(std::isnan(back.at<float>(0, 0)));
  EXPECT_TRUE(std::isinf(back.at<float>(1, 1)));
  EXPECT_IMAGE_ERROR(read_image(path, ReadMode::kGrayscale), path, "no 8-bit grayscale");
  EXPECT_IMAGE_ERROR(write_float_tiff(path, cv::Mat(2, 2, CV_8UC1)), path, "CV_32FC1");
}

TEST(ImageIo, JpegEncodesWithinASmallErrorForASmoothImage) {
  cv::Mat bgr(120, 160, CV_8UC3);
  for (int r = 0; r < bgr.rows; ++r) {
    for (int c = 0; c < bgr.cols; ++c) {
      bgr.at<cv::Vec3b>(r, c) = cv::Vec3b(uint8_t(c * 255 / 159), uint8_t(r * 255 / 119), uint8_t(128 + 60 * std::sin(0.05 * (r + c))));
    }
  }
  cv::Mat gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  for (const cv::Mat& m : {bgr, gray}) {
    constexpr int kQuality = 90;
    const std::vector<uint8_t> jpg = encode_jpeg(m, kQuality);
    const cv::Mat back = decode(jpg);
    ASSERT_EQ(back.type(), m.type());
    ASSERT_EQ(back.size(), m.size());
    cv::Mat diff;
    cv::absdiff(back, m, diff);
    const cv::Scalar mean = cv::mean(diff);
    for (int k = 0; k < m.channels(); ++k) EXPECT_LT(mean[k], 1.5) << "channel " << k;
    EXPECT_LE(cv::norm(back, m, cv::NORM_INF), 12.0);
    // Lower quality, smaller file.
    EXPECT_LT(encode_jpeg(m, 20).size(), jpg.size());
  }
  EXPECT_EQ(decode(encode_jpeg(bgr, 90), ReadMode::kGrayscale).type(), CV_8UC1);
  EXPECT_IMAGE_ERROR(encode_jpeg(bgr, 0), "encode_jpeg", "quality");
  EXPECT_IMAGE_ERROR(encode_jpeg(bgr, 101), "encode_jpeg", "quality");
  EXPECT_IMAGE_ERROR(encode_jpeg(cv::Mat(4, 4, CV_16UC1), 90), "encode_jpeg", "CV_16UC1");
  EXPECT_IMAGE_ERROR(encode_jpeg(cv::Mat(), 90), "encode_jpeg", "empty");
}

TEST(ImageIo, FormatComesFromTheContentNotTheExtension) {
  const cv::Mat m = random_image(5, 6, CV_8UC1);
  const std::string path = scratch("really_a_png.jpg");
  write_png(path, m, kFastPng);
  EXPECT_TRUE(identical(read_image(path, ReadMode::kUnchanged), m));
}

// ---- PNM -----------------------------------------------------------------------------------------

/// The bytes of a string literal, embedded NULs included.
template <size_t N>
std::vector<uint8_t> bytes_of(const char (&s)[N]) {
  return std::vector<uint8_t>(s, s + N - 1);
}

TEST(ImageIo, ReadsBinaryPnm) {
  const cv::Mat p5 = decode(bytes_of("P5\n# a comment\n3 2\n255\n\x01\x02\x03\x04\x05\x06"));
  ASSERT_EQ(p5.type(), CV_8UC1);
  ASSERT_EQ(p5.size(), cv::Size(3, 2));
  EXPECT_EQ(p5.at<uint8_t>(1, 2), 6);
  const cv::Mat p5w = decode(bytes_of("P5 2 1 65535\n\x12\x34\xff\x00"));
  ASSERT_EQ(p5w.type(), CV_16UC1);
  EXPECT_EQ(p5w.at<uint16_t>(0, 0), 0x1234);
  EXPECT_EQ(p5w.at<uint16_t>(0, 1), 0xff00);
  EXPECT_EQ(decode(bytes_of("P5 2 1 65535\n\x12\x34\xff\x00"), ReadMode::kGrayscale).at<uint8_t>(0, 1), 254);
  const cv::Mat p6 = decode(bytes_of("P6 1 1 255\n\x0a\x14\x1e"));
  ASSERT_EQ(p6.type(), CV_8UC3);
  EXPECT_EQ(p6.at<cv::Vec3b>(0, 0), cv::Vec3b(30, 20, 10));  // RGB in the file, BGR in the Mat
  EXPECT_EQ(decode(bytes_of("P6 1 1 255\n\x0a\x14\x1e"), ReadMode::kGrayscale).type(), CV_8UC1);
}

TEST(ImageIo, PnmWithABadHeaderIsANamedError) {
  EXPECT_IMAGE_ERROR(decode(bytes_of("P5\n450 375\n255\n\x01\x02")), "mem", "truncated PNM");  // lying size
  EXPECT_IMAGE_ERROR(decode(bytes_of("P5\n4 x\n255\n")), "mem", "height");
  EXPECT_IMAGE_ERROR(decode(bytes_of("P5\n4 4\n0\n")), "mem", "maxval");
  EXPECT_IMAGE_ERROR(decode(bytes_of("P5\n4 4\n70000\n")), "mem", "maxval");
  EXPECT_IMAGE_ERROR(decode(bytes_of("P5\n0 4\n255\n")), "mem", "size");
  EXPECT_IMAGE_ERROR(decode(bytes_of("P5\n99999999 99999999\n255\n")), "mem", "too large");
  EXPECT_IMAGE_ERROR(decode(bytes_of("P5\n1 1\n255")), "mem", "whitespace");
  EXPECT_IMAGE_ERROR(decode(bytes_of("P2\n1 1\n255\n7\n")), "mem", "P2");
}

// ---- corrupt input -------------------------------------------------------------------------------

TEST(ImageIo, CorruptInputIsANamedErrorNeverACrash) {
  const cv::Mat img = random_image(64, 80, CV_8UC3);
  const std::vector<uint8_t> png = encode_png(img, kFastPng);
  const std::vector<uint8_t> jpg = encode_jpeg(img, 90);
  cv::Mat depth(30, 40, CV_32FC1, cv::Scalar(12.5f));
  const std::string tiff_path = scratch("t.tiff");
  write_float_tiff(tiff_path, depth);
  std::ifstream tf(tiff_path, std::ios::binary);
  const std::vector<uint8_t> tiff((std::istreambuf_iterator<char>(tf)), std::istreambuf_iterator<char>());

  const std::string path = scratch("bad.img");
  for (const size_t keep : {size_t(9), size_t(33), png.size() / 2, png.size() - 1}) {
    SCOPED_TRACE("PNG cut to " + std::to_string(keep) + " bytes");
    write_bytes(path, prefix(png, keep));
    EXPECT_IMAGE_ERROR(read_image(path, ReadMode::kUnchanged), path, "PNG");
  }
  for (const size_t keep : {size_t(3), size_t(100), jpg.size() / 2, jpg.size() - 2}) {
    SCOPED_TRACE("JPEG cut to " + std::to_string(keep) + " bytes");
    write_bytes(path, prefix(jpg, keep));
    EXPECT_IMAGE_ERROR(read_image(path, ReadMode::kUnchanged), path, "JPEG");
  }
  for (const size_t keep : {size_t(4), size_t(8), tiff.size() / 2, tiff.size() - 100}) {
    SCOPED_TRACE("TIFF cut to " + std::to_string(keep) + " bytes");
    write_bytes(path, prefix(tiff, keep));
    EXPECT_IMAGE_ERROR(read_image(path, ReadMode::kUnchanged), path, "TIFF");
  }
  // A flipped byte inside the PNG's compressed data: its CRC no longer matches.
  std::vector<uint8_t> flipped = png;
  flipped[png.size() / 2] ^= 0x40;
  EXPECT_IMAGE_ERROR(decode(flipped), "mem", "corrupt PNG");

  write_bytes(path, {});
  EXPECT_IMAGE_ERROR(read_image(path, ReadMode::kUnchanged), path, "empty file");
  write_bytes(path, bytes_of("GIF89a garbage"));
  EXPECT_IMAGE_ERROR(read_image(path, ReadMode::kGrayscale), path, "not a PNG, JPEG, TIFF or PNM image (starts with 47 49 46 38)");
  EXPECT_IMAGE_ERROR(read_image(scratch("no_such_file.png"), ReadMode::kUnchanged), scratch("no_such_file.png"), "cannot open");
  const std::string dir = fs::path(path).parent_path().string();
  EXPECT_IMAGE_ERROR(read_image(dir, ReadMode::kUnchanged), dir, "directory");
  EXPECT_IMAGE_ERROR(write_png(scratch("no_such_dir/x.png"), img, kFastPng), scratch("no_such_dir/x.png"), "cannot create");
  EXPECT_IMAGE_ERROR(encode_png(cv::Mat(2, 2, CV_32FC1), kFastPng), "encode_png", "CV_32FC1");
  EXPECT_IMAGE_ERROR(encode_png(img, 10), "encode_png", "compression level");

  // A PNG header asking for more pixels than any camera gives is refused before allocating.
  EXPECT_IMAGE_ERROR(decode(make_png(100000, 100000, 8, 0, {})), "mem", "pixel limit");
  // An 8-bit integer TIFF is not a depth map.
  EXPECT_IMAGE_ERROR(decode(std::vector<uint8_t>{'I', 'I', 42, 0, 8, 0, 0, 0, 0, 0}), "mem", "TIFF");
}

// ---- real files of the shared data ---------------------------------------------------------------

struct RealFile {
  const char* rel;
  ReadMode mode;
  int rows, cols, type;
  double sum;  // over all channels, as cv::imread returned the file
};

TEST(ImageIo, RealFilesDecodeAsOpenCvDid) {
  const std::string data = std::string(FLEXSTEREO_SHARED_DIR) + "/data";
  if (!fs::exists(data)) GTEST_SKIP() << "no shared data at " << data;
  const RealFile files[] = {
      {"middlebury/teddy/im2.png", ReadMode::kUnchanged, 375, 450, CV_8UC3, 60448401},
      {"middlebury/teddy/im2.png", ReadMode::kGrayscale, 375, 450, CV_8UC1, 21042115},
      {"middlebury/teddy/disp2.pgm", ReadMode::kGrayscale, 375, 450, CV_8UC1, 18108892},
      {"kitti_2011_09_26_raw/data/image_00/data/0000000024.png", ReadMode::kUnchanged, 512, 1392, CV_8UC1, 105500467},
      {"boofcv_bumblebee2/pairs/chair01_left.jpg", ReadMode::kUnchanged, 480, 640, CV_8UC3, 69936701},
      {"boofcv_bumblebee2/pairs/chair01_left.jpg", ReadMode::kGrayscale, 480, 640, CV_8UC1, 23375918},
  };
  for (const RealFile& f : files) {
    const std::string path = data + "/" + f.rel;
    if (!fs::exists(path)) {
      ADD_FAILURE() << "shared data is there but " << path << " is not";
      continue;
    }
    const cv::Mat m = read_image(path, f.mode);
    EXPECT_EQ(m.rows, f.rows) << path;
    EXPECT_EQ(m.cols, f.cols) << path;
    EXPECT_EQ(m.type(), f.type) << path;
    const cv::Scalar s = cv::sum(m);
    EXPECT_EQ(s[0] + s[1] + s[2] + s[3], f.sum) << path;
  }
}
