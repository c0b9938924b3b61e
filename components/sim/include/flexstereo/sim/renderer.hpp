#pragma once
// CPU renderer: z-buffered triangle rasterisation (perspective-correct 1/z, near-plane clipping,
// chunk frustum culling) into a visibility buffer, then one shading pass per visible pixel. The exact
// surface point of each pixel comes from intersecting its ray with the triangle's plane, so the depth
// map is exact (z along the optical axis). Textures are procedural and band-limited to the pixel
// footprint (octaves finer than the footprint fade to their mean; stripes and edges are box-filtered),
// which is the analytic equivalent of mip-mapping: no aliasing at any distance.
#include <cstdint>
#include <opencv2/core.hpp>

#include "flexstereo/common/camera.hpp"
#include "flexstereo/sim/options.hpp"
#include "flexstereo/sim/scene.hpp"

namespace flexstereo::sim {

class Renderer {
 public:
  /// The scene must outlive the renderer.
  Renderer(const Scene& scene, const CameraOptions& camera);
  /// Renders the view of camera `cam` at pose T_w_c (optical frame). `image` gets CV_8UC1; `depth`
  /// (optional) CV_32FC1 metres along z, NaN for sky; `tri_ids` (optional) CV_32SC1 triangle index or -1.
  /// Thread-safe (const): render several views concurrently.
  void render(const PinholeCamera& cam, const Pose& T_w_c, uint64_t noise_seed, cv::Mat& image,
              cv::Mat* depth = nullptr, cv::Mat* tri_ids = nullptr) const;

 private:
  double shade(const Triangle& t, const Vec3& P, double footprint) const;
  double sky(const Vec3& dir_w) const;

  const Scene& scene_;
  CameraOptions o_;
  Vec3 sun_w_;
};

}  // namespace flexstereo::sim
