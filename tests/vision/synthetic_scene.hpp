#pragma once
// Test scenes for the vision stage until/besides the simulator: textured planes at known depths,
// rendered into both cameras of a StereoRig with cv::warpPerspective (exact plane homographies), so
// the true T_c1_c2 is known to machine precision.
#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/camera.hpp"

namespace flexstereo::vision::test {

/// Multi-octave noise plus random shapes: corners and blobs at every scale, like terrain seen from afar.
cv::Mat procedural_texture(int size, uint32_t seed);

struct TexturedPlane {
  Vec3 origin_c1;         // texel (0, 0) in camera-1 coordinates [m]
  Vec3 u_c1, v_c1;        // metres per texel along texture columns / rows
  bool infinite = false;  // background: texture repeats (mirrored) instead of ending
  cv::Rect roi;           // texture region shown (patches use disjoint regions: no repeated texture)
};

struct SyntheticScene {
  cv::Mat texture;          // background texture
  cv::Mat patch_texture;    // patches' texture, a 3x3 grid of disjoint regions
  std::vector<TexturedPlane> planes;  // rendered in order: put the background first
};

/// A background plane at `far_m` plus `num_planes` tilted patches at depths in [near_m, mid_m] inside the
/// view of camera 1.
SyntheticScene make_scene(const PinholeCamera& cam, uint32_t seed, int num_planes = 6 /* <= 9 */, double near_m = 40.0,
                          double mid_m = 200.0, double far_m = 600.0);

/// Renders the scene into a camera whose pose is T_c1_c (camera c in camera-1 coordinates), adding
/// Gaussian pixel noise of `noise_sigma` gray levels.
cv::Mat render(const SyntheticScene& scene, const PinholeCamera& cam, const Pose& T_c1_c, double noise_sigma,
               std::mt19937& rng);

/// The paper's rig and a prior with the paper's Table "gt" sigmas (+10 % variance).
StereoRig paper_rig();
BaselinePrior paper_prior(const StereoRig& rig);

/// A stereo pair of `scene` for rig pose T_i1_i2.
struct RenderedPair {
  cv::Mat left, right;
  Pose T_i1_i2, T_c1_c2;
};
RenderedPair render_pair(const SyntheticScene& scene, const StereoRig& rig, const Pose& T_i1_i2, double noise_sigma,
                         std::mt19937& rng);

}  // namespace flexstereo::vision::test
