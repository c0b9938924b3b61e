// Writes the seed corpus of every fuzz target (tests/fuzz/corpus/<target>/) from valid inputs made
// by the product's own writers, so the seeds follow the formats when they change:
//   fuzz_seeds SOURCE_DIR OUT_DIR
#include <fastdds/rtps/common/SerializedPayload.h>


#include "flexstereo/core/convert.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/dataset/dataset.hpp"
#include "flexstereo/imageio/image_io.hpp"
#include "flexstereo/record/mcap.hpp"
#include "flexstereo/record/ros2.hpp"
#include "fuzz_util.hpp"

using namespace flexstereo;
namespace fs = std::filesystem;

namespace {

constexpr int kPngCompression = 1;  // fast zlib level, as the dataset writer uses
constexpr int kJpegQuality = 80;    // the depth preview's default

std::string out_dir;

void put(const std::string& target, const std::string& name, const std::string& bytes) {
  fs::create_directories(out_dir + "/" + target);
  std::ofstream(out_dir + "/" + target + "/" + name, std::ios::binary) << bytes;
}
std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}
template <class MsgT>
void cdr(const std::string& name, uint8_t selector, MsgT m) {
  typename core::TypeSupportOf<MsgT>::type ts;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(ts.getSerializedSizeProvider(&m)());
  if (!ts.serialize(&m, &payload)) throw std::runtime_error("cannot serialize " + name);
  put("fuzz_cdr", name, std::string(1, char(selector)) + std::string(reinterpret_cast<char*>(payload.data), payload.length));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: fuzz_seeds SOURCE_DIR OUT_DIR\n");
    return 2;
  }
  const std::string src = argv[1];
  out_dir = argv[2];
  const std::string tmp = fuzz::scratch_dir();

  // fuzz_config: the shipped parameter and launch files, a prior and a sensor.yaml.
  for (const auto& dir : {src + "/bringup", src + "/bringup/params"})
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".yaml") put("fuzz_config", e.path().filename().string(), slurp(e.path().string()));
  BaselinePrior prior;
  prior.T_mu = Pose(Quat::Identity(), Vec3(0, -3, 0.0134));
  prior.save(tmp + "/prior.yaml");
  put("fuzz_config", "prior.yaml", slurp(tmp + "/prior.yaml"));
  const StereoRig rig = StereoRig::paper_default();
  rig.save(tmp + "/sensor.yaml");
  put("fuzz_config", "sensor.yaml", slurp(tmp + "/sensor.yaml"));

  // fuzz_dataset: selector byte + file.
  std::vector<dataset::StampedPose> poses{{0, Pose()}, {5'000'000, Pose(Quat(0.9998, 0.02, 0, 0), Vec3(0, -3, 0.01))}};
  dataset::write_pose_csv(tmp + "/pose.csv", poses);
  put("fuzz_dataset", "pose_csv", "\x00" + slurp(tmp + "/pose.csv"));
  std::vector<ImuSample> imu(3);
  for (int k = 0; k < 3; ++k) { imu[k].t_ns = 5'000'000LL * k; imu[k].rig = RigId::kRig2; imu[k].specific_force = Vec3(0, 0, 9.81); }
  dataset::write_imu_csv(tmp + "/imu.csv", imu);
  put("fuzz_dataset", "imu_csv", "\x01" + slurp(tmp + "/imu.csv"));
  cv::Mat img(48, 72, CV_8UC1);
  cv::randu(img, 0, 255);
  const std::vector<uint8_t> png = imageio::encode_png(img, kPngCompression);
  put("fuzz_dataset", "png", "\x02" + std::string(png.begin(), png.end()));
  put("fuzz_dataset", "png_truncated", "\x02" + std::string(png.begin(), png.begin() + png.size() / 2));
  // The camera image is read by its content: JPEG and PGM seeds reach those decoders too.
  const std::vector<uint8_t> jpeg = imageio::encode_jpeg(img, kJpegQuality);
  put("fuzz_dataset", "jpeg", "\x02" + std::string(jpeg.begin(), jpeg.end()));
  put("fuzz_dataset", "pgm", "\x02P5\n72 48\n255\n" + std::string(img.datastart, img.dataend));
  cv::Mat depth(24, 36, CV_32FC1, cv::Scalar(120.0f));
  depth.at<float>(0, 0) = NAN;
  dataset::write_depth_tiff(tmp + "/d.tiff", depth);
  put("fuzz_dataset", "tiff", "\x03" + slurp(tmp + "/d.tiff"));
  put("fuzz_dataset", "sensor_yaml", "\x04" + slurp(tmp + "/sensor.yaml"));
  put("fuzz_dataset", "cam_csv", "\x05#timestamp [ns],filename\n0,0.png\n");

  // fuzz_cdr: one valid sample of each type the targets' switch knows.
  ImuSample s;
  s.t_ns = 1'700'000'000'000'000'000LL;
  s.omega = Vec3(0.1, -0.2, 0.3);
  s.specific_force = Vec3(0.0, 0.5, 9.8);
  cdr("imu", 0, core::to_imu_msg(s, "i1"));
  cv::Mat small(12, 16, CV_8UC1, cv::Scalar(7));
  cdr("image", 1, core::to_image_msg(small, s.t_ns, "c1_optical_frame"));
  PinholeCamera cam;
  cam.width = 16; cam.height = 12; cam.fx = cam.fy = 10; cam.cx = 7.5; cam.cy = 5.5;
  cdr("camera_info", 2, core::to_camera_info_msg(cam, s.t_ns, "c1_optical_frame"));
  msg::StereoImagePair pair;
  pair.header().stamp(msg::to_time(s.t_ns));
  pair.stamp_left(msg::to_time(s.t_ns));
  pair.stamp_right(msg::to_time(s.t_ns));
  pair.left(core::to_image_msg(small, s.t_ns, "c1_optical_frame"));
  pair.right(core::to_image_msg(small, s.t_ns, "c2_optical_frame"));
  pair.left_info(core::to_camera_info_msg(cam, s.t_ns, "c1_optical_frame"));
  pair.right_info(core::to_camera_info_msg(cam, s.t_ns, "c2_optical_frame"));
  cdr("stereo_pair", 3, pair);
  cdr("prior", 4, core::to_prior_msg(prior, rig, s.t_ns));
  msg::VisualRelativePose vp;
  vp.stamp_pair(msg::to_time(s.t_ns));
  vp.pose_i1_i2(core::to_pose_msg(prior.T_mu));
  vp.pose_i1_i2_covariance(core::to_ros_covariance(prior.covariance()));
  vp.pose_i1_i2_vision(core::to_pose_msg(prior.T_mu));
  vp.pose_i1_i2_vision_covariance(core::to_ros_covariance(prior.covariance()));
  vp.status(static_cast<uint8_t>(VisionStatus::kAccepted));
  cdr("vision", 5, vp);
  msg::BaselineEstimate be;
  be.pose_c1_c2().pose(core::to_pose_msg(rig.T_c1_c2(prior.T_mu)));
  be.pose_i1_i2().pose(core::to_pose_msg(prior.T_mu));
  be.mode("full");
  cdr("estimate", 6, be);
  msg::TFMessage tf;
  msg::TransformStamped ts;
  ts.child_frame_id("i2");
  ts.transform(core::to_transform_msg(prior.T_mu));
  tf.transforms().push_back(ts);
  cdr("tf", 7, tf);
  msg::DiagnosticArray da;
  msg::DiagnosticStatus st;
  st.name("/flexstereo/filter");
  msg::KeyValue kv;
  kv.key("imu_rejected");
  kv.value("3");
  st.values().push_back(kv);
  da.status().push_back(st);
  cdr("diagnostics", 8, da);
  cdr("entities_info", 9, msg::ParticipantEntitiesInfo{});

  // fuzz_qos: the shipped profiles.
  put("fuzz_qos", "flexstereo_qos.xml", slurp(src + "/bringup/qos/flexstereo_qos.xml"));
  put("fuzz_qos", "minimal.xml", "<dds><profiles><data_writer profile_name=\"w\"/></profiles></dds>\n");

  // fuzz_mcap: each compression, and one cut short (no summary, no footer).
  for (auto c : {record::Compression::none, record::Compression::lz4, record::Compression::zstd}) {
    const std::string path = tmp + "/seed.mcap";
    fs::remove(path);
    {
      record::WriterOptions o;
      o.compression = c;
      o.chunk_size = 256;
      record::Writer w(path, o);
      const uint16_t sc = w.add_schema("sensor_msgs/msg/Imu", "ros2msg", "std_msgs/Header header\n");
      const uint16_t ch = w.add_channel(sc, "/flexstereo/imu1", "cdr", {{"offered_qos_profiles", ""}});
      for (uint32_t k = 0; k < 8; ++k) {
        const std::string payload(40 + k, char('a' + k));
        w.write(ch, 1000 + k, 1000 + k, reinterpret_cast<const uint8_t*>(payload.data()), payload.size(), k);
      }
      w.close();
    }
    const std::string bytes = slurp(path);
    const std::string name = c == record::Compression::none ? "none" : record::to_string(c);
    put("fuzz_mcap", name + ".mcap", bytes);
    if (c == record::Compression::zstd) put("fuzz_mcap", "cut_short.mcap", bytes.substr(0, bytes.size() * 2 / 3));
  }
  {  // A ros2 recording: full schema text, QoS metadata and rosbag2's Metadata record (indexed in the summary).
    const std::string path = tmp + "/seed.mcap";
    fs::remove(path);
    {
      record::WriterOptions o;
      o.chunk_size = 256;
      record::Ros2Writer w(path, o);
      const uint16_t ch = w.add_topic("/flexstereo/imu1", "sensor_msgs/msg/Imu", {false, false, 5});
      for (uint32_t k = 0; k < 6; ++k) {
        const std::string payload = std::string("\x00\x01\x00\x00", 4) + std::string(40 + k, char('a' + k));
        w.write(ch, 1000 + k, reinterpret_cast<const uint8_t*>(payload.data()), payload.size());
      }
      w.close();
    }
    put("fuzz_mcap", "rosbag2.mcap", slurp(path));
  }
  fs::remove_all(tmp);
  std::printf("seeds written to %s\n", out_dir.c_str());
  return 0;
}
