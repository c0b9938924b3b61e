// read_flown_recording on MCAP files written here with the ros2 profile, as the recorder writes them:
// estimates by mode with covariance and health, depth maps loaded on demand, counts, and clear errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "flexstereo/core/cdr.hpp"
#include "flexstereo/core/convert.hpp"
#include "flexstereo/record/ros2.hpp"
#include "flown_recording.hpp"

namespace flexstereo::eval {
namespace {
namespace fs = std::filesystem;

msg::BaselineEstimate estimate(const std::string& mode, int64_t t_ns, double z, uint8_t status) {
  msg::BaselineEstimate e;
  e.header().stamp().sec(int32_t(t_ns / 1000000000));
  e.header().stamp().nanosec(uint32_t(t_ns % 1000000000));
  e.pose_i1_i2().pose(core::to_pose_msg(Pose(Quat::Identity(), Vec3(0, 3.0, z))));
  Mat6 cov = Mat6::Zero();  // [θ, p]
  cov.diagonal() << 1e-6, 2e-6, 3e-6, 4e-6, 5e-6, 6e-6;
  e.pose_i1_i2().covariance(core::to_ros_covariance(cov));
  e.status(status);
  e.mode(mode);
  return e;
}

struct Recording {
  explicit Recording(const std::string& path) : w(path) {}
  template <class MsgT>
  void put(uint16_t channel, const MsgT& m, uint64_t log_ns) {
    const std::vector<uint8_t> cdr = core::encode_cdr(m);
    w.write(channel, log_ns, cdr.data(), cdr.size());
  }
  record::Ros2Writer w;
};

const EvalOptions kOptions;

std::string temp(const std::string& name) { return (fs::temp_directory_path() / name).string(); }

TEST(FlownRecording, ReadsEstimatesByModeDepthOnDemandAndCounts) {
  const std::string path = temp("flexstereo_flown.mcap");
  {
    Recording r(path);
    const uint16_t full = r.w.add_topic("/flexstereo/baseline", "flexstereo_msgs/msg/BaselineEstimate");
    const uint16_t fixed = r.w.add_topic("/flexstereo/fixed/baseline", "flexstereo_msgs/msg/BaselineEstimate");
    const uint16_t depth = r.w.add_topic("/flexstereo/depth/image", "sensor_msgs/msg/Image");
    const uint16_t diag = r.w.add_topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray");
    for (int k = 0; k < 50; ++k) {
      const int64_t t = 1000000000LL + k * 10000000LL;
      r.put(full, estimate("full", t, 0.001 * k, k < 3 ? 2 : 1), uint64_t(t));
      r.put(fixed, estimate("fixed", t, 0.0, 1), uint64_t(t));
    }
    r.put(full, estimate("full", 1000000000LL, 9.0, 1), 2000000000ULL);  // a repeat stamp: left out
    for (int k = 0; k < 4; ++k) {
      cv::Mat d(6, 8, CV_32FC1, cv::Scalar(float(10 + k)));
      d.at<float>(0, 0) = NAN;
      r.put(depth, core::to_image_msg(d, 1000000000LL + k * 50000000LL, "c1"), uint64_t(1e9 + k * 5e7 + 1e6));
    }
    const uint16_t vision = r.w.add_topic("/flexstereo/vision/relative_pose", "flexstereo_msgs/msg/VisualRelativePose");
    for (uint8_t st : {0, 0, 0, 1, 3, 9}) {  // accepted ×3, rejected_gate, degenerate, an undefined code
      msg::VisualRelativePose v;
      v.status(st);
      r.put(vision, v, 1700000000ULL);
    }
    msg::DiagnosticArray a;
    a.status().resize(2);
    a.status()[1].level(1);
    r.put(diag, a, 1500000000ULL);
    r.put(diag, msg::DiagnosticArray(), 1600000000ULL);
    r.w.close();
  }
  const FlownRecording f = read_flown_recording(path, kOptions);
  ASSERT_EQ(f.estimates.size(), 2u);
  EXPECT_EQ(f.estimates.at("full").size(), 50u);
  EXPECT_EQ(f.dropped_out_of_order, 1u);
  EXPECT_NEAR(f.estimates.at("full").back().T.p.z(), 0.049, 1e-12);
  ASSERT_EQ(f.record.cov_theta_p.at("full").size(), 50u);
  // Back in [θ, p] order, as written (the message holds ROS's [p, θ] order).
  EXPECT_NEAR(f.record.cov_theta_p.at("full")[0](0, 0), 1e-6, 1e-18);
  EXPECT_NEAR(f.record.cov_theta_p.at("full")[0](5, 5), 6e-6, 1e-18);
  EXPECT_EQ(f.record.status_counts.at("full").at("degraded"), 3u);
  EXPECT_EQ(f.record.status_counts.at("full").at("ok"), 48u);
  EXPECT_EQ(f.record.counts.vision_measurements, 6u);
  EXPECT_EQ(f.record.counts.vision_status.at("accepted"), 3u);
  EXPECT_EQ(f.record.counts.vision_status.at("rejected_gate"), 1u);
  EXPECT_EQ(f.record.counts.vision_status.at("degenerate"), 1u);
  EXPECT_EQ(f.record.counts.vision_status.at("code 9"), 1u) << "an undefined code is counted as such, not dropped";
  EXPECT_EQ(f.record.counts.diagnostics, 2u);
  EXPECT_EQ(f.record.counts.diagnostics_not_ok, 1u);
  ASSERT_EQ(f.record.depth_stamps.size(), 4u);
  const cv::Mat d = f.record.load_depth(f.record.depth_stamps[2]);
  ASSERT_EQ(d.type(), CV_32FC1);
  EXPECT_EQ(d.size(), cv::Size(8, 6));
  EXPECT_FLOAT_EQ(d.at<float>(1, 1), 12.0f);
  EXPECT_TRUE(std::isnan(d.at<float>(0, 0)));
  EXPECT_THROW(f.record.load_depth(123), std::runtime_error);
}

TEST(FlownRecording, ErrorsNameTheFileAndTheProblem) {
  const std::string two = temp("flexstereo_flown_two_topics.mcap");
  {
    Recording r(two);
    const uint16_t a = r.w.add_topic("/a/baseline", "flexstereo_msgs/msg/BaselineEstimate");
    const uint16_t b = r.w.add_topic("/b/baseline", "flexstereo_msgs/msg/BaselineEstimate");
    r.put(a, estimate("full", 1, 0, 1), 1);
    r.put(b, estimate("full", 2, 0, 1), 2);
    r.w.close();
  }
  try {
    read_flown_recording(two, kOptions);
    FAIL() << "a mode on two topics must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/a/baseline"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(two), std::string::npos) << e.what();
  }
  const std::string none = temp("flexstereo_flown_none.mcap");
  {
    Recording r(none);
    const uint16_t d = r.w.add_topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray");
    r.put(d, msg::DiagnosticArray(), 1);
    r.w.close();
  }
  EXPECT_THROW(read_flown_recording(none, kOptions), std::runtime_error);
  EXPECT_THROW(read_flown_recording(temp("flexstereo_no_such.mcap"), kOptions), std::exception);
}

}  // namespace
}  // namespace flexstereo::eval
