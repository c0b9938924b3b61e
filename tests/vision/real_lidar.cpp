#include "real_lidar.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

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

RowOffset rectified_row_offset(const RealSequence& rectified) {
  constexpr int kCorners = 2000, kLevels = 4, kWindowPx = 21;
  constexpr double kQuality = 0.01, kMinDistancePx = 8, kMaxForwardBackwardPx = 0.1, kMaxRowPx = 3.0;
  RowOffset out;
  std::vector<double> all;
  for (const RealPair& p : rectified.pairs) {
    std::vector<cv::Point2f> c1, c2, back;
    cv::goodFeaturesToTrack(p.left, c1, kCorners, kQuality, kMinDistancePx);
    if (c1.empty()) continue;
    std::vector<uchar> ok, ok_back;
    std::vector<float> err;
    const cv::Size win(kWindowPx, kWindowPx);
    cv::calcOpticalFlowPyrLK(p.left, p.right, c1, c2, ok, err, win, kLevels);
    back = c1;
    cv::calcOpticalFlowPyrLK(p.right, p.left, c2, back, ok_back, err, win, kLevels, cv::TermCriteria(), cv::OPTFLOW_USE_INITIAL_FLOW);
    std::vector<double> dv;
    for (size_t i = 0; i < c1.size(); ++i) {
      const double d = c2[i].y - c1[i].y;
      if (ok[i] && ok_back[i] && cv::norm(back[i] - c1[i]) <= kMaxForwardBackwardPx && std::abs(d) <= kMaxRowPx &&
          c2[i].x <= c1[i].x) {
        dv.push_back(d);
      }
    }
    if (dv.empty()) continue;
    all.insert(all.end(), dv.begin(), dv.end());
    out.pair_median_px.push_back(median(dv));
  }
  out.matches = static_cast<int>(all.size());
  if (all.empty()) return out;
  out.median_px = median(all);
  std::vector<double> pair_medians = out.pair_median_px;
  std::sort(pair_medians.begin(), pair_medians.end());
  out.pair_median_p10_px = pair_medians[pair_medians.size() / 10];
  out.pair_median_p90_px = pair_medians[(pair_medians.size() * 9) / 10];
  out.tilt_rad = std::atan(out.median_px / rectified.cam1.fy);
  return out;
}

Pose tilt_corrected_calibration(const RealSequence& raw, const std::string& kitti_dir, double tilt_rad) {
  const dataset::KittiRectification k = dataset::read_kitti_rectification(kitti_dir);
  if (!k.available) throw std::runtime_error(kitti_dir + ": no R_rect_0x to correct the tilt in");
  const Mat3 R = k.R_rect_00.transpose() * Eigen::AngleAxisd(tilt_rad, Vec3::UnitX()).toRotationMatrix() * k.R_rect_01;
  return Pose(Quat(R).normalized(), raw.T_c1_c2.p);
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
