#pragma once
// CPU renderer: z-buffered triangle rasterisation (perspective-correct 1/z, near-plane clipping,
// chunk frustum culling) into a visibility buffer, then one shading pass per visible pixel. The exact
// surface point of each pixel comes from intersecting its ray with the triangle's plane, so the depth
// map is exact (z along the optical axis). Textures are procedural and band-limited to the pixel
// footprint (octaves finer than the footprint fade to their mean; stripes and edges are box-filtered),
// which is the analytic equivalent of mip-mapping: no aliasing at any distance.
// A camera with lens distortion is rendered as an ideal pinhole view wide enough to cover every raw
// pixel's ray, then resampled through the lens (image bilinear, depth and ids nearest). The sensor then
// applies vignetting, the camera's gain and black level, and Gaussian noise (CameraOptions).
// Motion blur: a camera that moves during its exposure sees the mean of the views along its motion
// (rendered at sub-exposure poses, one per `motion_blur_samples_per_px` of the longest streak, odd so
// the middle one is the stamp's), before the sensor adds its noise; depth and ids are the stamp's.
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include <opencv2/core.hpp>

#include "flexstereo/common/camera.hpp"
#include "flexstereo/sim/options.hpp"
#include "flexstereo/sim/scene.hpp"

namespace flexstereo::sim {

/// A camera's motion during its exposure, in its own optical frame and constant over the exposure:
/// velocity v_c [m/s] of its centre and angular rate omega_c [rad/s]. The frame is stamped at the
/// middle of the exposure: the view at stamp + δ is T_w_c · (Exp(omega_c δ), v_c δ).
struct CameraMotion {
  Vec3 v_c = Vec3::Zero();
  Vec3 omega_c = Vec3::Zero();
  double exposure_s = 0.0;  // 0: an instant, no blur
};

class Renderer {
 public:
  /// The scene must outlive the renderer.
  Renderer(const Scene& scene, const CameraOptions& camera);
  /// Renders the view of camera `cam` at pose T_w_c (optical frame), through its lens distortion when it
  /// has one. `image` gets CV_8UC1; `depth` (optional) CV_32FC1 metres along z at each raw pixel, NaN for
  /// sky; `tri_ids` (optional) CV_32SC1 triangle index or -1. `camera` (0 left, 1 right) picks the gain
  /// and black level; `motion` (optional) blurs the image along the camera's motion in the exposure.
  /// Thread-safe (const): render several views concurrently. Throws std::invalid_argument for a
  /// distortion that cannot be inverted over the image.
  void render(const PinholeCamera& cam, const Pose& T_w_c, uint64_t noise_seed, cv::Mat& image,
              cv::Mat* depth = nullptr, cv::Mat* tri_ids = nullptr, int camera = 0,
              const CameraMotion* motion = nullptr) const;
  /// How many sub-exposure views `render` averages for this motion, given the stamp's depth of `cam`'s
  /// pixels (CV_32FC1, NaN = sky): odd, 1 without motion, at most `motion_blur_max_samples`.
  int blur_samples(const PinholeCamera& cam, const CameraMotion& motion, const cv::Mat& depth) const;

 private:
  /// Where each raw pixel of a distorted camera looks in an ideal pinhole canvas that covers them all.
  struct LensMap {
    PinholeCamera canvas;     // same focal length, larger image, no distortion
    cv::Mat map_x, map_y;     // CV_32FC1, raw image size: canvas pixel of each raw pixel
  };
  void render_pinhole(const PinholeCamera& cam, const Pose& T_w_c, cv::Mat& img_f, cv::Mat* depth, cv::Mat& ids) const;
  std::shared_ptr<const LensMap> lens_map(const PinholeCamera& cam) const;
  double shade(const Triangle& t, const Vec3& P, double footprint, const Vec3& dir) const;  // dir: the view ray
  double sky(const Vec3& dir_w) const;

  const Scene& scene_;
  CameraOptions o_;
  Vec3 sun_w_;
  mutable std::mutex lens_mutex_;
  mutable std::vector<std::pair<std::vector<double>, std::shared_ptr<const LensMap>>> lens_maps_;  // by camera
};

}  // namespace flexstereo::sim
