// Middlebury scoring: the depth stage against ground-truth disparity, next to bare OpenCV.
#include "flexstereo/depth/middlebury.hpp"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "flexstereo/imageio/image_io.hpp"

namespace flexstereo::depth {
namespace {

cv::Mat read_gray(const std::string& path) {
  if (!std::filesystem::exists(path)) throw std::runtime_error("Middlebury: missing file " + path);
  try {
    return imageio::read_image(path, imageio::ReadMode::kGrayscale);
  } catch (const imageio::ImageError& e) {
    throw std::runtime_error(std::string("Middlebury: ") + e.what());
  }
}

}  // namespace

DisparityScore score_disparity(const cv::Mat& disparity_px, const cv::Mat& gt_px, float min_valid_px,
                               double bad_threshold_px) {
  if (disparity_px.type() != CV_32FC1 || gt_px.type() != CV_32FC1 || disparity_px.size() != gt_px.size()) {
    throw std::invalid_argument("score_disparity: need two CV_32FC1 images of the same size");
  }
  DisparityScore s;
  for (int v = 0; v < gt_px.rows; ++v) {
    const float* d = disparity_px.ptr<float>(v);
    const float* g = gt_px.ptr<float>(v);
    for (int u = 0; u < gt_px.cols; ++u) {
      if (!(g[u] > 0.f)) continue;
      ++s.n_gt;
      if (!(d[u] >= min_valid_px)) continue;  // NaN-safe
      ++s.n_valid;
      s.n_bad += std::abs(d[u] - g[u]) > bad_threshold_px;
    }
  }
  if (s.n_gt) {
    s.density = double(s.n_valid) / s.n_gt;
    s.bad_rate_all = double(s.n_bad + s.n_gt - s.n_valid) / s.n_gt;
  }
  if (s.n_valid) s.bad_rate = double(s.n_bad) / s.n_valid;
  return s;
}

DepthOptions middlebury_default_options() {
  DepthOptions o;
  o.matcher.num_disparities = 64;
  return o;
}

MiddleburyResult evaluate_middlebury_scene(const std::string& scene_dir, const DepthOptions& options,
                                           double bad_threshold_px) {
  const cv::Mat left = read_gray(scene_dir + "/im2.png");
  const cv::Mat right = read_gray(scene_dir + "/im6.png");
  const cv::Mat gt8 = read_gray(scene_dir + "/disp2.pgm");
  if (left.size() != right.size() || left.size() != gt8.size()) {
    throw std::runtime_error("Middlebury: image sizes differ in " + scene_dir);
  }
  cv::Mat gt;
  gt8.convertTo(gt, CV_32F, 0.25);  // stored ×4, 0 = unknown

  // An already rectified pair: same intrinsics, pure x translation. The metric scale is arbitrary
  // (Middlebury gives no f, b), it only has to round-trip through z = f·b/d.
  StereoRig rig;
  rig.cam1.width = rig.cam2.width = left.cols;
  rig.cam1.height = rig.cam2.height = left.rows;
  rig.cam1.fx = rig.cam1.fy = rig.cam2.fx = rig.cam2.fy = 1000.0;
  rig.cam1.cx = rig.cam2.cx = 0.5 * (left.cols - 1);
  rig.cam1.cy = rig.cam2.cy = 0.5 * (left.rows - 1);
  const Pose T_c1_c2(Quat::Identity(), Vec3(0.16, 0.0, 0.0));

  DepthOptions o = options;
  o.output_disparity = true;
  StereoDepth stage(rig, o);
  const DepthFrame f = stage.process(left, right, T_c1_c2);
  if (!f.ok()) throw std::runtime_error("Middlebury: depth stage failed on " + scene_dir + ": " + f.message);

  cv::Mat bare16, bare;
  create_matcher(o.matcher)->compute(left, right, bare16);
  bare16.convertTo(bare, CV_32F, 1.0 / 16.0);

  MiddleburyResult r;
  r.scene = std::filesystem::path(scene_dir).filename().string();
  const float min_valid = std::max(1.f / 16.f, float(o.matcher.min_disparity));
  r.ours = score_disparity(f.disparity_px, gt, min_valid, bad_threshold_px);
  r.bare = score_disparity(bare, gt, min_valid, bad_threshold_px);
  // The metric output agrees with the disparity it came from (identity rectification here).
  const double fb = f.disparity_info.f * f.disparity_info.t;
  for (int v = 0; v < left.rows; ++v) {
    for (int u = 0; u < left.cols; ++u) {
      const float z = f.depth_m.at<float>(v, u);
      if (std::isfinite(z)) {
        r.depth_disparity_consistency_px =
            std::max(r.depth_disparity_consistency_px, std::abs(fb / z - f.disparity_px.at<float>(v, u)));
      }
    }
  }
  return r;
}

}  // namespace flexstereo::depth
