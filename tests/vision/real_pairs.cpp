#include "real_pairs.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "flexstereo/imageio/image_io.hpp"

namespace flexstereo::vision::test {
namespace fs = std::filesystem;
namespace {

std::map<std::string, std::vector<double>> read_kitti_calib(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::map<std::string, std::vector<double>> out;
  std::string line;
  while (std::getline(in, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::istringstream vs(line.substr(colon + 1));
    std::vector<double> v;
    for (double x; vs >> x;) v.push_back(x);
    out[line.substr(0, colon)] = v;
  }
  return out;
}

const std::vector<double>& need(const std::map<std::string, std::vector<double>>& m, const std::string& key,
                                size_t n, const std::string& path) {
  const auto it = m.find(key);
  if (it == m.end() || it->second.size() != n) {
    throw std::runtime_error(path + ": missing or malformed '" + key + "' (" + std::to_string(n) + " numbers)");
  }
  return it->second;
}

cv::Mat read_gray(const fs::path& p) { return imageio::read_image(p.string(), imageio::ReadMode::kGrayscale); }

RealSequence load_kitti(const fs::path& dir, size_t max_pairs) {
  const std::string calib = (dir / "calib/calib_cam_to_cam.txt").string();
  const auto c = read_kitti_calib(calib);
  RealSequence s;
  s.name = "kitti_2011_09_26";
  PinholeCamera* cams[2] = {&s.cam1, &s.cam2};
  for (int i = 0; i < 2; ++i) {
    const std::string id = "0" + std::to_string(i);
    const auto& K = need(c, "K_" + id, 9, calib);
    const auto& S = need(c, "S_" + id, 2, calib);
    PinholeCamera& cam = *cams[i];
    cam.width = static_cast<int>(S[0]);
    cam.height = static_cast<int>(S[1]);
    cam.fx = K[0];
    cam.cx = K[2];
    cam.fy = K[4];
    cam.cy = K[5];
    cam.distortion_model = DistortionModel::kRadTan;
    cam.distortion = need(c, "D_" + id, 5, calib);
  }
  // x_cam1 = R_01 x_cam0 + T_01, so T_c1_c2 (c1 = cam 0, c2 = cam 1) is its inverse.
  const auto& R = need(c, "R_01", 9, calib);
  const auto& T = need(c, "T_01", 3, calib);
  Mat3 R01;
  R01 << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
  const Vec3 T01(T[0], T[1], T[2]);
  s.T_c1_c2 = Pose(Quat(R01.transpose()).normalized(), -(R01.transpose() * T01));
  std::vector<fs::path> lefts;
  for (const auto& e : fs::directory_iterator(dir / "data/image_00/data")) lefts.push_back(e.path());
  std::sort(lefts.begin(), lefts.end());
  for (const fs::path& l : lefts) {
    if (max_pairs && s.pairs.size() >= max_pairs) break;
    const fs::path r = dir / "data/image_01/data" / l.filename();
    s.pairs.push_back({l.stem().string(), read_gray(l), read_gray(r)});
  }
  return s;
}

RealSequence load_boofcv(const fs::path& dir, size_t max_pairs) {
  const std::string calib = (dir / "calibration/stereo.yaml").string();
  const YAML::Node y = YAML::LoadFile(calib);
  RealSequence s;
  s.name = "boofcv_bumblebee2";
  auto cam_of = [&](const char* side) {
    const YAML::Node p = y[side]["pinhole"], d = y[side]["radial_tangential"];
    if (!p || !d) throw std::runtime_error(calib + ": missing " + side + ".pinhole / radial_tangential");
    PinholeCamera cam;
    cam.width = p["width"].as<int>();
    cam.height = p["height"].as<int>();
    cam.fx = p["fx"].as<double>();
    cam.fy = p["fy"].as<double>();
    cam.cx = p["cx"].as<double>();
    cam.cy = p["cy"].as<double>();
    const auto radial = d["radial"].as<std::vector<double>>();
    cam.distortion_model = DistortionModel::kRadTan;
    cam.distortion = {radial.size() > 0 ? radial[0] : 0.0, radial.size() > 1 ? radial[1] : 0.0,
                      d["t1"].as<double>(), d["t2"].as<double>(), radial.size() > 2 ? radial[2] : 0.0};
    return cam;
  };
  s.cam1 = cam_of("left");
  s.cam2 = cam_of("right");
  const YAML::Node rl = y["rightToLeft"];  // x_left = R x_right + t, t in millimetres
  const auto r = rl["rotation"].as<std::vector<double>>();
  if (r.size() != 9) throw std::runtime_error(calib + ": rightToLeft.rotation must have 9 numbers");
  Mat3 R;
  R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  s.T_c1_c2 = Pose(Quat(R).normalized(), 1e-3 * Vec3(rl["x"].as<double>(), rl["y"].as<double>(), rl["z"].as<double>()));
  std::vector<fs::path> lefts;
  for (const auto& e : fs::directory_iterator(dir / "pairs")) {
    const std::string n = e.path().filename().string();
    if (n.size() > 9 && n.substr(n.size() - 9) == "_left.jpg") lefts.push_back(e.path());
  }
  std::sort(lefts.begin(), lefts.end());
  for (const fs::path& l : lefts) {
    if (max_pairs && s.pairs.size() >= max_pairs) break;
    std::string stem = l.filename().string();
    stem = stem.substr(0, stem.size() - 9);
    s.pairs.push_back({stem, read_gray(l), read_gray(dir / "pairs" / (stem + "_right.jpg"))});
  }
  return s;
}

}  // namespace

RealSequence load_real_sequence(const std::string& dir, size_t max_pairs) {
  const fs::path d(dir);
  if (fs::exists(d / "calib/calib_cam_to_cam.txt")) return load_kitti(d, max_pairs);
  if (fs::exists(d / "calibration/stereo.yaml")) return load_boofcv(d, max_pairs);
  throw std::runtime_error(dir + ": neither calib/calib_cam_to_cam.txt (KITTI) nor calibration/stereo.yaml (BoofCV)");
}

std::string shared_data_dir() {
  const fs::path d = fs::path(FLEXSTEREO_SHARED_DIR) / "data";
  return fs::is_directory(d) ? d.string() : std::string();
}

}  // namespace flexstereo::vision::test
