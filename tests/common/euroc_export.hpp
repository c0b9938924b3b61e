#pragma once
// A flexstereo dataset re-written as a real EuRoC/ASL recording of a rig whose cameras share ONE IMU:
// rig 1's IMU is imu0 (the body frame), camera 0 keeps T_i1_c1 and camera 1 gets its calibrated
// extrinsic to that IMU, T_i1_i2_nominal · T_i2_c2. The wing still flexes, so the cameras' true
// relative pose is the source dataset's gt_T_c1_c2; the IMU says nothing of it. Images are copied as
// they are (raw, with the source's lens), so a simulated lens becomes the recording's distortion.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>

#include "flexstereo/dataset/dataset.hpp"
#include "flexstereo/imageio/image_io.hpp"

namespace flexstereo::test {

/// Fast zlib level, as the dataset writer uses: these are scratch copies.
inline constexpr int kPngCompression = 1;

inline void write_euroc_camera_yaml(const std::string& path, const PinholeCamera& cam, const Pose& T_B_S) {
  const Mat3 R = T_B_S.q.toRotationMatrix();
  std::ofstream f(path);
  f << std::setprecision(17) << "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int r = 0; r < 3; ++r) f << R(r, 0) << ", " << R(r, 1) << ", " << R(r, 2) << ", " << T_B_S.p(r) << ", ";
  f << "0.0, 0.0, 0.0, 1.0]\nrate_hz: 20\nresolution: [" << cam.width << ", " << cam.height << "]\n"
    << "camera_model: pinhole\nintrinsics: [" << cam.fx << ", " << cam.fy << ", " << cam.cx << ", " << cam.cy << "]\n"
    << "distortion_model: " << (cam.distortion_model == DistortionModel::kEquidistant ? "equidistant" : "radial-tangential")
    << "\ndistortion_coefficients: [";
  const std::vector<double> d = cam.distortion.empty() ? std::vector<double>(4, 0.0) : cam.distortion;
  for (size_t i = 0; i < d.size(); ++i) f << (i ? ", " : "") << d[i];
  f << "]\n";
}

inline void write_euroc_one_imu(const dataset::Dataset& src, const std::string& dir) {
  namespace fs = std::filesystem;
  const StereoRig& rig = src.rig();
  const Pose T_B_c[2] = {rig.T_i1_c1, rig.T_i1_i2_nominal * rig.T_i2_c2};
  const PinholeCamera* cams[2] = {&rig.cam1, &rig.cam2};
  for (int k = 0; k < 2; ++k) {
    const std::string cam = dir + "/mav0/cam" + std::to_string(k);
    fs::create_directories(cam + "/data");
    write_euroc_camera_yaml(cam + "/sensor.yaml", *cams[k], T_B_c[k]);
    std::ofstream csv(cam + "/data.csv");
    csv << "#timestamp [ns],filename\n";
    for (size_t i = 0; i < src.frames().size(); ++i) {
      const std::string name = std::to_string(src.frames()[i].t_ns) + ".png";
      csv << src.frames()[i].t_ns << ',' << name << '\n';
      imageio::write_png(cam + "/data/" + name, k == 0 ? src.load_left(i) : src.load_right(i), kPngCompression);
    }
  }
  fs::create_directories(dir + "/mav0/imu0");
  std::ofstream imu(dir + "/mav0/imu0/data.csv");
  imu << std::setprecision(17)
      << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y,w_RS_S_z,a_RS_S_x [m s^-2],a_RS_S_y,a_RS_S_z\n";
  for (const ImuSample& s : src.imu1()) {
    imu << s.t_ns << ',' << s.omega.x() << ',' << s.omega.y() << ',' << s.omega.z() << ',' << s.specific_force.x()
        << ',' << s.specific_force.y() << ',' << s.specific_force.z() << '\n';
  }
  fs::create_directories(dir + "/mav0/state_groundtruth_estimate0");
  std::ofstream gt(dir + "/mav0/state_groundtruth_estimate0/data.csv");
  gt << std::setprecision(17) << "#timestamp,p_x,p_y,p_z,q_w,q_x,q_y,q_z,v_x,v_y,v_z,bw_x,bw_y,bw_z,ba_x,ba_y,ba_z\n";
  for (const auto& sp : src.gt_T_w_i1()) {
    gt << sp.t_ns << ',' << sp.T.p.x() << ',' << sp.T.p.y() << ',' << sp.T.p.z() << ',' << sp.T.q.w() << ','
       << sp.T.q.x() << ',' << sp.T.q.y() << ',' << sp.T.q.z() << ",0,0,0,0,0,0,0,0,0\n";
  }
}

}  // namespace flexstereo::test
