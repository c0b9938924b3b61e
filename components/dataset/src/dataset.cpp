// Dataset reader (flexstereo and real EuRoC layouts) and writer.
#include "flexstereo/dataset/dataset.hpp"

#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include "flexstereo/imageio/image_io.hpp"
#include "internal.hpp"

namespace fs = std::filesystem;

namespace flexstereo::dataset {
namespace {


std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw DatasetError(path + ": cannot open");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// "#timestamp [ns],filename" -> stamp -> absolute image path.
std::map<int64_t, std::string> read_image_list(const std::string& sensor_dir) {
  const std::string csv = detail::join_path(sensor_dir, "data.csv");
  std::map<int64_t, std::string> out;
  for (const auto& r : detail::read_csv(csv, 2)) {
    const int64_t t = detail::parse_int64(csv, r, 0);
    if (!out.emplace(t, detail::join_path(detail::join_path(sensor_dir, "data"), r.cells[1])).second) {
      throw DatasetError(csv + ":" + std::to_string(r.line) + ": duplicate timestamp");
    }
  }
  return out;
}

cv::Mat load_mono8(const std::string& path) {
  if (!fs::exists(path)) throw DatasetError(path + ": image file missing");
  const cv::Mat m = detail::read_image(path, imageio::ReadMode::kUnchanged);
  if (m.type() != CV_8UC1) throw DatasetError(path + ": expected an 8-bit mono image");
  return m;
}

// EuRoC sensor.yaml starts with "%YAML:1.0", which yaml-cpp rejects: drop directive lines.
YAML::Node load_euroc_yaml(const std::string& path) {
  std::stringstream in(read_text(path)), cleaned;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '%') continue;
    cleaned << line << "\n";
  }
  try {
    return YAML::Load(cleaned.str());
  } catch (const YAML::Exception& e) {
    throw DatasetError(path + ": YAML error at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

struct EurocSensor {
  Pose T_B_S;
  PinholeCamera cam;
  std::vector<double> distortion;
};

EurocSensor read_euroc_sensor(const std::string& path, bool camera) {
  const YAML::Node n = load_euroc_yaml(path);
  EurocSensor s;
  try {
    const auto d = n["T_BS"]["data"].as<std::vector<double>>();
    if (d.size() != 16) throw DatasetError(path + ": key 'T_BS.data' must hold 16 numbers");
    Mat3 R;
    R << d[0], d[1], d[2], d[4], d[5], d[6], d[8], d[9], d[10];
    // Re-orthonormalise: the published matrices carry ~1e-9 rounding.
    Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    s.T_B_S = Pose(Quat(svd.matrixU() * svd.matrixV().transpose()), Vec3(d[3], d[7], d[11]));
    if (camera) {
      const auto res = n["resolution"].as<std::vector<int>>();
      const auto in = n["intrinsics"].as<std::vector<double>>();
      if (res.size() != 2) throw DatasetError(path + ": key 'resolution' must hold 2 numbers");
      if (in.size() != 4) throw DatasetError(path + ": key 'intrinsics' must hold [fu, fv, cu, cv]");
      s.cam.width = res[0];
      s.cam.height = res[1];
      s.cam.fx = in[0];
      s.cam.fy = in[1];
      s.cam.cx = in[2];
      s.cam.cy = in[3];
      if (n["distortion_coefficients"]) s.distortion = n["distortion_coefficients"].as<std::vector<double>>();
      try {
        // EuRoC writes "radial-tangential"; a file without the key but with coefficients is radtan too.
        const std::string model = n["distortion_model"] ? n["distortion_model"].as<std::string>()
                                                        : (s.distortion.empty() ? "none" : "radtan");
        s.cam.distortion_model = distortion_model_from_string(model);
        s.cam.distortion = s.distortion;
        if (!s.cam.has_distortion()) {
          s.cam.distortion_model = DistortionModel::kNone;
          s.cam.distortion.clear();
        }
        s.cam.validate(path);
      } catch (const ConfigError& e) {
        throw DatasetError(e.what());
      }
    }
  } catch (const YAML::Exception& e) {
    throw DatasetError(path + ": missing or malformed key (T_BS/resolution/intrinsics): " + e.msg);
  }
  return s;
}

}  // namespace

Dataset Dataset::open(const std::string& dir) {
  Dataset ds;
  ds.dir_ = dir;
  if (!fs::is_directory(dir)) throw DatasetError(dir + ": dataset directory not found");
  if (fs::exists(detail::join_path(dir, kIncompleteMarker))) {
    throw DatasetError(dir + ": incomplete dataset: its writer did not finish (interrupted or failed); write it again");
  }
  if (fs::exists(detail::join_path(dir, "sensor.yaml"))) {
    ds.open_flexstereo();
  } else if (fs::exists(detail::join_path(dir, "mav0/cam0/sensor.yaml"))) {
    ds.open_euroc();
  } else {
    throw DatasetError(dir +
                       ": neither a flexstereo dataset (sensor.yaml) nor a EuRoC sequence "
                       "(mav0/cam0/sensor.yaml)");
  }
  return ds;
}

void Dataset::read_frames(bool with_depth) {
  const auto c0 = read_image_list(detail::join_path(dir_, "mav0/cam0"));
  const auto c1 = read_image_list(detail::join_path(dir_, "mav0/cam1"));
  std::map<int64_t, std::string> d0;
  if (with_depth) d0 = read_image_list(detail::join_path(dir_, "mav0/depth0"));
  for (const auto& [t, p0] : c0) {
    const auto it = c1.find(t);
    if (it == c1.end()) {
      continue;
    }
    FrameRecord fr;
    fr.t_ns = t;
    fr.cam0_path = p0;
    fr.cam1_path = it->second;
    const auto id = d0.find(t);
    if (id != d0.end()) fr.depth_path = id->second;
    frames_.push_back(fr);
  }
  const bool any_depth =
      std::any_of(frames_.begin(), frames_.end(), [](const FrameRecord& f) { return !f.depth_path.empty(); });
  if (with_depth && !frames_.empty() && !any_depth) unavailable_.push_back("depth");
  const size_t skipped = c0.size() + c1.size() - 2 * frames_.size();
  if (skipped > 0) spdlog::warn("{}: {} cam0/cam1 stamps without a partner were skipped", dir_, skipped);
}

void Dataset::open_flexstereo() {
  try {
    // Cameras carry their lens distortion (distortion_model, distortion_coefficients): stages undistort.
    const ConfigNode c = ConfigNode::load_file(detail::join_path(dir_, "sensor.yaml"));
    rig_ = StereoRig::from_config(c);
    c.check_all_used();
  } catch (const ConfigError& e) {
    throw DatasetError(e.what());
  }
  imu1_ = read_imu_csv(detail::join_path(dir_, "mav0/imu0/data.csv"), RigId::kRig1);
  imu2_ = read_imu_csv(detail::join_path(dir_, "mav0/imu1/data.csv"), RigId::kRig2);
  const bool has_depth = fs::exists(detail::join_path(dir_, "mav0/depth0/data.csv"));
  if (!has_depth) unavailable_.push_back("depth");
  read_frames(has_depth);
  const std::string gt = detail::join_path(dir_, "mav0/groundtruth");
  gt_T_w_i1_ = read_pose_csv(detail::join_path(gt, "T_w_i1.csv"));
  gt_T_w_i2_ = read_pose_csv(detail::join_path(gt, "T_w_i2.csv"));
  gt_T_i1_i2_ = read_pose_csv(detail::join_path(gt, "T_i1_i2.csv"));
  gt_T_c1_c2_ = read_pose_csv(detail::join_path(gt, "T_c1_c2.csv"));
  if (fs::exists(detail::join_path(dir_, "sim_config.yaml"))) sim_config_text_ = read_text(detail::join_path(dir_, "sim_config.yaml"));
}

void Dataset::open_euroc() {
  euroc_ = true;
  const EurocSensor s0 = read_euroc_sensor(detail::join_path(dir_, "mav0/cam0/sensor.yaml"), true);
  const EurocSensor s1 = read_euroc_sensor(detail::join_path(dir_, "mav0/cam1/sensor.yaml"), true);
  EurocSensor si;  // body = IMU frame unless imu0/sensor.yaml says otherwise
  if (fs::exists(detail::join_path(dir_, "mav0/imu0/sensor.yaml")))
    si = read_euroc_sensor(detail::join_path(dir_, "mav0/imu0/sensor.yaml"), false);
  // One IMU: frames i1 and i2 are both that IMU, so T_i1_i2 = I and the cameras' T_BS give T_i_c.
  const Pose T_i_B = si.T_B_S.inverse();
  rig_.cam1 = s0.cam;
  rig_.cam2 = s1.cam;
  rig_.T_i1_c1 = T_i_B * s0.T_B_S;
  rig_.T_i2_c2 = T_i_B * s1.T_B_S;
  rig_.T_i1_i2_nominal = Pose::identity();
  rig_.imus = RigImus::kOne;
  dist0_ = s0.distortion;
  dist1_ = s1.distortion;
  imu1_ = read_imu_csv(detail::join_path(dir_, "mav0/imu0/data.csv"), RigId::kRig1);
  read_frames(false);
  const std::string gt = detail::join_path(dir_, "mav0/state_groundtruth_estimate0/data.csv");
  if (fs::exists(gt)) {
    // GT is of the body frame B; express it for the IMU frame i1: T_w_i1 = T_w_B · T_B_i1.
    gt_T_w_i1_ = detail::read_pose_rows(gt, 8);
    for (auto& sp : gt_T_w_i1_) sp.T = sp.T * si.T_B_S;
  } else {
    unavailable_.push_back("world ground truth T_w_i1");
  }
  unavailable_.insert(unavailable_.end(),
                      {"imu2 (EuRoC has one IMU)", "ground truth T_w_i2",
                       "relative ground truth T_i1_i2/T_c1_c2 (rigid rig: use sensor.yaml)", "depth"});
  std::string list;
  for (const auto& u : unavailable_) list += (list.empty() ? "" : "; ") + u;
  spdlog::warn("{}: real EuRoC sequence: unavailable: {}. Images are raw: cameras carry their {} distortion.", dir_,
               list, to_string(rig_.cam1.distortion_model));
}

std::vector<ImuSample> Dataset::imu_merged() const {
  std::vector<ImuSample> all(imu1_);
  all.insert(all.end(), imu2_.begin(), imu2_.end());
  std::stable_sort(all.begin(), all.end(), [](const ImuSample& a, const ImuSample& b) { return a.t_ns < b.t_ns; });
  return all;
}

cv::Mat Dataset::load_left(size_t i) const {
  if (i >= frames_.size()) throw DatasetError(dir_ + ": frame index " + std::to_string(i) + " out of range");
  return load_mono8(frames_[i].cam0_path);
}

cv::Mat Dataset::load_right(size_t i) const {
  if (i >= frames_.size()) throw DatasetError(dir_ + ": frame index " + std::to_string(i) + " out of range");
  return load_mono8(frames_[i].cam1_path);
}

cv::Mat Dataset::load_depth(size_t i) const {
  if (i >= frames_.size()) throw DatasetError(dir_ + ": frame index " + std::to_string(i) + " out of range");
  if (frames_[i].depth_path.empty()) return {};
  return read_depth_tiff(frames_[i].depth_path);
}

// ------------------------------------------------------------------------------------------------
struct DatasetWriter::Impl {
  int uncaught_at_start = std::uncaught_exceptions();  // unwinding past the writer: do not finish it
  std::mutex mu;
  std::vector<ImuSample> imu[2];
  std::vector<int64_t> frames, depth_frames;
  std::vector<StampedPose> T_w_i1, T_w_i2, T_i1_i2, T_c1_c2;
  bool closed = false;
};

DatasetWriter::DatasetWriter(const std::string& dir, const StereoRig& rig)
    : dir_(dir), rig_(rig), impl_(std::make_unique<Impl>()) {
  if (fs::exists(detail::join_path(dir, kIncompleteMarker))) {
    throw DatasetError(dir + ": holds an incomplete dataset (its writer did not finish); delete it first");
  }
  if (fs::exists(detail::join_path(dir, "sensor.yaml")) || fs::exists(detail::join_path(dir, "mav0"))) {
    throw DatasetError(dir + ": already holds a dataset; choose an empty or new directory");
  }
  std::error_code ec;
  for (const char* sub :
       {"mav0/cam0/data", "mav0/cam1/data", "mav0/depth0/data", "mav0/imu0", "mav0/imu1", "mav0/groundtruth"}) {
    fs::create_directories(detail::join_path(dir, sub), ec);
    if (ec) throw DatasetError(detail::join_path(dir, sub) + ": cannot create directory: " + ec.message());
  }
  detail::write_text(detail::join_path(dir, kIncompleteMarker), "written by DatasetWriter; removed when it finishes\n");
  try {
    rig.save(detail::join_path(dir, "sensor.yaml"));
  } catch (const ConfigError& e) {
    throw DatasetError(e.what());
  }
}

DatasetWriter::~DatasetWriter() {
  // Left by an exception: the marker stays, so the partial dataset is refused, not taken as whole.
  if (impl_ && !impl_->closed && std::uncaught_exceptions() == impl_->uncaught_at_start) {
    try {
      close();
    } catch (const std::exception& e) {
      spdlog::error("DatasetWriter: {}", e.what());
    }
  }
}

void DatasetWriter::write_sim_config(const std::string& yaml_text) {
  detail::write_text(detail::join_path(dir_, "sim_config.yaml"), yaml_text);
}

void DatasetWriter::add_imu(const ImuSample& s) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->imu[s.rig == RigId::kRig1 ? 0 : 1].push_back(s);
}

void DatasetWriter::add_frame(int64_t t_ns, const cv::Mat& left, const cv::Mat& right, const cv::Mat& depth) {
  const std::string name = std::to_string(t_ns);
  for (const cv::Mat* m : {&left, &right}) {
    if (m->type() != CV_8UC1 || m->empty()) throw DatasetError(dir_ + ": frame " + name + ": images must be CV_8UC1");
  }
  // Fast zlib level: PNG stays lossless and deterministic, encoding is 3x quicker than the default.
  constexpr int kPngCompression = 1;
  const std::string p0 = detail::join_path(dir_, "mav0/cam0/data/" + name + ".png");
  const std::string p1 = detail::join_path(dir_, "mav0/cam1/data/" + name + ".png");
  try {
    imageio::write_png(p0, left, kPngCompression);
    imageio::write_png(p1, right, kPngCompression);
  } catch (const imageio::ImageError& e) {
    throw DatasetError(e.what());
  }
  if (!depth.empty()) write_depth_tiff(detail::join_path(dir_, "mav0/depth0/data/" + name + ".tiff"), depth);
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->frames.push_back(t_ns);
  if (!depth.empty()) impl_->depth_frames.push_back(t_ns);
}

void DatasetWriter::add_ground_truth(int64_t t_ns, const Pose& T_w_i1, const Pose& T_w_i2) {
  const Pose T_i1_i2 = T_w_i1.inverse() * T_w_i2;
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->T_w_i1.push_back({t_ns, T_w_i1});
  impl_->T_w_i2.push_back({t_ns, T_w_i2});
  impl_->T_i1_i2.push_back({t_ns, T_i1_i2});
  impl_->T_c1_c2.push_back({t_ns, rig_.T_c1_c2(T_i1_i2)});
}

void DatasetWriter::close() {
  std::lock_guard<std::mutex> lock(impl_->mu);
  if (impl_->closed) return;
  impl_->closed = true;
  auto by_t = [](const auto& a, const auto& b) { return a.t_ns < b.t_ns; };
  for (int k = 0; k < 2; ++k) {
    std::stable_sort(impl_->imu[k].begin(), impl_->imu[k].end(), by_t);
    write_imu_csv(detail::join_path(dir_, k == 0 ? "mav0/imu0/data.csv" : "mav0/imu1/data.csv"), impl_->imu[k]);
  }
  auto write_list = [&](std::vector<int64_t>& ts, const std::string& sensor, const char* ext) {
    std::sort(ts.begin(), ts.end());
    std::string s = "#timestamp [ns],filename\n";
    for (int64_t t : ts) s += std::to_string(t) + "," + std::to_string(t) + ext + "\n";
    detail::write_text(detail::join_path(dir_, "mav0/" + sensor + "/data.csv"), s);
  };
  write_list(impl_->frames, "cam0", ".png");
  write_list(impl_->frames, "cam1", ".png");
  write_list(impl_->depth_frames, "depth0", ".tiff");
  const std::string gt = detail::join_path(dir_, "mav0/groundtruth/");
  for (auto* v : {&impl_->T_w_i1, &impl_->T_w_i2, &impl_->T_i1_i2, &impl_->T_c1_c2}) {
    std::stable_sort(v->begin(), v->end(), by_t);
  }
  write_pose_csv(gt + "T_w_i1.csv", impl_->T_w_i1);
  write_pose_csv(gt + "T_w_i2.csv", impl_->T_w_i2);
  write_pose_csv(gt + "T_i1_i2.csv", impl_->T_i1_i2);
  write_pose_csv(gt + "T_c1_c2.csv", impl_->T_c1_c2);
  std::error_code ec;
  fs::remove(detail::join_path(dir_, kIncompleteMarker), ec);  // last: the dataset is whole
  if (ec) throw DatasetError(detail::join_path(dir_, kIncompleteMarker) + ": cannot remove: " + ec.message());
}

}  // namespace flexstereo::dataset
