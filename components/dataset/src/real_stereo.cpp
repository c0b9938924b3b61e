// Real stereo recordings: KITTI raw (calib_cam_to_cam.txt + image_00/01) and BoofCV (stereo.yaml + pairs).
#include "flexstereo/dataset/real_stereo.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "flexstereo/dataset/dataset.hpp"
#include "internal.hpp"

namespace fs = std::filesystem;

namespace flexstereo::dataset {
namespace {

constexpr int64_t kNsPerS = 1'000'000'000LL;
constexpr double kMmPerM = 1000.0;


std::string folder_name(const std::string& dir) {
  fs::path p = fs::absolute(fs::path(dir)).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();  // "dir/" -> "dir"
  return p.filename().string();
}

Mat3 orthonormalised(const Mat3& R) {
  // Published matrices are rounded to 7 digits: project back onto SO(3).
  Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 out = svd.matrixU() * svd.matrixV().transpose();
  if (out.determinant() < 0) throw DatasetError("rotation matrix is a reflection (determinant < 0)");
  return out;
}

void check_rotation(const Mat3& R, const std::string& where) {
  const double err = (R * R.transpose() - Mat3::Identity()).norm();
  constexpr double kMaxOrthonormalityError = 1e-4;  // 7-digit rounding gives ~1e-7
  if (!(err < kMaxOrthonormalityError)) throw DatasetError(where + ": not a rotation matrix (|R Rᵀ - I| = " + std::to_string(err) + ")");
}

cv::Mat load_gray(const std::string& path) {
  if (!fs::exists(path)) throw DatasetError(path + ": image file missing");
  return detail::read_image(path, imageio::ReadMode::kGrayscale);
}

void check_size(const cv::Mat& im, const PinholeCamera& cam, const std::string& path) {
  if (im.cols != cam.width || im.rows != cam.height) {
    throw DatasetError(path + ": image is " + std::to_string(im.cols) + "x" + std::to_string(im.rows) +
                       ", the calibration says " + std::to_string(cam.width) + "x" + std::to_string(cam.height));
  }
}

void validate_camera(const PinholeCamera& cam, const std::string& where) {
  try {
    cam.validate(where);
  } catch (const ConfigError& e) {
    throw DatasetError(e.what());
  }
}

// ---- KITTI raw ------------------------------------------------------------------------------------

/// "KEY: v v v ..." lines of a KITTI calibration text file.
std::map<std::string, std::vector<double>> read_kitti_calib(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw DatasetError(path + ": cannot open");
  std::map<std::string, std::vector<double>> out;
  std::string line;
  while (std::getline(f, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = line.substr(0, colon);
    std::istringstream ss(line.substr(colon + 1));
    std::vector<double> v;
    std::string tok;
    bool numeric = true;
    while (ss >> tok) {
      try {
        size_t used = 0;
        v.push_back(std::stod(tok, &used));
        if (used != tok.size()) numeric = false;
      } catch (const std::exception&) {
        numeric = false;
      }
    }
    if (numeric) out[key] = v;  // calib_time: 09-Jan-2012 ... is not numeric: skipped
  }
  return out;
}

const std::vector<double>& kitti_key(const std::map<std::string, std::vector<double>>& c, const std::string& path,
                                     const std::string& key, size_t n) {
  const auto it = c.find(key);
  if (it == c.end()) throw DatasetError(path + ": key '" + key + "' missing");
  if (it->second.size() != n) {
    throw DatasetError(path + ": key '" + key + "' must hold " + std::to_string(n) + " numbers, has " +
                       std::to_string(it->second.size()));
  }
  for (double v : it->second) {
    if (!std::isfinite(v)) throw DatasetError(path + ": key '" + key + "' holds a non-finite number");
  }
  return it->second;
}

Mat3 row_major3(const std::vector<double>& v, size_t offset = 0) {
  Mat3 R;
  R << v[offset + 0], v[offset + 1], v[offset + 2], v[offset + 3], v[offset + 4], v[offset + 5], v[offset + 6],
      v[offset + 7], v[offset + 8];
  return R;
}

PinholeCamera kitti_camera(const std::map<std::string, std::vector<double>>& c, const std::string& path,
                           const std::string& idx) {
  const auto& S = kitti_key(c, path, "S_" + idx, 2);
  const auto& K = kitti_key(c, path, "K_" + idx, 9);
  const auto it = c.find("D_" + idx);
  if (it == c.end()) throw DatasetError(path + ": key 'D_" + idx + "' missing");
  PinholeCamera cam;
  cam.width = int(std::lround(S[0]));
  cam.height = int(std::lround(S[1]));
  if (K[1] != 0.0) throw DatasetError(path + ": key 'K_" + idx + "' has skew, which a pinhole camera here cannot represent");
  cam.fx = K[0];
  cam.cx = K[2];
  cam.fy = K[4];
  cam.cy = K[5];
  cam.distortion_model = DistortionModel::kRadTan;  // KITTI: plumb_bob k1 k2 p1 p2 k3
  cam.distortion = it->second;
  validate_camera(cam, path + ": camera " + idx);
  return cam;
}

/// "2011-09-26 14:05:35.500923136" (UTC) -> ns since the epoch.
int64_t parse_kitti_time(const std::string& s, const std::string& where) {
  std::tm tm{};
  int year = 0, mon = 0, day = 0, hh = 0, mm = 0;
  char frac[32] = {0};
  int isec = 0;
  if (std::sscanf(s.c_str(), "%d-%d-%d %d:%d:%d.%31s", &year, &mon, &day, &hh, &mm, &isec, frac) < 6) {
    throw DatasetError(where + ": not a 'YYYY-MM-DD hh:mm:ss.fffffffff' time: '" + s + "'");
  }
  tm.tm_year = year - 1900;
  tm.tm_mon = mon - 1;
  tm.tm_mday = day;
  tm.tm_hour = hh;
  tm.tm_min = mm;
  tm.tm_sec = isec;
  const int64_t whole = int64_t(timegm(&tm));
  std::string f(frac);
  if (f.size() > 9 || !std::all_of(f.begin(), f.end(), [](char ch) { return ch >= '0' && ch <= '9'; })) {
    throw DatasetError(where + ": bad fraction of a second in '" + s + "'");
  }
  f.resize(9, '0');
  return whole * kNsPerS + std::stoll(f);
}

std::vector<int64_t> read_kitti_timestamps(const std::string& path) {
  std::vector<int64_t> out;
  std::ifstream f(path);
  if (!f) return out;
  std::string line;
  int n = 0;
  while (std::getline(f, line)) {
    ++n;
    if (line.empty()) continue;
    out.push_back(parse_kitti_time(line, path + ":" + std::to_string(n)));
  }
  return out;
}

RealStereoSequence open_kitti(const std::string& dir) {
  RealStereoSequence seq;
  // "kitti_2011_09_26_raw" -> "kitti_2011_09_26"
  seq.name = folder_name(dir);
  if (seq.name.rfind("kitti", 0) != 0) seq.name = "kitti_" + seq.name;
  if (seq.name.size() > 4 && seq.name.substr(seq.name.size() - 4) == "_raw") seq.name.resize(seq.name.size() - 4);
  const std::string calib = detail::join_path(dir, "calib/calib_cam_to_cam.txt");
  const auto c = read_kitti_calib(calib);
  seq.cam1 = kitti_camera(c, calib, "00");
  seq.cam2 = kitti_camera(c, calib, "01");
  // x_cam1 = R_01 x_cam0 + T_01: that is T_c2_c1 (c1 = KITTI cam 0, c2 = KITTI cam 1).
  const Mat3 R01 = row_major3(kitti_key(c, calib, "R_01", 9));
  check_rotation(R01, calib + ": key 'R_01'");
  const auto& T01 = kitti_key(c, calib, "T_01", 3);
  seq.T_c1_c2 = Pose(Quat(orthonormalised(R01)), Vec3(T01[0], T01[1], T01[2])).inverse();

  const std::string left_dir = detail::join_path(dir, "data/image_00/data"), right_dir = detail::join_path(dir, "data/image_01/data");
  if (!fs::is_directory(left_dir)) throw DatasetError(left_dir + ": left image folder missing");
  if (!fs::is_directory(right_dir)) throw DatasetError(right_dir + ": right image folder missing");
  const auto stamps = read_kitti_timestamps(detail::join_path(dir, "data/image_00/timestamps.txt"));
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(left_dir)) {
    if (e.path().extension() == ".png") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw DatasetError(left_dir + ": no .png images");
  for (const auto& p : files) {
    RealStereoPair pair;
    pair.name = p.stem().string();
    const std::string rp = detail::join_path(right_dir, p.filename().string());
    pair.left = load_gray(p.string());
    pair.right = load_gray(rp);
    check_size(pair.left, seq.cam1, p.string());
    check_size(pair.right, seq.cam2, rp);
    size_t frame = 0;
    try {
      frame = std::stoul(pair.name);
    } catch (const std::exception&) {
      throw DatasetError(p.string() + ": KITTI image names are frame numbers");
    }
    if (frame < stamps.size()) {
      pair.t_ns = stamps[frame];
    } else {
      pair.t_ns = int64_t(frame) * kNsPerS / 10;  // no timestamps.txt: the nominal 10 Hz
    }
    seq.pairs.push_back(std::move(pair));
  }
  return seq;
}

// ---- BoofCV ---------------------------------------------------------------------------------------

YAML::Node yaml_key(const YAML::Node& n, const std::string& path, const std::string& key, const std::string& where) {
  const YAML::Node v = n[key];
  if (!v) throw DatasetError(path + ": key '" + where + key + "' missing");
  return v;
}

double yaml_double(const YAML::Node& n, const std::string& path, const std::string& key, const std::string& where) {
  const YAML::Node v = yaml_key(n, path, key, where);
  try {
    const double d = v.as<double>();
    if (!std::isfinite(d)) throw DatasetError(path + ": key '" + where + key + "' is not finite");
    return d;
  } catch (const YAML::Exception&) {
    throw DatasetError(path + ": key '" + where + key + "' is not a number");
  }
}

PinholeCamera boofcv_camera(const YAML::Node& root, const std::string& path, const std::string& side) {
  const YAML::Node n = yaml_key(root, path, side, "");
  const std::string where = side + ".";
  const std::string model = n["model"] ? n["model"].as<std::string>() : "pinhole_radial_tangential";
  if (model != "pinhole_radial_tangential" && model != "pinhole") {
    throw DatasetError(path + ": key '" + where + "model': camera model '" + model +
                       "' is not supported (pinhole_radial_tangential or pinhole)");
  }
  const YAML::Node p = yaml_key(n, path, "pinhole", where);
  const std::string pw = where + "pinhole.";
  PinholeCamera cam;
  cam.fx = yaml_double(p, path, "fx", pw);
  cam.fy = yaml_double(p, path, "fy", pw);
  cam.cx = yaml_double(p, path, "cx", pw);
  cam.cy = yaml_double(p, path, "cy", pw);
  cam.width = int(std::lround(yaml_double(p, path, "width", pw)));
  cam.height = int(std::lround(yaml_double(p, path, "height", pw)));
  if (p["skew"] && yaml_double(p, path, "skew", pw) != 0.0) {
    throw DatasetError(path + ": key '" + pw + "skew' is non-zero, which a pinhole camera here cannot represent");
  }
  if (const YAML::Node rt = n["radial_tangential"]) {
    const std::string rw = where + "radial_tangential.";
    std::vector<double> radial;
    if (rt["radial"] && !rt["radial"].IsNull()) {
      try {
        radial = rt["radial"].as<std::vector<double>>();
      } catch (const YAML::Exception&) {
        throw DatasetError(path + ": key '" + rw + "radial' must be a list of numbers");
      }
    }
    if (radial.size() > 3) {
      throw DatasetError(path + ": key '" + rw + "radial' has " + std::to_string(radial.size()) +
                         " coefficients; radtan takes at most 3 (k1 k2 k3)");
    }
    const double t1 = rt["t1"] ? yaml_double(rt, path, "t1", rw) : 0.0;
    const double t2 = rt["t2"] ? yaml_double(rt, path, "t2", rw) : 0.0;
    radial.resize(std::max<size_t>(radial.size(), 2), 0.0);
    cam.distortion = {radial[0], radial[1], t1, t2};
    if (radial.size() == 3) cam.distortion.push_back(radial[2]);
    cam.distortion_model = DistortionModel::kRadTan;
  }
  validate_camera(cam, path + ": camera '" + side + "'");
  return cam;
}

RealStereoSequence open_boofcv(const std::string& dir) {
  RealStereoSequence seq;
  seq.name = folder_name(dir);
  if (seq.name.rfind("boofcv", 0) != 0) seq.name = "boofcv_" + seq.name;
  const std::string calib = detail::join_path(dir, "calibration/stereo.yaml");
  YAML::Node root;
  try {
    root = YAML::LoadFile(calib);
  } catch (const YAML::Exception& e) {
    throw DatasetError(calib + ": YAML error at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  seq.cam1 = boofcv_camera(root, calib, "left");
  seq.cam2 = boofcv_camera(root, calib, "right");
  // rightToLeft maps right-camera coordinates into the left camera: x_c1 = R x_c2 + t, t in millimetres.
  const YAML::Node r2l = yaml_key(root, calib, "rightToLeft", "");
  std::vector<double> rot;
  try {
    rot = yaml_key(r2l, calib, "rotation", "rightToLeft.").as<std::vector<double>>();
  } catch (const YAML::Exception&) {
    throw DatasetError(calib + ": key 'rightToLeft.rotation' must be a list of 9 numbers");
  }
  if (rot.size() != 9) throw DatasetError(calib + ": key 'rightToLeft.rotation' must hold 9 numbers (row-major 3x3)");
  const Mat3 R = row_major3(rot);
  check_rotation(R, calib + ": key 'rightToLeft.rotation'");
  const Vec3 t_mm(yaml_double(r2l, calib, "x", "rightToLeft."), yaml_double(r2l, calib, "y", "rightToLeft."),
                  yaml_double(r2l, calib, "z", "rightToLeft."));
  seq.T_c1_c2 = Pose(Quat(orthonormalised(R)), t_mm / kMmPerM);

  const std::string pairs_dir = detail::join_path(dir, "pairs");
  if (!fs::is_directory(pairs_dir)) throw DatasetError(pairs_dir + ": image pair folder missing");
  std::vector<fs::path> lefts;
  for (const auto& e : fs::directory_iterator(pairs_dir)) {
    const std::string stem = e.path().stem().string();
    const std::string ext = e.path().extension().string();
    if ((ext == ".jpg" || ext == ".png") && stem.size() > 5 && stem.substr(stem.size() - 5) == "_left") {
      lefts.push_back(e.path());
    }
  }
  std::sort(lefts.begin(), lefts.end());
  if (lefts.empty()) throw DatasetError(pairs_dir + ": no <name>_left.jpg|png images");
  int64_t i = 0;
  for (const auto& lp : lefts) {
    RealStereoPair pair;
    const std::string stem = lp.stem().string();
    pair.name = stem.substr(0, stem.size() - 5);
    const std::string rp = detail::join_path(pairs_dir, pair.name + "_right" + lp.extension().string());
    pair.left = load_gray(lp.string());
    pair.right = load_gray(rp);
    check_size(pair.left, seq.cam1, lp.string());
    check_size(pair.right, seq.cam2, rp);
    pair.t_ns = (i++) * kNsPerS;  // single shots without capture times
    seq.pairs.push_back(std::move(pair));
  }
  return seq;
}

}  // namespace

RealStereoSequence RealStereoSequence::open(const std::string& dir) {
  if (!fs::is_directory(dir)) throw DatasetError(dir + ": real stereo folder not found");
  if (fs::exists(detail::join_path(dir, "calib/calib_cam_to_cam.txt"))) return open_kitti(dir);
  if (fs::exists(detail::join_path(dir, "calibration/stereo.yaml"))) return open_boofcv(dir);
  throw DatasetError(dir +
                     ": neither KITTI raw (calib/calib_cam_to_cam.txt + data/image_00, image_01) nor a BoofCV stereo "
                     "set (calibration/stereo.yaml + pairs/<name>_left|right.jpg)");
}

StereoRig to_stereo_rig(const RealStereoSequence& seq) {
  StereoRig rig;
  rig.cam1 = seq.cam1;
  rig.cam2 = seq.cam2;
  rig.T_i1_c1 = Pose::identity();
  rig.T_i2_c2 = Pose::identity();
  rig.T_i1_i2_nominal = seq.T_c1_c2;
  rig.imus = RigImus::kNone;
  return rig;
}

RealLidar read_kitti_velodyne(const std::string& dir) {
  RealLidar out;
  const std::string calib = detail::join_path(dir, "calib/calib_velo_to_cam.txt");
  const std::string scans = detail::join_path(dir, "data/velodyne_points/data");
  if (!fs::exists(calib) || !fs::is_directory(scans)) return out;
  const auto c = read_kitti_calib(calib);
  const Mat3 R = row_major3(kitti_key(c, calib, "R", 9));
  check_rotation(R, calib + ": key 'R'");
  const auto& T = kitti_key(c, calib, "T", 3);
  out.T_c1_lidar = Pose(Quat(orthonormalised(R)), Vec3(T[0], T[1], T[2]));
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(scans)) {
    if (e.path().extension() == ".txt") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& p : files) {
    LidarScan s;
    s.pair_name = p.stem().string();
    std::ifstream f(p);
    if (!f) throw DatasetError(p.string() + ": cannot open");
    std::string line;
    int n = 0;
    while (std::getline(f, line)) {
      ++n;
      if (line.empty()) continue;
      std::istringstream ss(line);
      double x, y, z, r;
      if (!(ss >> x >> y >> z >> r) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        throw DatasetError(p.string() + ":" + std::to_string(n) + ": expected 'x y z reflectance'");
      }
      s.points_lidar.emplace_back(x, y, z);
    }
    out.scans.push_back(std::move(s));
  }
  return out;
}

KittiRectification read_kitti_rectification(const std::string& dir) {
  KittiRectification r;
  const std::string calib = detail::join_path(dir, "calib/calib_cam_to_cam.txt");
  if (!fs::exists(calib)) return r;
  const auto c = read_kitti_calib(calib);
  for (const char* k : {"R_rect_00", "R_rect_01", "P_rect_00", "P_rect_01", "S_rect_00"}) {
    if (c.find(k) == c.end()) return r;
  }
  r.R_rect_00 = row_major3(kitti_key(c, calib, "R_rect_00", 9));
  r.R_rect_01 = row_major3(kitti_key(c, calib, "R_rect_01", 9));
  const auto& p0 = kitti_key(c, calib, "P_rect_00", 12);
  const auto& p1 = kitti_key(c, calib, "P_rect_01", 12);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j) {
      r.P_rect_00(i, j) = p0[size_t(4 * i + j)];
      r.P_rect_01(i, j) = p1[size_t(4 * i + j)];
    }
  const auto& S = kitti_key(c, calib, "S_rect_00", 2);
  r.width = int(std::lround(S[0]));
  r.height = int(std::lround(S[1]));
  r.available = true;
  return r;
}

}  // namespace flexstereo::dataset
