#pragma once
// Test helper: a textured plane z = depth (in c1) seen by both cameras of a rig, rendered exactly by
// plane-induced homographies, so the true depth of every left pixel is known.
#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "flexstereo/common/camera.hpp"
#include "flexstereo/depth/stereo_depth.hpp"

namespace flexstereo::depth::test {

/// A depth map (NaN invalid) against a plane at truth_m: share valid, relative errors, non-positive depths.
struct DepthStats {
  double valid_fraction = 0, mean_rel_err = 0, max_rel_err = 0;
  int zeros_or_negative = 0;
};

inline DepthStats stats(const cv::Mat& depth, double truth_m) {
  DepthStats s;
  int n = 0;
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const float z = depth.at<float>(v, u);
      if (std::isnan(z)) continue;
      if (!(z > 0.f)) ++s.zeros_or_negative;
      const double e = std::abs(z - truth_m) / truth_m;
      s.mean_rel_err += e;
      s.max_rel_err = std::max(s.max_rel_err, e);
      ++n;
    }
  }
  s.valid_fraction = double(n) / double(depth.total());
  if (n) s.mean_rel_err /= n;
  return s;
}

/// Blurred random texture, in plane metres at `m_per_px`, centred on the c1 optical axis.
inline cv::Mat make_texture(int w, int h, uint64_t seed = 7) {
  cv::Mat noise(h, w, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat tex;
  cv::GaussianBlur(noise, tex, cv::Size(0, 0), 1.2);
  cv::normalize(tex, tex, 0, 255, cv::NORM_MINMAX);
  return tex;
}

/// Image of camera `cam` (pose T_c1_c: camera c in c1) of the plane through `origin` spanned by the unit
/// directions e1, e2 (c1 coordinates), textured by `tex` (its centre at `origin`, columns along e1).
inline cv::Mat render_plane_spanned(const cv::Mat& tex, double m_per_px, const Vec3& origin, const Vec3& e1,
                                    const Vec3& e2, const PinholeCamera& cam, const Pose& T_c1_c) {
  const Pose T_c_c1 = T_c1_c.inverse();
  const Mat3 R = T_c_c1.q.toRotationMatrix();
  Mat3 M;  // plane (a, b, 1) -> camera coordinates
  M.col(0) = R * e1;
  M.col(1) = R * e2;
  M.col(2) = R * origin + T_c_c1.p;
  Mat3 A;  // texture pixel -> plane metres
  A << m_per_px, 0, -0.5 * (tex.cols - 1) * m_per_px, 0, m_per_px, -0.5 * (tex.rows - 1) * m_per_px, 0, 0, 1;
  const Mat3 H = cam.K() * M * A;
  cv::Matx33d Hcv;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Hcv(r, c) = H(r, c);
  cv::Mat img;
  cv::warpPerspective(tex, img, Hcv, cv::Size(cam.width, cam.height), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  return img;
}

/// Image of camera `cam` (pose T_c1_c: camera c in c1) of the plane z_c1 = depth_m textured by `tex`.
inline cv::Mat render_plane(const cv::Mat& tex, double m_per_px, double depth_m, const PinholeCamera& cam,
                            const Pose& T_c1_c) {
  return render_plane_spanned(tex, m_per_px, Vec3(0, 0, depth_m), Vec3::UnitX(), Vec3::UnitY(), cam, T_c1_c);
}

/// A far textured plane at z_far with a near square patch at z_near in front of it (its pixels in
/// `near_mask` when given), as camera `cam` at T_c1_c sees them.
inline cv::Mat near_patch_scene(const PinholeCamera& cam, const Pose& T, double z_far, double z_near, cv::Mat* near_mask) {
  static const cv::Mat far_tex = make_texture(2400, 1800, 5);  // 0.01 m/px: covers the view at 16 m
  static const cv::Mat near_tex = make_texture(96, 96, 11);
  const cv::Mat white(near_tex.size(), CV_8UC1, cv::Scalar(255));
  cv::Mat img = render_plane(far_tex, 0.01, z_far, cam, T);
  const cv::Mat patch = render_plane(near_tex, 0.005, z_near, cam, T);
  const cv::Mat mask = render_plane(white, 0.005, z_near, cam, T) > 128;
  patch.copyTo(img, mask);
  if (near_mask) *near_mask = mask;
  return img;
}

/// Depth of a near patch's interior pixels: how many, how many within `close_rel` of z_near, and how
/// many placed more than 25 % too far (the error that hides an obstacle).
struct PatchScore {
  int n = 0, close = 0, too_far = 0;
};
inline PatchScore score_patch(const cv::Mat& depth, const cv::Mat& interior, double z_near, double close_rel) {
  PatchScore p;
  for (int v = 0; v < interior.rows; ++v) {
    for (int u = 0; u < interior.cols; ++u) {
      if (!interior.at<uint8_t>(v, u)) continue;
      ++p.n;
      const float z = depth.at<float>(v, u);
      if (std::isnan(z)) continue;
      p.close += std::abs(z - z_near) < close_rel * z_near;
      p.too_far += z > 1.25 * z_near;
    }
  }
  return p;
}

/// Matcher options for the small synthetic scenes (64 disparities, window 11, and stereo_image_proc's
/// texture and uniqueness: these scenes need density).
inline DepthOptions small_scene_options() {
  DepthOptions o;
  o.matcher.num_disparities = 64;
  o.matcher.block_size = 11;
  o.matcher.texture_threshold = 10;
  o.matcher.uniqueness_ratio = 15;
  return o;
}

inline PinholeCamera small_camera(int w = 320, int h = 240, double f = 400.0) {
  PinholeCamera c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = f;
  c.cx = 0.5 * (w - 1);
  c.cy = 0.5 * (h - 1);
  return c;
}

/// Two small_camera()s (the pose between them is the test's).
inline StereoRig small_rig() {
  StereoRig rig;
  rig.cam1 = rig.cam2 = small_camera();
  return rig;
}

}  // namespace flexstereo::depth::test
