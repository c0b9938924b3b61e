// Encoding conversion of the stereo synchronizer: every accepted encoding gives the expected mono8,
// Bayer patterns debayer to the grey of the scene they sampled, and malformed images give a clear error.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <random>

#include "flexstereo/sync/encoding.hpp"

using namespace flexstereo::sync;

namespace {

RawImage view(const cv::Mat& m, const std::string& encoding) {
  RawImage r;
  r.encoding = encoding;
  r.width = static_cast<uint32_t>(m.cols);
  r.height = static_cast<uint32_t>(m.rows);
  r.step = static_cast<uint32_t>(m.step[0]);
  r.data = m.data;
  r.size = m.step[0] * m.rows;
  return r;
}

/// A smooth colour scene (so demosaicing is accurate away from edges): R, G, B gradients and blobs.
cv::Mat colour_scene_bgr(int w, int h) {
  cv::Mat bgr(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(40 + 150.0 * x / w), static_cast<uint8_t>(200 - 120.0 * y / h),
                                          static_cast<uint8_t>(60 + 80.0 * (x + y) / (w + h)));
  cv::GaussianBlur(bgr, bgr, cv::Size(0, 0), 2.0);
  return bgr;
}

/// Samples a BGR scene through a colour filter array; `pattern` is the ROS name of the top-left 2x2.
cv::Mat mosaic(const cv::Mat& bgr, const std::string& pattern) {
  auto channel = [](char c) { return c == 'b' ? 0 : c == 'g' ? 1 : 2; };
  cv::Mat raw(bgr.size(), CV_8UC1);
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) raw.at<uint8_t>(y, x) = bgr.at<cv::Vec3b>(y, x)[channel(pattern[(y % 2) * 2 + x % 2])];
  return raw;
}

}  // namespace

TEST(ToMono8, Mono8IsCopiedAndPaddedRowsAreSkipped) {
  cv::Mat padded(6, 12, CV_8UC1);
  cv::randu(padded, 0, 255);
  const cv::Mat roi = padded(cv::Rect(0, 0, 9, 6));  // step 12, width 9
  RawImage r = view(roi, "mono8");
  r.size = 12 * 6;
  const cv::Mat out = to_mono8(r);
  ASSERT_EQ(out.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(out, roi, cv::NORM_INF), 0.0);
  EXPECT_NE(out.data, roi.data);  // own memory
}

TEST(ToMono8, Mono16ScalesByTheConfiguredMaximumAndHonoursEndianness) {
  cv::Mat m16(4, 4, CV_16UC1);
  for (int i = 0; i < 16; ++i) m16.at<uint16_t>(i / 4, i % 4) = static_cast<uint16_t>(i * 256);  // 12 bit: 0..3840
  ConvertOptions twelve_bit;
  twelve_bit.mono16_max_value = 4095;
  const cv::Mat out = to_mono8(view(m16, "mono16"), twelve_bit);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(out.at<uint8_t>(i / 4, i % 4), cvRound(i * 256 * 255.0 / 4095)) << i;
  const cv::Mat full = to_mono8(view(m16, "mono16"));
  EXPECT_EQ(full.at<uint8_t>(3, 3), cvRound(15 * 256 * 255.0 / 65535));
  // The same values stored big-endian.
  cv::Mat be = m16.clone();
  for (int i = 0; i < 16; ++i) {
    uint16_t& v = be.at<uint16_t>(i / 4, i % 4);
    v = static_cast<uint16_t>((v >> 8) | (v << 8));
  }
  RawImage rb = view(be, "mono16");
  rb.is_bigendian = true;
  EXPECT_EQ(cv::norm(to_mono8(rb, twelve_bit), out, cv::NORM_INF), 0.0);
  // Values above the maximum saturate.
  m16.setTo(65535);
  EXPECT_EQ(to_mono8(view(m16, "mono16"), twelve_bit).at<uint8_t>(0, 0), 255);
}

TEST(ToMono8, Rgb8AndBgr8GiveTheSameGrey) {
  const cv::Mat bgr = colour_scene_bgr(64, 48);
  cv::Mat rgb, grey;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::norm(to_mono8(view(bgr, "bgr8")), grey, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(to_mono8(view(rgb, "rgb8")), grey, cv::NORM_INF), 0.0);
  // Red and blue swapped is a different grey: the channel order is really used.
  EXPECT_GT(cv::norm(to_mono8(view(bgr, "rgb8")), grey, cv::NORM_INF), 10.0);
}

TEST(ToMono8, EachBayerPatternDebayersToTheSceneGrey) {
  const cv::Mat bgr = colour_scene_bgr(80, 60);
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  const cv::Rect inner(4, 4, bgr.cols - 8, bgr.rows - 8);  // demosaicing borders are approximate
  for (const std::string pattern : {"rggb", "bggr", "gbrg", "grbg"}) {
    const cv::Mat raw = mosaic(bgr, pattern);
    const cv::Mat out = to_mono8(view(raw, "bayer_" + pattern + "8"));
    ASSERT_EQ(out.size(), raw.size());
    EXPECT_LE(cv::norm(out(inner), grey(inner), cv::NORM_INF), 3.0) << pattern;
    // Read with a wrong pattern the grey is visibly off, so the mapping to OpenCV codes matters.
    const std::string wrong = pattern == "rggb" ? "bggr" : "rggb";
    EXPECT_GT(cv::norm(to_mono8(view(raw, "bayer_" + wrong + "8"))(inner), grey(inner), cv::NORM_INF), 8.0) << pattern;
  }
}

TEST(ToMono8, BadImagesGiveClearErrors) {
  cv::Mat m(10, 20, CV_8UC1, cv::Scalar(7));
  auto expect_error = [](const RawImage& r, const std::string& words) {
    try {
      to_mono8(r);
      ADD_FAILURE() << "no error for " << words;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  RawImage r = view(m, "yuv422");
  expect_error(r, "encoding 'yuv422' not supported");
  r = view(m, "mono8");
  r.step = 19;
  expect_error(r, "step 19");
  r = view(m, "rgb8");  // 20 px rgb8 rows need 60 B, the step is 20
  expect_error(r, "shorter than a rgb8 row");
  r = view(m, "mono8");
  r.size = 199;
  expect_error(r, "shorter than step*height");
  r = view(m, "mono16");
  expect_error(r, "step 20");
  r = view(m, "mono8");
  r.width = 0;
  expect_error(r, "size 0x10");
  r = view(m, "mono8");
  r.height = 100000;
  expect_error(r, "outside");
  r = view(m, "mono8");
  r.data = nullptr;
  expect_error(r, "shorter than step*height");
  r = view(m(cv::Rect(0, 0, 1, 10)), "bayer_rggb8");
  r.size = 200;
  expect_error(r, "2x2");
  // Every advertised encoding is accepted on well-formed data.
  cv::Mat big(8, 8, CV_8UC3, cv::Scalar(1, 2, 3));
  for (const auto& e : supported_encodings()) {
    RawImage ok = view(big, e);
    EXPECT_NO_THROW(to_mono8(ok)) << e;  // step 24 B is enough for every encoding at width 8
  }
}
