// `flexstereo realdata`: the depth stage on real unrectified stereo (KITTI raw, BoofCV) with figures,
// vertical disparity after rectification, and depth against Velodyne next to bare OpenCV.
#include "flexstereo/depth/realdata.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "flexstereo/imageio/image_io.hpp"
#include <spdlog/spdlog.h>
#include "opencv_camera.hpp"

namespace fs = std::filesystem;

namespace flexstereo::depth {
namespace {

double quantile(std::vector<float> v, double q) {
  if (v.empty()) return NAN;
  const size_t k = std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

void finish(VerticalDisparity& vd) {
  vd.median_px = quantile(vd.abs_dy_px, 0.5);
  vd.p90_px = quantile(vd.abs_dy_px, 0.9);
}

using detail::distortion_of;

cv::Matx33d K_of(const PinholeCamera& c) { return {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1}; }

/// Raw (distorted) pixels of camera-frame points with z > 0.
std::vector<cv::Point2f> project_raw(const PinholeCamera& c, const std::vector<cv::Point3f>& x_c) {
  std::vector<cv::Point2f> uv;
  if (x_c.empty()) return uv;
  const cv::Vec3d zero(0, 0, 0);
  if (c.has_distortion() && c.distortion_model == DistortionModel::kEquidistant) {
    cv::fisheye::projectPoints(x_c, uv, zero, zero, K_of(c), distortion_of(c));
  } else {
    cv::projectPoints(x_c, zero, zero, K_of(c), distortion_of(c), uv);
  }
  return uv;
}

struct Accumulator {
  explicit Accumulator(std::string m) : method(std::move(m)) {}
  std::string method;
  LidarScore s;
  std::vector<float> rel, signed_m;
  void add(bool covered, double z_est, double z_true) {
    ++s.n_points;
    if (!covered) return;
    ++s.n_covered;
    rel.push_back(float(std::abs(z_est - z_true) / z_true));
    signed_m.push_back(float(z_est - z_true));
  }
  MethodLidarResult result() const {
    MethodLidarResult r{method, s};
    r.score.coverage = s.n_points ? double(s.n_covered) / s.n_points : 0.0;
    r.score.median_rel_error = quantile(rel, 0.5);
    r.score.median_signed_error_m = quantile(signed_m, 0.5);
    return r;
  }
};

cv::Mat to_bgr(const cv::Mat& gray) {
  cv::Mat bgr;
  cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

cv::Mat scaled(const cv::Mat& im, int max_width) {
  if (im.cols <= max_width) return im;
  cv::Mat out;
  cv::resize(im, out, cv::Size(), double(max_width) / im.cols, double(max_width) / im.cols, cv::INTER_AREA);
  return out;
}

constexpr int kFigureMaxWidthPx = 1400;
constexpr int kEpipolarLineSpacingPx = 32;
// Colour scale of the depth figures: the 2nd..98th percentile of the best mode's depths.
constexpr double kFigureDepthLowQuantile = 0.02, kFigureDepthHighQuantile = 0.98;
// Lidar overlay classes of relative error.
constexpr double kGoodRelError = 0.05, kFairRelError = 0.10;

// Lucas-Kanade refinement of the feature matches (vertical disparity measurement).
constexpr int kLkWindowPx = 21;
constexpr int kLkIterations = 30;
constexpr double kLkEpsilonPx = 1e-3;
constexpr double kMaxForwardBackwardPx = 0.1;

// Fastest zlib level: the figures are rewritten on every run and only looked at.
constexpr int kFigurePngCompression = 1;

void write_png(const std::string& path, const cv::Mat& im, std::vector<std::string>& written) {
  imageio::write_png(path, im, kFigurePngCompression);  // ImageError names the file
  written.push_back(path);
}

cv::Mat side_by_side(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat out;
  cv::hconcat(a, b, out);
  return out;
}

cv::Mat with_epipolar_lines(const cv::Mat& bgr) {
  cv::Mat out = bgr.clone();
  for (int v = kEpipolarLineSpacingPx / 2; v < out.rows; v += kEpipolarLineSpacingPx) {
    cv::line(out, {0, v}, {out.cols - 1, v}, cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
  }
  return out;
}

void label(cv::Mat& im, const std::string& text) {
  cv::putText(im, text, {8, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 0, 0), 4, cv::LINE_AA);
  cv::putText(im, text, {8, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

cv::Mat labelled(cv::Mat im, const std::string& text) {
  label(im, text);
  return im;
}

}  // namespace

VerticalDisparity vertical_disparity(const cv::Mat& left, const cv::Mat& right, double ratio, double max_disparity_px) {
  VerticalDisparity vd;
  auto sift = cv::SIFT::create();
  std::vector<cv::KeyPoint> kl, kr;
  cv::Mat dl, dr;
  sift->detectAndCompute(left, cv::noArray(), kl, dl);
  sift->detectAndCompute(right, cv::noArray(), kr, dr);
  if (kl.empty() || kr.empty()) return vd;
  cv::BFMatcher bf(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  bf.knnMatch(dl, dr, knn, 2);
  std::vector<cv::Point2f> pl, pr;
  for (const auto& m : knn) {
    if (m.size() < 2 || m[0].distance >= ratio * m[1].distance) continue;
    const cv::Point2f& a = kl[m[0].queryIdx].pt;
    const cv::Point2f& b = kr[m[0].trainIdx].pt;
    const double dx = a.x - b.x;
    if (dx < 0.0 || dx > max_disparity_px) continue;
    pl.push_back(a);
    pr.push_back(b);
  }
  if (pl.empty()) return vd;
  // SIFT positions are blob centres found independently in each image (~0.5 px apart even for a
  // perfect pair): align a patch around each left point in the right image with Lucas-Kanade, started
  // at the SIFT match, and keep it only if tracking back lands on the left point.
  const cv::TermCriteria lk_stop(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, kLkIterations, kLkEpsilonPx);
  std::vector<cv::Point2f> back = pl;
  std::vector<uchar> ok_fwd, ok_back;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(left, right, pl, pr, ok_fwd, err, cv::Size(kLkWindowPx, kLkWindowPx), 0, lk_stop,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  cv::calcOpticalFlowPyrLK(right, left, pr, back, ok_back, err, cv::Size(kLkWindowPx, kLkWindowPx), 0, lk_stop,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  for (size_t i = 0; i < pl.size(); ++i) {
    if (!ok_fwd[i] || !ok_back[i] || cv::norm(back[i] - pl[i]) > kMaxForwardBackwardPx) continue;
    vd.abs_dy_px.push_back(std::abs(pl[i].y - pr[i].y));
    vd.dy_px.push_back(pr[i].y - pl[i].y);
    vd.left_px.push_back(pl[i]);
    vd.dx_px.push_back(pl[i].x - pr[i].x);
  }
  finish(vd);
  return vd;
}

std::vector<BareMatcher> bare_opencv_matchers(int num_disparities) {
  // OpenCV samples/cpp/stereo_match.cpp defaults.
  constexpr int kSgbmBlock = 5, kBmBlock = 15, kChannels = 1;
  auto sgbm = cv::StereoSGBM::create(0, num_disparities, kSgbmBlock, 8 * kChannels * kSgbmBlock * kSgbmBlock,
                                     32 * kChannels * kSgbmBlock * kSgbmBlock, 1, 63, 10, 100, 32,
                                     cv::StereoSGBM::MODE_SGBM);
  auto bm = cv::StereoBM::create(num_disparities, kBmBlock);
  bm->setPreFilterCap(31);
  bm->setTextureThreshold(10);
  bm->setUniquenessRatio(15);
  bm->setSpeckleWindowSize(100);
  bm->setSpeckleRange(32);
  bm->setDisp12MaxDiff(1);
  return {{"sgbm", sgbm}, {"bm", bm}};
}

SequenceResult evaluate_real_sequence(const std::string& dir, const RealDataOptions& o) {
  const dataset::RealStereoSequence seq = dataset::RealStereoSequence::open(dir);
  const dataset::RealLidar lidar = dataset::read_kitti_velodyne(dir);
  const StereoRig rig = dataset::to_stereo_rig(seq);
  if (o.best_mode.rectify_alpha != o.default_mode.rectify_alpha) {
    throw std::invalid_argument("realdata: the best and default modes must rectify alike (rectify_alpha)");
  }
  StereoDepth best(rig, o.best_mode), deflt(rig, o.default_mode);
  const int num_disp = o.best_mode.matcher.num_disparities;
  const auto bare = bare_opencv_matchers(num_disp);

  SequenceResult r;
  r.name = seq.name;
  r.n_pairs = seq.pairs.size();
  LidarDisparityOptions ldo;
  ldo.min_range_m = o.lidar_min_range_m;
  ldo.max_range_m = o.lidar_max_range_m;
  LidarDisparityAccumulator disparity_vs_lidar(ldo);
  std::vector<Accumulator> acc{Accumulator("flexstereo best"), Accumulator("flexstereo default")};
  for (const auto& b : bare) acc.emplace_back("bare " + b.name);

  int fig = o.figure_pair;
  if (fig < 0) {
    fig = 0;
    for (size_t i = 0; i < seq.pairs.size(); ++i) {
      const bool scanned = std::any_of(lidar.scans.begin(), lidar.scans.end(),
                                       [&](const dataset::LidarScan& s) { return s.pair_name == seq.pairs[i].name; });
      if (scanned) {
        fig = int(i);
        break;
      }
    }
  }
  fig = std::min(fig, int(seq.pairs.size()) - 1);

  // KITTI's official rectification of the same raw images, as a reference for the vertical residual.
  const dataset::KittiRectification official = dataset::read_kitti_rectification(dir);
  cv::Mat om1x, om1y, om2x, om2y;
  if (official.available) {
    auto init = [&](const PinholeCamera& c, const Mat3& R, const Eigen::Matrix<double, 3, 4>& P, cv::Mat& mx,
                    cv::Mat& my) {
      cv::Matx33d Rc, Pc;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          Rc(a, b) = R(a, b);
          Pc(a, b) = P(a, b);
        }
      cv::initUndistortRectifyMap(K_of(c), distortion_of(c), Rc, Pc, cv::Size(official.width, official.height),
                                  CV_16SC2, mx, my);
    };
    init(seq.cam1, official.R_rect_00, official.P_rect_00, om1x, om1y);
    init(seq.cam2, official.R_rect_01, official.P_rect_01, om2x, om2y);
    r.f_official_px = official.P_rect_00(0, 0);
  }
  double sum_best_valid = 0.0, sum_def_valid = 0.0;
  r.n_pairs = 0;
  for (size_t i = 0; i < seq.pairs.size(); ++i) {
    const auto& pair = seq.pairs[i];
    const auto scan = std::find_if(lidar.scans.begin(), lidar.scans.end(),
                                   [&](const dataset::LidarScan& s) { return s.pair_name == pair.name; });
    if (i % size_t(std::max(1, o.pair_stride)) != 0 && scan == lidar.scans.end() && int(i) != fig) continue;
    ++r.n_pairs;
    const DepthFrame fb = best.process(pair.left, pair.right, seq.T_c1_c2);
    if (!fb.ok()) throw std::runtime_error("realdata: " + seq.name + "/" + pair.name + ": " + fb.message);
    const cv::Mat rect_l = best.rectified_left().clone(), rect_r = best.rectified_right().clone();
    const DepthFrame fd = deflt.process(pair.left, pair.right, seq.T_c1_c2);
    if (!fd.ok()) throw std::runtime_error("realdata: " + seq.name + "/" + pair.name + ": " + fd.message);
    sum_best_valid += cv::countNonZero(fb.depth_m == fb.depth_m) / double(fb.depth_m.total());
    sum_def_valid += cv::countNonZero(fd.depth_m == fd.depth_m) / double(fd.depth_m.total());

    VerticalDisparity vr = vertical_disparity(rect_l, rect_r, o.match_ratio, num_disp);
    r.per_pair_median_dy_px.emplace_back(pair.name, vr.median_px);
    r.rectified.abs_dy_px.insert(r.rectified.abs_dy_px.end(), vr.abs_dy_px.begin(), vr.abs_dy_px.end());
    r.rectified.dy_px.insert(r.rectified.dy_px.end(), vr.dy_px.begin(), vr.dy_px.end());
    r.rectified.left_px.insert(r.rectified.left_px.end(), vr.left_px.begin(), vr.left_px.end());
    r.rectified.dx_px.insert(r.rectified.dx_px.end(), vr.dx_px.begin(), vr.dx_px.end());
    r.f_rect_px = best.P1()(0, 0);
    if (official.available) {
      cv::Mat ol, orr;
      cv::remap(pair.left, ol, om1x, om1y, cv::INTER_LINEAR);
      cv::remap(pair.right, orr, om2x, om2y, cv::INTER_LINEAR);
      const VerticalDisparity vo = vertical_disparity(ol, orr, o.match_ratio, num_disp);
      r.official.abs_dy_px.insert(r.official.abs_dy_px.end(), vo.abs_dy_px.begin(), vo.abs_dy_px.end());
      r.official.dy_px.insert(r.official.dy_px.end(), vo.dy_px.begin(), vo.dy_px.end());
    }
    const VerticalDisparity vraw = vertical_disparity(pair.left, pair.right, o.match_ratio, num_disp);
    r.raw.abs_dy_px.insert(r.raw.abs_dy_px.end(), vraw.abs_dy_px.begin(), vraw.abs_dy_px.end());

    cv::Mat overlay;
    if (scan != lidar.scans.end()) {
      ++r.n_lidar_scans;
      std::vector<cv::Mat> bare_disp;
      for (const auto& b : bare) {
        cv::Mat d16;
        b.matcher->compute(rect_l, rect_r, d16);
        bare_disp.push_back(d16);
      }
      const cv::Matx33d R1 = best.R1();
      const cv::Matx34d P1 = best.P1();
      const double f = P1(0, 0), baseline = seq.T_c1_c2.p.norm();
      std::vector<Vec3> scan_c1;
      for (const Vec3& p : scan->points_lidar) scan_c1.push_back(lidar.T_c1_lidar.transform(p));
      disparity_vs_lidar.add(fb.disparity_px, R1, P1, baseline, scan_c1);
      std::vector<cv::Point3f> x_c1;
      std::vector<cv::Vec3d> x_rect;
      std::vector<cv::Point2f> uv_rect;
      for (const Vec3& x : scan_c1) {
        if (!(x.z() >= o.lidar_min_range_m && x.z() <= o.lidar_max_range_m)) continue;
        const cv::Vec3d xr = R1 * cv::Vec3d(x.x(), x.y(), x.z());
        const cv::Point2f ur(float(f * xr[0] / xr[2] + P1(0, 2)), float(P1(1, 1) * xr[1] / xr[2] + P1(1, 2)));
        if (!(ur.x >= 0 && ur.y >= 0 && ur.x <= rect_l.cols - 1 && ur.y <= rect_l.rows - 1)) continue;
        x_c1.emplace_back(float(x.x()), float(x.y()), float(x.z()));
        x_rect.push_back(xr);
        uv_rect.push_back(ur);
      }
      const std::vector<cv::Point2f> uv_raw = project_raw(seq.cam1, x_c1);
      if (int(i) == fig) overlay = to_bgr(pair.left);
      for (size_t k = 0; k < x_c1.size(); ++k) {
        const int ur = int(std::lround(uv_raw[k].x)), vr = int(std::lround(uv_raw[k].y));
        if (ur < 0 || vr < 0 || ur >= pair.left.cols || vr >= pair.left.rows) continue;
        const double z = x_c1[k].z;
        const float zb = fb.depth_m.at<float>(vr, ur), zd = fd.depth_m.at<float>(vr, ur);
        acc[0].add(std::isfinite(zb), zb, z);
        acc[1].add(std::isfinite(zd), zd, z);
        const int uq = int(std::lround(uv_rect[k].x)), vq = int(std::lround(uv_rect[k].y));
        for (size_t b = 0; b < bare.size(); ++b) {
          const int16_t d16 = bare_disp[b].at<int16_t>(vq, uq);
          const bool ok = d16 > 0;
          acc[2 + b].add(ok, ok ? f * baseline * 16.0 / d16 : 0.0, x_rect[k][2]);
        }
        if (!overlay.empty()) {
          const double e = std::isfinite(zb) ? std::abs(zb - z) / z : -1.0;
          const cv::Scalar c = e < 0 ? cv::Scalar(255, 0, 0)
                               : e < kGoodRelError ? cv::Scalar(0, 200, 0)
                               : e < kFairRelError ? cv::Scalar(0, 220, 255)
                                                   : cv::Scalar(0, 0, 255);
          cv::circle(overlay, {ur, vr}, 1, c, cv::FILLED);
        }
      }
    }

    if (!o.figures_dir.empty() && int(i) == fig) {
      const std::string base = (fs::path(o.figures_dir) / ("real-" + seq.name)).string();
      cv::Mat raw = side_by_side(labelled(to_bgr(pair.left), "raw left " + pair.name),
                                 labelled(to_bgr(pair.right), "raw right"));
      cv::Mat rect = side_by_side(labelled(with_epipolar_lines(to_bgr(rect_l)), "rectified left (own calibration)"),
                                  labelled(with_epipolar_lines(to_bgr(rect_r)), "rectified right"));
      cv::Mat both;
      cv::vconcat(with_epipolar_lines(raw), rect, both);
      write_png(base + "-rectified.png", scaled(both, kFigureMaxWidthPx), r.figures);

      std::vector<float> zs;
      for (int v = 0; v < fb.depth_m.rows; ++v)
        for (int u = 0; u < fb.depth_m.cols; ++u)
          if (std::isfinite(fb.depth_m.at<float>(v, u))) zs.push_back(fb.depth_m.at<float>(v, u));
      const double lo = std::max(1e-3, quantile(zs, kFigureDepthLowQuantile));
      const double hi = std::max(lo * 2.0, quantile(zs, kFigureDepthHighQuantile));
      char range[96];
      std::snprintf(range, sizeof range, " (%.1f..%.0f m, inverse depth, black = none)", lo, hi);
      cv::Mat depth;
      cv::vconcat(std::vector<cv::Mat>{labelled(to_bgr(pair.left), "raw left " + pair.name),
                                       labelled(colorize_depth(fb.depth_m, lo, hi), "flexstereo best mode" + std::string(range)),
                                       labelled(colorize_depth(fd.depth_m, lo, hi), "flexstereo default mode")},
                  depth);
      write_png(base + "-depth.png", scaled(depth, kFigureMaxWidthPx), r.figures);
      if (!overlay.empty()) {
        label(overlay, "Velodyne 5-40 m vs best mode: green <5 %, yellow <10 %, red >=10 %, blue no depth");
        write_png(base + "-lidar.png", scaled(overlay, kFigureMaxWidthPx), r.figures);
      }
    }
  }
  finish(r.rectified);
  r.rectified_pan = vertical_disparity_pan(r.rectified.left_px, r.rectified.dy_px, r.rectified.dx_px, best.P1());
  finish(r.raw);
  finish(r.official);
  r.best_valid_fraction = r.n_pairs ? sum_best_valid / r.n_pairs : 0.0;
  r.default_valid_fraction = r.n_pairs ? sum_def_valid / r.n_pairs : 0.0;
  if (r.n_lidar_scans > 0) {
    for (const auto& a : acc) r.lidar.push_back(a.result());
    r.lidar_disparity = disparity_vs_lidar.result();
  }
  return r;
}

// ---- CLI --------------------------------------------------------------------------------------------
}  // namespace flexstereo::depth
