// Dataset round trip, EuRoC reading, and error messages that name the file and the line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <random>

#include "flexstereo/dataset/dataset.hpp"
#include "flexstereo/imageio/image_io.hpp"

namespace fs = std::filesystem;
using namespace flexstereo;
using namespace flexstereo::dataset;

namespace {

constexpr int kPngCompression = 1;  // fast zlib level, as the dataset writer uses

std::string fresh_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("flexstereo_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p.string();
}

void write_file(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << text;
}

template <typename F>
std::string error_of(F f) {
  try {
    f();
  } catch (const DatasetError& e) {
    return e.what();
  }
  return "";
}

// A small dataset written through DatasetWriter.
std::string make_dataset(const std::string& name, int n_frames) {
  const std::string dir = fresh_dir(name);
  const StereoRig rig = StereoRig::paper_default();
  DatasetWriter w(dir, rig);
  w.write_sim_config("seed: 7\n");
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  for (int k = 0; k < 20; ++k) {
    for (RigId r : {RigId::kRig1, RigId::kRig2}) {
      ImuSample s;
      s.t_ns = 5'000'000LL * k;
      s.rig = r;
      s.omega = Vec3(g(rng), g(rng), g(rng));
      s.specific_force = Vec3(g(rng), g(rng), 9.81 + g(rng));
      w.add_imu(s);
    }
    const Pose T_w_i1(exp_so3(Vec3(0.01 * k, 0.02, -0.3)), Vec3(k, 2.0, 50.0));
    const Pose T_w_i2 = T_w_i1 * Pose(exp_so3(Vec3(0.03 * std::sin(k), 0, 0)), Vec3(0, -3, 0.01 * k));
    w.add_ground_truth(5'000'000LL * k, T_w_i1, T_w_i2);
  }
  for (int i = n_frames - 1; i >= 0; --i) {  // out of order on purpose: close() sorts
    cv::Mat l(48, 72, CV_8UC1), r(48, 72, CV_8UC1), d(48, 72, CV_32FC1);
    cv::randu(l, 0, 255);
    cv::randu(r, 0, 255);
    cv::randu(d, 1.0, 500.0);
    d.at<float>(0, 0) = std::numeric_limits<float>::quiet_NaN();
    w.add_frame(50'000'000LL * i, l, r, d);
  }
  w.close();
  return dir;
}

}  // namespace

