#include "flexstereo/depth/stereo_depth.hpp"

#include <chrono>

#include <opencv2/imgproc.hpp>

namespace flexstereo::depth {

DepthFrame warm_up(const DepthOptions& options, cv::Size size, double* ms) {
  if (size.width < 2 || size.height < 2) throw std::invalid_argument("depth::warm_up: image size must be at least 2x2");
  const auto t0 = std::chrono::steady_clock::now();
  // The paper's rig without toe-in, its cameras scaled to `size` (same field of view), so the maps, the
  // matcher's buffers and every output have the sizes the real cameras will give them.
  StereoRig rig = StereoRig::paper_default(3.0, 0.0);
  const double sx = double(size.width) / rig.cam1.width, sy = double(size.height) / rig.cam1.height;
  for (PinholeCamera* c : {&rig.cam1, &rig.cam2}) {
    c->fx *= sx;
    c->fy *= sy;
    c->cx = 0.5 * (size.width - 1);
    c->cy = 0.5 * (size.height - 1);
    c->width = size.width;
    c->height = size.height;
  }
  // Smoothed noise, the right view shifted by a few pixels: every block has texture and a match, so the
  // speckle filter, the depth lookup and the obstacle summary all run as on a real pair.
  cv::Mat noise(size, CV_8UC1), left, right;
  cv::setRNGSeed(1);
  cv::randu(noise, 0, 256);
  cv::GaussianBlur(noise, left, cv::Size(3, 3), 0.0);
  const cv::Matx23d shift(1, 0, -8, 0, 1, 0);
  cv::warpAffine(left, right, shift, size, cv::INTER_NEAREST, cv::BORDER_REFLECT);
  StereoDepth stage(rig, options);
  DepthFrame frame;
  Pose T_c1_c2 = rig.T_c1_c2(rig.T_i1_i2_nominal);
  stage.process(left, right, T_c1_c2, frame);
  // A second pair a pixel of roll away: the maps' rebuild path, as on a flexing wing.
  T_c1_c2.q = T_c1_c2.q * Quat(Eigen::AngleAxisd(1.0 / rig.cam1.fx, Vec3::UnitZ()));
  stage.process(left, right, T_c1_c2, frame);
  if (ms) *ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return frame;
}

}  // namespace flexstereo::depth
