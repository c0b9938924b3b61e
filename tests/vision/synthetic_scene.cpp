#include "synthetic_scene.hpp"

#include <cmath>
#include <map>
#include <mutex>

#include <opencv2/imgproc.hpp>

namespace flexstereo::vision::test {

cv::Mat procedural_texture(int size, uint32_t seed) {
  cv::RNG rng(seed);
  cv::Mat acc = cv::Mat::zeros(size, size, CV_32F);
  for (int cell = 2; cell <= 64; cell *= 2) {
    cv::Mat small(std::max(2, size / cell), std::max(2, size / cell), CV_32F), big;
    rng.fill(small, cv::RNG::UNIFORM, 0.0, 1.0);
    cv::resize(small, big, acc.size(), 0, 0, cv::INTER_CUBIC);
    acc += big * (cell / 64.0 + 0.25);
  }
  cv::Mat tex;
  cv::normalize(acc, tex, 20, 235, cv::NORM_MINMAX, CV_8U);
  for (int i = 0; i < size * size / 400; ++i) {  // sharp shapes give ORB corners
    const cv::Point c(rng.uniform(0, size), rng.uniform(0, size));
    const int r = rng.uniform(2, 12);
    const cv::Scalar g(rng.uniform(0, 256));
    if (i % 2) {
      cv::circle(tex, c, r, g, cv::FILLED, cv::LINE_AA);
    } else {
      cv::rectangle(tex, c, c + cv::Point(r, rng.uniform(2, 12)), g, cv::FILLED);
    }
  }
  return tex;
}

SyntheticScene make_scene(const PinholeCamera& cam, uint32_t seed, int num_planes, double near_m, double mid_m,
                          double far_m) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  SyntheticScene s;
  // Textures are slow to make: a few variants cached, geometry varies with every seed.
  static std::map<uint32_t, std::pair<cv::Mat, cv::Mat>> cache;
  static std::mutex mutex;
  {
    std::lock_guard<std::mutex> lock(mutex);
    auto& tex = cache[seed % 4];
    if (tex.first.empty()) tex = {procedural_texture(1024, seed % 4), procedural_texture(1020, seed % 4 + 7919)};
    s.texture = tex.first;
    s.patch_texture = tex.second;
  }
  num_planes = std::min(num_planes, 9);
  // Texels about 1.5 px wide where the plane is, so neither view aliases much.
  auto texel_at = [&](double depth) { return 1.5 * depth / cam.fx; };
  {
    TexturedPlane bg;
    const double t = texel_at(far_m);
    bg.u_c1 = Vec3(t, 0, 0);
    bg.v_c1 = Vec3(0, t, 0);
    bg.origin_c1 = Vec3(0, 0, far_m) - (300.0 + 400.0 * uni(rng)) * bg.u_c1 - (300.0 + 400.0 * uni(rng)) * bg.v_c1;
    bg.infinite = true;
    bg.roi = cv::Rect(0, 0, s.texture.cols, s.texture.rows);
    s.planes.push_back(bg);
  }
  for (int i = 0; i < num_planes; ++i) {
    const double depth = mid_m - (mid_m - near_m) * i / std::max(1, num_planes - 1);  // far to near
    const Eigen::Vector2d px(cam.width * (0.1 + 0.8 * uni(rng)), cam.height * (0.1 + 0.8 * uni(rng)));
    const Vec3 centre = cam.bearing(px) / cam.bearing(px).z() * depth;
    // Tilt the patch by up to ~35 deg about random axes: perspective, not just scaled copies.
    const Quat tilt = exp_so3(Vec3(uni(rng) - 0.5, uni(rng) - 0.5, 0.3 * (uni(rng) - 0.5)) * 1.2);
    const double t = texel_at(depth) * (0.5 + 0.5 * uni(rng));
    TexturedPlane p;
    const int side = 150 + static_cast<int>(150 * uni(rng));  // <= 300 of a 340-texel cell
    p.roi = cv::Rect(340 * (i % 3), 340 * (i / 3), side, side);
    p.u_c1 = tilt * Vec3(t, 0, 0);
    p.v_c1 = tilt * Vec3(0, t, 0);
    p.origin_c1 = centre - 0.5 * side * (p.u_c1 + p.v_c1);
    s.planes.push_back(p);
  }
  return s;
}

cv::Mat render(const SyntheticScene& scene, const PinholeCamera& cam, const Pose& T_c1_c, double noise_sigma,
               std::mt19937& rng) {
  const Pose T_c_c1 = T_c1_c.inverse();
  const Mat3 R = T_c_c1.q.toRotationMatrix();
  cv::Mat img(cam.height, cam.width, CV_8U, cv::Scalar(128));
  for (const TexturedPlane& p : scene.planes) {
    // Texel (a, b, 1) -> pixel: K [R u | R v | R o + t].
    Mat3 A;
    A.col(0) = R * p.u_c1;
    A.col(1) = R * p.v_c1;
    A.col(2) = R * p.origin_c1 + T_c_c1.p;
    const Mat3 H = cam.K() * A;
    cv::Mat Hcv(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Hcv.at<double>(r, c) = H(r, c);
    const cv::Mat src = (p.infinite ? scene.texture : scene.patch_texture)(p.roi);
    cv::warpPerspective(src, img, Hcv, img.size(), cv::INTER_LINEAR,
                        p.infinite ? cv::BORDER_REFLECT_101 : cv::BORDER_TRANSPARENT);
  }
  if (noise_sigma > 0.0) {
    cv::Mat noise(img.size(), CV_32F), f;
    cv::RNG cvrng(rng());
    cvrng.fill(noise, cv::RNG::NORMAL, 0.0, noise_sigma);
    img.convertTo(f, CV_32F);
    f += noise;
    f.convertTo(img, CV_8U);
  }
  return img;
}

StereoRig paper_rig() { return StereoRig::paper_default(); }

BaselinePrior paper_prior(const StereoRig& rig) {
  BaselinePrior p;
  p.T_mu = rig.T_i1_i2_nominal;
  const double deg = M_PI / 180.0, inflate = std::sqrt(1.1);
  p.sigma << 1.9 * deg, 7.1e-3 * deg, 1.3e-2 * deg, 0.27e-3, 3.0e-3, 50.5e-3;
  p.sigma *= inflate;
  p.variance_inflation = 1.1;
  return p;
}

RenderedPair render_pair(const SyntheticScene& scene, const StereoRig& rig, const Pose& T_i1_i2, double noise_sigma,
                         std::mt19937& rng) {
  RenderedPair out;
  out.T_i1_i2 = T_i1_i2;
  out.T_c1_c2 = rig.T_c1_c2(T_i1_i2);
  out.left = render(scene, rig.cam1, Pose::identity(), noise_sigma, rng);
  out.right = render(scene, rig.cam2, out.T_c1_c2, noise_sigma, rng);
  return out;
}

}  // namespace flexstereo::vision::test
