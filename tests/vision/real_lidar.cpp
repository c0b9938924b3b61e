#include "real_lidar.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "flexstereo/common/config.hpp"
#include "flexstereo/dataset/real_stereo.hpp"
#include "flexstereo/depth/lidar_disparity.hpp"
#include "flexstereo/depth/stereo_depth.hpp"

namespace flexstereo::vision::test {
namespace {

double median(std::vector<double> v) {
  const size_t k = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

cv::Matx33d to_cv(const Mat3& m) {
  cv::Matx33d c;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) c(a, b) = m(a, b);
  return c;
}

PinholeCamera rectified_camera(const Eigen::Matrix<double, 3, 4>& P, int width, int height) {
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = P(0, 0);
  c.fy = P(1, 1);
  c.cx = P(0, 2);
  c.cy = P(1, 2);
  return c;  // no distortion
}

}  // namespace

Pose median_estimate(const std::vector<PairOutcome>& v, const Pose& T_ref) {
  std::vector<double> rot[3], dir[3];
  for (const PairOutcome& o : v) {
    if (!o.has_solution) continue;
    const Vec3 e = log_so3(T_ref.q.conjugate() * o.q_est);
    for (int k = 0; k < 3; ++k) {
      rot[k].push_back(e(k));
      dir[k].push_back(o.t_dir_est(k));
    }
  }
  if (rot[0].empty()) return T_ref;
  const Vec3 e(median(rot[0]), median(rot[1]), median(rot[2]));
  const Vec3 t(median(dir[0]), median(dir[1]), median(dir[2]));
  return Pose(T_ref.q * exp_so3(e), t.normalized() * T_ref.p.norm());
}

RealSequence rectified_by_calibration(const RealSequence& raw, const std::string& kitti_dir) {
  const dataset::KittiRectification k = dataset::read_kitti_rectification(kitti_dir);
  if (!k.available) throw std::runtime_error(kitti_dir + ": no R_rect_0x / P_rect_0x to rectify with");
  RealSequence s;
  s.name = raw.name + " rectified by the calibration";
  s.cam1 = rectified_camera(k.P_rect_00, k.width, k.height);
  s.cam2 = rectified_camera(k.P_rect_01, k.width, k.height);
  // P_rect_01 = K_rect [I | -b e_x]: camera 2 sits at +b along the rectified x axis.
  s.T_c1_c2 = Pose(Quat::Identity(), Vec3(-k.P_rect_01(0, 3) / k.P_rect_01(0, 0), 0, 0));
  cv::Mat m1x, m1y, m2x, m2y;
  const cv::Size size(k.width, k.height);
  auto map = [&](const PinholeCamera& c, const Mat3& R, const PinholeCamera& rc, cv::Mat& mx, cv::Mat& my) {
    const cv::Matx33d K(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1), Kr(rc.fx, 0, rc.cx, 0, rc.fy, rc.cy, 0, 0, 1);
    cv::initUndistortRectifyMap(K, cv::Mat(c.distortion, true).reshape(1, 1), to_cv(R), Kr, size, CV_32FC1, mx, my);
  };
  map(raw.cam1, k.R_rect_00, s.cam1, m1x, m1y);
  map(raw.cam2, k.R_rect_01, s.cam2, m2x, m2y);
  for (const RealPair& p : raw.pairs) {
    RealPair r{p.name, {}, {}};
    cv::remap(p.left, r.left, m1x, m1y, cv::INTER_LINEAR);
    cv::remap(p.right, r.right, m2x, m2y, cv::INTER_LINEAR);
    s.pairs.push_back(std::move(r));
  }
  return s;
}

void report_lidar_disparity(const std::string& kitti_dir, const Pose& T_estimate, const std::string& depth_params) {
  const dataset::RealStereoSequence seq = dataset::RealStereoSequence::open(kitti_dir);
  const dataset::RealLidar lidar = dataset::read_kitti_velodyne(kitti_dir);
  if (lidar.scans.empty()) {
    std::printf("%s: no Velodyne scans, disparity against lidar skipped\n", kitti_dir.c_str());
    return;
  }
  const ConfigNode c = ConfigNode::load_file(depth_params);
  const depth::DepthOptions o = depth::DepthOptions::from_config(c);
  c.check_all_used();
  depth::StereoDepth stage(dataset::to_stereo_rig(seq), o);
  const depth::LidarDisparityOffset cal = depth::lidar_disparity_offset(stage, seq, lidar, seq.T_c1_c2);
  const depth::LidarDisparityOffset est = depth::lidar_disparity_offset(stage, seq, lidar, T_estimate);
  const Vec3 e = log_so3(seq.T_c1_c2.q.conjugate() * T_estimate.q) * (180.0 / M_PI);
  const Vec3 t = T_estimate.p.normalized(), tc = seq.T_c1_c2.p.normalized();
  std::printf("\n%s, %zu Velodyne scans (%s): the vision estimate is the calibration + (%+.3f %+.3f %+.3f) deg, "
              "direction (%.4f %.4f %+.4f) vs (%.4f %.4f %+.4f)\n",
              seq.name.c_str(), lidar.scans.size(), depth_params.c_str(), e.x(), e.y(), e.z(), t.x(), t.y(), t.z(),
              tc.x(), tc.y(), tc.z());
  depth::print_lidar_disparity_header(cal.f_px);
  depth::print_lidar_disparity("the calibration", cal);
  depth::print_lidar_disparity("the vision estimate (median)", est);
}

}  // namespace flexstereo::vision::test
