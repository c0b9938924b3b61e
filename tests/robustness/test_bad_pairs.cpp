// vision_pose and stereo_depth in a child process fed over DDS with pairs no camera should deliver but
// some will: all black (lens cap, night), all sky (uniform bright), and left/right captured 50 ms apart.
// Each must come out as a named diagnostic of both components, never a crash or a confident answer.
#include <opencv2/core.hpp>

#include "flexstereo/core/convert.hpp"
#include "robust_util.hpp"

using namespace flexstereo;
using namespace flexstereo::robust;

namespace {

msg::StereoImagePair make_pair(const cv::Mat& left, const cv::Mat& right, int64_t t_left, int64_t t_right) {
  const StereoRig rig = StereoRig::paper_default();
  msg::StereoImagePair p;
  p.header().stamp(msg::to_time(t_left));
  p.stamp_left(msg::to_time(t_left));
  p.stamp_right(msg::to_time(t_right));
  p.left(core::to_image_msg(left, t_left, "c1_optical_frame"));
  p.right(core::to_image_msg(right, t_right, "c2_optical_frame"));
  p.left_info(core::to_camera_info_msg(rig.cam1, t_left, "c1_optical_frame"));
  p.right_info(core::to_camera_info_msg(rig.cam2, t_right, "c2_optical_frame"));
  return p;
}

}  // namespace

TEST(BadPairsOverDds, BlackSkyAndSkewedPairsAreNamedByVisionAndDepth) {
  const std::string dir = scratch("bad_pairs");
  const std::string launch = dir + "/pairs.yaml";
  const std::string files = "prior: " + dir + "/prior.yaml, sensor: " + dir + "/sensor.yaml";
  std::ofstream(launch) << "qos: " << kSrc << "/bringup/qos/flexstereo_qos.xml\nprocesses:\n  - name: p\n    components:\n"
                        << "      - {type: vision_pose, name: vision, parameters: {vision_file: " << kSrc
                        << "/bringup/params/vision.yaml, " << files << "}}\n"
                        << "      - {type: stereo_depth, name: depth, parameters: {depth_file: " << kSrc
                        << "/bringup/params/depth.yaml, " << files << ", fallback_to_prior: true, max_estimate_wait_s: 0.0}}\n";
  auto participant = participant_on(test::test_domain(215, 15), "bad_pair_source");
  core::Context ctx("bad_pair_source", "/flexstereo", participant, ConfigNode());
  DiagLog diag(ctx);
  auto pub = ctx.create_publisher<msg::StereoImagePair>("stereo/pair", "image_pair");
  Launched nodes(launch, 12);
  ASSERT_TRUE(pub->wait_for_matched(2, std::chrono::seconds(10)));

  const cv::Mat black(480, 720, CV_8UC1, cv::Scalar(0)), sky(480, 720, CV_8UC1, cv::Scalar(210));
  cv::Mat texture(480, 720, CV_8UC1);
  cv::randu(texture, 0, 255);
  const int64_t t0 = 1'000'000'000LL;
  // 1.2 s apart: diagnostics publish at 1 Hz with the worst status since the last one, so each
  // case gets a report of its own.
  for (const auto& p : {make_pair(black, black, t0, t0), make_pair(sky, sky, t0 + 50'000'000, t0 + 50'000'000),
                        make_pair(texture, texture, t0 + 100'000'000, t0 + 150'000'000)}) {
    pub->publish(p);
    std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  nodes.join();
  ctx.stop();
  EXPECT_EQ(nodes.rc, 0) << "components must survive bad pairs and stop cleanly on SIGTERM\n" << nodes.out;

  const std::string vision_warn = diag.messages("/flexstereo/vision", 1);
  const std::string depth_warn = diag.messages("/flexstereo/depth", 1);
  EXPECT_NE(vision_warn.find("feature_poor"), std::string::npos) << vision_warn;
  EXPECT_EQ(diag.counter("/flexstereo/vision", "pairs_feature_poor"), 2u);
  EXPECT_EQ(diag.counter("/flexstereo/vision", "pairs_accepted"), 0u) << "no confident answer from no texture";
  EXPECT_NE(depth_warn.find("textureless"), std::string::npos) << depth_warn;
  EXPECT_EQ(diag.counter("/flexstereo/depth", "frames_without_valid_depth"), 2u);
  for (const char* node : {"/flexstereo/vision", "/flexstereo/depth"}) {
    const std::string errors = diag.messages(node, 2);
    EXPECT_NE(errors.find("stamps"), std::string::npos) << node << " did not name the skewed pair:\n" << errors;
  }
  std::filesystem::remove_all(dir);
}
