// Dataset readers. The first byte picks what the rest replaces in a small valid dataset written at
// start-up: 0 pose CSV, 1 IMU CSV, 2 camera image (Dataset::load_left; PNG, JPEG or PGM, read by
// content), 3 depth TIFF, 4 sensor.yaml, 5 cam0/data.csv (both via Dataset::open). Every error must
// be a DatasetError naming the file (or, for Dataset::open, a file inside the dataset); anything else
// escaping, or a crash, is a finding.
#include <opencv2/core.hpp>

#include "flexstereo/dataset/dataset.hpp"
#include "fuzz_util.hpp"

using namespace flexstereo;
using namespace flexstereo::dataset;
namespace fs = std::filesystem;

namespace {

std::string make_dataset(const std::string& dir) {
  fs::remove_all(dir);
  DatasetWriter w(dir, StereoRig::paper_default());
  for (int k = 0; k < 4; ++k) {
    for (RigId r : {RigId::kRig1, RigId::kRig2}) {
      ImuSample s;
      s.t_ns = 5'000'000LL * k;
      s.rig = r;
      s.specific_force = Vec3(0, 0, 9.81);
      w.add_imu(s);
    }
    w.add_ground_truth(5'000'000LL * k, Pose(), Pose(Quat::Identity(), Vec3(0, -3, 0)));
  }
  const cv::Mat img(48, 72, CV_8UC1, cv::Scalar(128));
  w.add_frame(0, img, img, cv::Mat(48, 72, CV_32FC1, cv::Scalar(100.0f)));
  w.close();
  return dir;
}

std::string read_all(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

// Replaces `rel` inside the dataset for one call, then puts the original back.
template <class F>
void with_file(const std::string& dir, const std::string& rel, const uint8_t* d, size_t n, F&& f) {
  const std::string path = dir + "/" + rel;
  const std::string orig = read_all(path);
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(d), n);
  try {
    f(path);
  } catch (const DatasetError& e) {
    fuzz::expect_names(e, dir);
  }
  std::ofstream(path, std::ios::binary | std::ios::trunc) << orig;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string dir = make_dataset(fuzz::scratch_dir() + "/dataset");
  static const Dataset ds = Dataset::open(dir);
  if (size < 1) return 0;
  const uint8_t which = data[0] % 6;
  const uint8_t* d = data + 1;
  const size_t n = size - 1;
  try {
    switch (which) {
      case 0: {
        const std::string p = fuzz::write_scratch("pose.csv", d, n);
        try { read_pose_csv(p); } catch (const DatasetError& e) { fuzz::expect_names(e, p); }
        break;
      }
      case 1: {
        const std::string p = fuzz::write_scratch("imu.csv", d, n);
        try { read_imu_csv(p, RigId::kRig2); } catch (const DatasetError& e) { fuzz::expect_names(e, p); }
        break;
      }
      case 2: {
        const std::string p = ds.frames()[0].cam0_path;
        with_file(dir, fs::relative(p, dir).string(), d, n, [&](const std::string&) {
          const cv::Mat m = ds.load_left(0);
          if (m.type() != CV_8UC1 || m.empty()) std::abort();  // the documented contract
        });
        break;
      }
      case 3: {
        const std::string p = fuzz::write_scratch("depth.tiff", d, n);
        try {
          const cv::Mat m = read_depth_tiff(p);
          if (m.type() != CV_32FC1) std::abort();
        } catch (const DatasetError& e) {
          fuzz::expect_names(e, p);
        }
        break;
      }
      case 4: with_file(dir, "sensor.yaml", d, n, [&](const std::string&) { Dataset::open(dir); }); break;
      case 5: with_file(dir, "mav0/cam0/data.csv", d, n, [&](const std::string&) { Dataset::open(dir); }); break;
    }
  } catch (const DatasetError& e) {
    fuzz::expect_names(e, dir);
  }
  return 0;
}
