// StereoDepth on raw images of distorted lenses (radtan as KITTI's, equidistant): one remap undistorts and
// rectifies, and the depth on the raw left grid is metric; ignoring the lens makes it measurably worse.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <opencv2/calib3d.hpp>

#include "flexstereo/depth/stereo_depth.hpp"
#include "synthetic_scene.hpp"

namespace flexstereo::depth {
namespace {

/// The raw image a distorted camera sees, from the ideal pinhole image of the same camera.
cv::Mat distort_image(const cv::Mat& ideal, const PinholeCamera& cam) {
  std::vector<cv::Point2f> raw, und;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) raw.emplace_back(float(u), float(v));
  const cv::Matx33d K(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  const cv::Mat D(cam.distortion, true);
  if (cam.distortion_model == DistortionModel::kEquidistant) {
    cv::fisheye::undistortPoints(raw, und, K, D.reshape(1, 1), cv::noArray(), K);
  } else {
    cv::undistortPoints(raw, und, K, D.reshape(1, 1), cv::noArray(), K,
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-10));
  }
  cv::Mat mx(cam.height, cam.width, CV_32FC1), my(cam.height, cam.width, CV_32FC1);
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      mx.at<float>(v, u) = und[size_t(v) * cam.width + u].x;
      my.at<float>(v, u) = und[size_t(v) * cam.width + u].y;
    }
  cv::Mat out;
  cv::remap(ideal, out, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  return out;
}

DepthOptions options() {
  DepthOptions o;
  o.matcher.num_disparities = 64;
  o.matcher.block_size = 11;
  o.matcher.texture_threshold = 10;
  o.matcher.uniqueness_ratio = 15;
  o.output_point_cloud = true;
  return o;
}

void check_lens(DistortionModel model, const std::vector<double>& d1, const std::vector<double>& d2) {
  StereoRig rig;
  rig.cam1 = rig.cam2 = test::small_camera();
  rig.cam1.distortion_model = rig.cam2.distortion_model = model;
  rig.cam1.distortion = d1;
  rig.cam2.distortion = d2;
  const Pose T_c1_c2(exp_so3(Vec3(0.01, -0.05, 0.02)), Vec3(0.5, 0.02, -0.03));
  const double Z = 8.0;
  const cv::Mat tex = test::make_texture(1600, 1200);
  const cv::Mat left = distort_image(test::render_plane(tex, 0.005, Z, rig.cam1, Pose()), rig.cam1);
  const cv::Mat right = distort_image(test::render_plane(tex, 0.005, Z, rig.cam2, T_c1_c2), rig.cam2);
  StereoDepth stage(rig, options());
  const DepthFrame f = stage.process(left, right, T_c1_c2);
  ASSERT_TRUE(f.ok()) << f.message;
  const test::DepthStats r = test::stats(f.depth_m, Z);
  std::printf("%s: valid %.3f mean rel err %.4f\n", to_string(model), r.valid_fraction, r.mean_rel_err);
  EXPECT_GT(r.valid_fraction, 0.4);
  EXPECT_LT(r.mean_rel_err, 0.015);
  // Point cloud x/z is the undistorted ray of the raw pixel, not (u - cx)/fx.
  const int u = 20, v = 20;
  const float z = f.depth_m.at<float>(v, u);
  if (std::isfinite(z)) {
    std::vector<cv::Point2f> raw{{float(u), float(v)}}, n;
    const cv::Matx33d K(rig.cam1.fx, 0, rig.cam1.cx, 0, rig.cam1.fy, rig.cam1.cy, 0, 0, 1);
    if (model == DistortionModel::kEquidistant) {
      cv::fisheye::undistortPoints(raw, n, K, cv::Mat(d1, true).reshape(1, 1));
    } else {
      cv::undistortPoints(raw, n, K, cv::Mat(d1, true).reshape(1, 1));
    }
    EXPECT_NEAR(f.points_c1.at<cv::Vec3f>(v, u)[0] / z, n[0].x, 2e-3);
  }

  // The same raw images with the lens ignored: measurably worse depth (both lenses bend alike, so
  // matching still works on a fronto-parallel plane, but the rays are wrong: measured 2x the error).
  StereoRig ideal = rig;
  ideal.cam1.distortion_model = ideal.cam2.distortion_model = DistortionModel::kNone;
  ideal.cam1.distortion.clear();
  ideal.cam2.distortion.clear();
  StereoDepth naive(ideal, options());
  const test::DepthStats w = test::stats(naive.process(left, right, T_c1_c2).depth_m, Z);
  std::printf("%s ignored: valid %.3f mean rel err %.4f\n", to_string(model), w.valid_fraction, w.mean_rel_err);
  EXPECT_TRUE(w.valid_fraction < 0.7 * r.valid_fraction || w.mean_rel_err > 1.5 * r.mean_rel_err) << w.valid_fraction << " " << w.mean_rel_err;
}

}  // namespace

TEST(DistortedDepth, RadtanLensUndistortedAndRectifiedInOneRemap) {
  check_lens(DistortionModel::kRadTan, {-0.30, 0.12, 0.001, -0.0008, -0.02}, {-0.28, 0.10, -0.0005, 0.0007, -0.015});
}

TEST(DistortedDepth, EquidistantLensUndistortedAndRectifiedInOneRemap) {
  check_lens(DistortionModel::kEquidistant, {-0.05, 0.01, -0.002, 0.0005}, {-0.04, 0.008, -0.001, 0.0003});
}

}  // namespace flexstereo::depth