TEST(Dataset, RoundTripIsExact) {
  const std::string dir = make_dataset("roundtrip", 3);
  const Dataset ds = Dataset::open(dir);
  EXPECT_FALSE(ds.is_euroc());
  EXPECT_TRUE(ds.unavailable().empty());
  ASSERT_EQ(ds.imu1().size(), 20u);
  ASSERT_EQ(ds.imu2().size(), 20u);
  EXPECT_EQ(ds.imu2()[3].rig, RigId::kRig2);
  EXPECT_EQ(ds.imu_merged().size(), 40u);
  ASSERT_EQ(ds.frames().size(), 3u);
  EXPECT_EQ(ds.frames()[1].t_ns, 50'000'000LL);
  EXPECT_EQ(ds.load_left(0).type(), CV_8UC1);
  EXPECT_EQ(ds.load_right(2).size(), cv::Size(72, 48));
  const cv::Mat d = ds.load_depth(0);
  ASSERT_EQ(d.type(), CV_32FC1);
  EXPECT_TRUE(std::isnan(d.at<float>(0, 0)));
  EXPECT_EQ(ds.sim_config_text(), "seed: 7\n");
  EXPECT_NEAR(ds.rig().T_i1_i2_nominal.p.y(), -3.0, 1e-15);

  // Relative truth consistent with the world poses and the extrinsics, exactly (17 digits in files).
  ASSERT_EQ(ds.gt_T_i1_i2().size(), 20u);
  for (size_t k = 0; k < 20; ++k) {
    const Pose T = ds.gt_T_w_i1()[k].T.inverse() * ds.gt_T_w_i2()[k].T;
    EXPECT_LT(pose_error(T, ds.gt_T_i1_i2()[k].T).norm(), 1e-12);
    EXPECT_LT(pose_error(ds.rig().T_c1_c2(T), ds.gt_T_c1_c2()[k].T).norm(), 1e-12);
  }
  // Interpolation: exact at samples, between neighbours otherwise, none outside.
  EXPECT_LT(pose_error(*ds.gt_T_i1_i2_at(10'000'000), ds.gt_T_i1_i2()[2].T).norm(), 1e-15);
  const Pose mid = *ds.gt_T_i1_i2_at(12'500'000);
  EXPECT_NEAR(mid.p.z(), 0.025, 1e-12);
  EXPECT_FALSE(ds.gt_T_i1_i2_at(-1).has_value());
  EXPECT_FALSE(ds.gt_T_i1_i2_at(1'000'000'000).has_value());
}

TEST(Dataset, ImagesAndDepthRoundTripBitExact) {
  const std::string dir = fresh_dir("bits");
  DatasetWriter w(dir, StereoRig::paper_default());
  cv::Mat l(40, 60, CV_8UC1), r(40, 60, CV_8UC1), d(40, 60, CV_32FC1);
  cv::randu(l, 0, 256);
  cv::randu(r, 0, 256);
  cv::randu(d, 0.5, 3000.0);
  d.at<float>(5, 7) = std::numeric_limits<float>::quiet_NaN();
  w.add_frame(123, l, r, d);
  w.close();
  const Dataset ds = Dataset::open(dir);
  EXPECT_EQ(cv::norm(ds.load_left(0), l, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(ds.load_right(0), r, cv::NORM_INF), 0.0);
  const cv::Mat dr = ds.load_depth(0);
  ASSERT_EQ(dr.size(), d.size());
  EXPECT_EQ(std::memcmp(dr.data, d.data, d.total() * sizeof(float)), 0);
}

TEST(Dataset, WriterRefusesExistingDataset) {
  const std::string dir = make_dataset("exists", 1);
  const std::string msg = error_of([&] { DatasetWriter w(dir, StereoRig::paper_default()); });
  EXPECT_NE(msg.find(dir), std::string::npos) << msg;
}

TEST(Dataset, ErrorsNameFileAndLine) {
  const std::string dir = make_dataset("errors", 2);
  const std::string imu = dir + "/mav0/imu1/data.csv";
  {
    std::ofstream f(imu, std::ios::app);
    f << "999999999999,0.1,0.2,abc,0,0,9.8\n";
  }
  std::string msg = error_of([&] { Dataset::open(dir); });
  EXPECT_NE(msg.find(imu + ":22"), std::string::npos) << msg;  // header + 20 rows + bad row
  EXPECT_NE(msg.find("abc"), std::string::npos) << msg;

  fs::remove(imu);
  msg = error_of([&] { Dataset::open(dir); });
  EXPECT_NE(msg.find(imu), std::string::npos) << msg;

  const std::string pose = dir + "/bad_pose.csv";
  write_file(pose, "# header\n1,0,0,0,1,0,0,0\n2,0,0\n");
  msg = error_of([&] { read_pose_csv(pose); });
  EXPECT_NE(msg.find(pose + ":3"), std::string::npos) << msg;
  write_file(pose, "1,0,0,0,1,0,0,0\n1,0,0,0,1,0,0,0\n");
  msg = error_of([&] { read_pose_csv(pose); });
  EXPECT_NE(msg.find("increasing"), std::string::npos) << msg;
  write_file(pose, "1,0,0,0,2,0,0,0\n");
  msg = error_of([&] { read_pose_csv(pose); });
  EXPECT_NE(msg.find("unit"), std::string::npos) << msg;

  EXPECT_NE(error_of([&] { Dataset::open(dir + "/nope"); }).find("nope"), std::string::npos);
}

TEST(Dataset, CorruptAndMissingImagesNameTheFile) {
  const std::string dir = make_dataset("corrupt", 2);
  const Dataset ds = Dataset::open(dir);
  write_file(ds.frames()[0].cam0_path, "this is not a png");
  std::string msg = error_of([&] { ds.load_left(0); });
  EXPECT_NE(msg.find(ds.frames()[0].cam0_path), std::string::npos) << msg;
  fs::remove(ds.frames()[1].cam1_path);
  msg = error_of([&] { ds.load_right(1); });
  EXPECT_NE(msg.find(ds.frames()[1].cam1_path), std::string::npos) << msg;
  write_file(ds.frames()[1].depth_path, "garbage");
  msg = error_of([&] { ds.load_depth(1); });
  EXPECT_NE(msg.find(ds.frames()[1].depth_path), std::string::npos) << msg;
  EXPECT_NE(error_of([&] { ds.load_left(7); }).find("out of range"), std::string::npos);
}

TEST(Dataset, GarbageCsvsAndMalformedImagesNameTheFile) {
  const std::string dir = make_dataset("garbage", 2);
  const std::string cam0 = dir + "/mav0/cam0/data.csv", imu = dir + "/mav0/imu0/data.csv";
  const std::string cam0_orig = [&] {
    std::ifstream f(cam0);
    return std::string(std::istreambuf_iterator<char>(f), {});
  }();
  // Binary junk, a number out of range, a missing image: each names the CSV (and the line) it is in.
  const char junk[] = "#timestamp [ns],filename\n\x01\x02\xff\xfe,\x00\x7f\n";
  const std::vector<std::pair<std::string, std::string>> bad_cam_csvs = {
      {std::string(junk, sizeof(junk) - 1), cam0 + ":2"},
      {"#timestamp [ns],filename\n99999999999999999999999,x.png\n", cam0 + ":2"},
      {"#timestamp [ns],filename\n0,missing.png\n", "missing.png"},
  };
  for (const auto& [text, expected] : bad_cam_csvs) {
    write_file(cam0, text);
    const std::string msg = error_of([&] { Dataset::open(dir).load_left(0); });
    EXPECT_NE(msg.find(expected), std::string::npos) << msg;
  }
  write_file(cam0, cam0_orig);
  write_file(imu, "#timestamp\n1,2,3,4,5,6,nan_or_what\n");
  EXPECT_NE(error_of([&] { Dataset::open(dir); }).find(imu + ":2"), std::string::npos);
  write_file(imu, "");  // empty: no samples is a valid (IMU-less) stream, never a crash
  EXPECT_NO_THROW(read_imu_csv(imu, RigId::kRig1));

  // Truncated PNG, a 16-bit PNG and a colour PNG where mono8 is expected.
  const Dataset ds = Dataset::open(make_dataset("garbage_img", 1));
  const std::string png = ds.frames()[0].cam0_path;
  const std::vector<uint8_t> bytes = imageio::encode_png(cv::Mat(48, 72, CV_8UC1, cv::Scalar(9)), kPngCompression);
  write_file(png, std::string(bytes.begin(), bytes.begin() + bytes.size() / 2));
  EXPECT_NE(error_of([&] { ds.load_left(0); }).find(png), std::string::npos);
  imageio::write_png(png, cv::Mat(48, 72, CV_16UC1, cv::Scalar(900)), kPngCompression);
  EXPECT_NE(error_of([&] { ds.load_left(0); }).find(png), std::string::npos);
  imageio::write_png(png, cv::Mat(48, 72, CV_8UC3, cv::Scalar(1, 2, 3)), kPngCompression);
  EXPECT_NE(error_of([&] { ds.load_left(0); }).find(png), std::string::npos);
}

TEST(Dataset, ReadsRealEurocLayout) {
  const std::string dir = fresh_dir("euroc");
  const std::string cam_yaml =
      "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n  data: [0.0, -1.0, 0.0, -0.02,\n"
      "         1.0, 0.0, 0.0, 0.01,\n         0.0, 0.0, 1.0, 0.0,\n         0.0, 0.0, 0.0, 1.0]\n"
      "rate_hz: 20\nresolution: [752, 480]\ncamera_model: pinhole\n"
      "intrinsics: [458.654, 457.296, 367.215, 248.375]\ndistortion_model: radtan\n"
      "distortion_coefficients: [-0.28, 0.07, 0.0002, 0.00002]\n";
  write_file(dir + "/mav0/cam0/sensor.yaml", cam_yaml);
  write_file(dir + "/mav0/cam1/sensor.yaml", cam_yaml);
  cv::Mat img(480, 752, CV_8UC1, cv::Scalar(100));
  for (const char* c : {"cam0", "cam1"}) {
    write_file(std::string(dir) + "/mav0/" + c + "/data.csv", "#timestamp [ns],filename\n1000,1000.png\n");
    fs::create_directories(std::string(dir) + "/mav0/" + c + "/data");
    imageio::write_png(std::string(dir) + "/mav0/" + c + "/data/1000.png", img, kPngCompression);
  }
  write_file(dir + "/mav0/imu0/data.csv",
             "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y,w_RS_S_z,a_RS_S_x [m s^-2],a_RS_S_y,a_RS_S_z\n"
             "1000,0.1,0.2,0.3,9.0,0.1,0.2\n1005,0.1,0.2,0.3,9.0,0.1,0.2\n");
  write_file(dir + "/mav0/state_groundtruth_estimate0/data.csv",
             "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
             "v_x,v_y,v_z,bw_x,bw_y,bw_z,ba_x,ba_y,ba_z\n"
             "1000,1,2,3,1,0,0,0,0,0,0,0,0,0,0,0,0\n");
  const Dataset ds = Dataset::open(dir);
  EXPECT_TRUE(ds.is_euroc());
  EXPECT_EQ(ds.imu1().size(), 2u);
  EXPECT_TRUE(ds.imu2().empty());
  EXPECT_TRUE(ds.gt_T_i1_i2().empty());
  EXPECT_EQ(ds.gt_T_w_i1().size(), 1u);
  EXPECT_EQ(ds.frames().size(), 1u);
  EXPECT_TRUE(ds.load_depth(0).empty());
  EXPECT_EQ(ds.load_left(0).size(), cv::Size(752, 480));
  EXPECT_DOUBLE_EQ(ds.rig().cam1.fx, 458.654);
  EXPECT_NEAR(ds.rig().T_i1_c1.p.x(), -0.02, 1e-15);
  EXPECT_EQ(ds.distortion(0).size(), 4u);
  EXPECT_GE(ds.unavailable().size(), 3u);
}

// A writer that does not finish (killed, or left by an exception) leaves a dataset that is refused
// with a message, not a shorter one that reads as whole; a finished one holds no marker.
TEST(Dataset, UnfinishedWriterLeavesARefusedDataset) {
  const std::string dir = fresh_dir("unfinished");
  try {
    DatasetWriter w(dir, StereoRig::paper_default());
    const cv::Mat img(40, 60, CV_8UC1, cv::Scalar(100));
    w.add_frame(0, img, img, cv::Mat());
    throw std::runtime_error("rendering failed");
  } catch (const std::runtime_error&) {
  }
  const std::string msg = error_of([&] { Dataset::open(dir); });
  EXPECT_NE(msg.find("incomplete"), std::string::npos) << msg;
  EXPECT_NE(error_of([&] { DatasetWriter w(dir, StereoRig::paper_default()); }).find("incomplete"), std::string::npos);
  const std::string whole = make_dataset("finished", 1);
  EXPECT_FALSE(std::filesystem::exists(whole + "/" + kIncompleteMarker));
}
