// Rendering agrees with the true geometry: depth vs known scene points, exact surface back-projection,
// left/right consistency with the true relative pose (epipolar geometry and photometric agreement).
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "flexstereo/sim/renderer.hpp"
#include "flexstereo/sim/scene.hpp"
#include "flexstereo/sim/simulator.hpp"

using namespace flexstereo;
using namespace flexstereo::sim;

namespace {

struct Fixture {
  SimOptions o;
  std::unique_ptr<FlightSimulator> sim;
  Truth truth;
  Fixture(double t_s) {
    o.duration_s = t_s + 0.1;
    sim = std::make_unique<FlightSimulator>(o);
    SimEvent e;
    while (sim->next(e)) {
      if (e.has_frame && std::abs(1e-9 * double(e.t_ns) - t_s) < 1e-6) truth = e.truth;
    }
  }
};

}  // namespace

TEST(Render, DepthAgreesWithProjectedTerrainPoints) {
  Fixture f(3.0);
  const Scene& scene = f.sim->scene();
  Renderer r(scene, f.o.camera);
  const PinholeCamera& cam = f.sim->rig().cam1;
  cv::Mat img, depth, ids;
  r.render(cam, f.truth.T_w_c1, 1, img, &depth, &ids);
  ASSERT_EQ(depth.type(), CV_32FC1);
  const Pose T_c_w = f.truth.T_w_c1.inverse();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-400.0, 400.0);
  int visible = 0, agree = 0, behind = 0;
  for (int k = 0; k < 4000; ++k) {
    const Vec3 c = f.truth.T_w_c1.p;
    const double x = c.x() + U(rng), y = c.y() + U(rng);
    const Vec3 X_w(x, y, scene.terrain_mesh_height(x, y));
    const Vec3 X_c = T_c_w.transform(X_w);
    Eigen::Vector2d uv;
    if (!cam.project(X_c, uv)) continue;
    const int u = int(std::floor(uv.x())), v = int(std::floor(uv.y()));
    if (u < 1 || v < 1 || u >= cam.width - 2 || v >= cam.height - 2) continue;
    // Points hidden behind objects are not comparable: keep those whose pixels show terrain.
    bool terrain = true;
    for (int dv = 0; dv < 2; ++dv) {
      for (int du = 0; du < 2; ++du) {
        const int id = ids.at<int>(v + dv, u + du);
        terrain &= id >= 0 && scene.triangles()[id].material == Material::kTerrain;
      }
    }
    if (!terrain) continue;
    ++visible;
    // 1/z is affine in the image on a plane: interpolate it bilinearly at the projected point.
    const double fu = uv.x() - u, fv = uv.y() - v;
    const double iz = (1 - fv) * ((1 - fu) / depth.at<float>(v, u) + fu / depth.at<float>(v, u + 1)) +
                      fv * ((1 - fu) / depth.at<float>(v + 1, u) + fu / depth.at<float>(v + 1, u + 1));
    const double z = 1.0 / iz;
    ASSERT_TRUE(std::isfinite(z)) << "terrain point rendered as sky at " << u << "," << v;
    // Never see through a surface; where unoccluded, the depths agree (sub-pixel slope only).
    if (z > X_c.z() * 1.01 + 0.05) ++behind;
    if (std::abs(z - X_c.z()) < 0.002 * X_c.z()) ++agree;
  }
  EXPECT_GT(visible, 300);
  EXPECT_EQ(behind, 0);
  EXPECT_GT(agree, 0.95 * visible);  // the rest: terrain hidden behind a hill, cell-diagonal edges
}

TEST(Render, EveryDepthPixelBackProjectsOntoItsTriangle) {
  Fixture f(2.0);
  Renderer r(f.sim->scene(), f.o.camera);
  const PinholeCamera& cam = f.sim->rig().cam1;
  cv::Mat img, depth, ids;
  r.render(cam, f.truth.T_w_c1, 1, img, &depth, &ids);
  const auto& tris = f.sim->scene().triangles();
  double worst = 0;
  int n = 0;
  for (int v = 0; v < cam.height; v += 7) {
    for (int u = 0; u < cam.width; u += 7) {
      const int id = ids.at<int>(v, u);
      if (id < 0) {
        EXPECT_TRUE(std::isnan(depth.at<float>(v, u)));
        continue;
      }
      const double z = depth.at<float>(v, u);
      const Vec3 X_w = f.truth.T_w_c1.transform(z * Vec3((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0));
      const Triangle& t = tris[id];
      const Vec3 a = t.v[0].cast<double>(), b = t.v[1].cast<double>(), c = t.v[2].cast<double>();
      const Vec3 nrm = (b - a).cross(c - a).normalized();
      worst = std::max(worst, std::abs(nrm.dot(X_w - a)) / z);
      ++n;
    }
  }
  EXPECT_GT(n, 3000);
  EXPECT_LT(worst, 1e-4);  // float depth storage
}

TEST(Render, LeftRightSatisfyTrueEpipolarGeometry) {
  Fixture f(4.0);
  const StereoFrame fr = f.sim->render(f.truth);
  ASSERT_EQ(fr.left.type(), CV_8UC1);
  ASSERT_EQ(fr.left.size(), cv::Size(720, 480));
  auto orb = cv::ORB::create(2000);
  std::vector<cv::KeyPoint> k1, k2;
  cv::Mat d1, d2;
  orb->detectAndCompute(fr.left, cv::noArray(), k1, d1);
  orb->detectAndCompute(fr.right, cv::noArray(), k2, d2);
  EXPECT_GT(k1.size(), 1000u) << "texture too poor for ORB";
  cv::BFMatcher bf(cv::NORM_HAMMING, true);
  std::vector<cv::DMatch> m;
  bf.match(d1, d2, m);
  // Fundamental matrix of the true relative pose: x2 = R x1 + t with T_c2_c1.
  const Pose T_c2_c1 = fr.truth.T_c1_c2.inverse();
  const Mat3 E = skew(T_c2_c1.p) * T_c2_c1.q.toRotationMatrix();
  const Mat3 K = f.sim->rig().cam1.K();
  const Mat3 F = K.inverse().transpose() * E * K.inverse();
  std::vector<double> dist;
  for (const auto& mm : m) {
    const Vec3 x1(k1[mm.queryIdx].pt.x, k1[mm.queryIdx].pt.y, 1.0), x2(k2[mm.trainIdx].pt.x, k2[mm.trainIdx].pt.y, 1.0);
    const Vec3 l = F * x1;
    dist.push_back(std::abs(x2.dot(l)) / std::hypot(l.x(), l.y()));
  }
  ASSERT_GT(dist.size(), 300u);
  std::sort(dist.begin(), dist.end());
  const double median = dist[dist.size() / 2];
  const double inlier_frac = double(std::lower_bound(dist.begin(), dist.end(), 1.0) - dist.begin()) / dist.size();
  EXPECT_LT(median, 0.7);
  EXPECT_GT(inlier_frac, 0.6);
}

TEST(Render, LeftDepthPredictsRightImage) {
  Fixture f(5.0);
  const StereoFrame fr = f.sim->render(f.truth);
  const PinholeCamera& cam = f.sim->rig().cam2;
  const Pose T_c2_c1 = fr.truth.T_c1_c2.inverse();
  int tested = 0, good = 0;
  const int r = 5;
  for (int v = 20; v < 460; v += 23) {
    for (int u = 20; u < 700; u += 23) {
      const float z = fr.depth.at<float>(v, u);
      if (!std::isfinite(z)) continue;
      const Vec3 X1 = double(z) * Vec3((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
      Eigen::Vector2d uv;
      if (!cam.project(T_c2_c1.transform(X1), uv)) continue;
      const int u2 = int(std::lround(uv.x())), v2 = int(std::lround(uv.y()));
      if (u2 < r || v2 < r || u2 >= cam.width - r || v2 >= cam.height - r) continue;
      const cv::Mat a = fr.left(cv::Rect(u - r, v - r, 2 * r + 1, 2 * r + 1));
      const cv::Mat b = fr.right(cv::Rect(u2 - r, v2 - r, 2 * r + 1, 2 * r + 1));
      cv::Mat ncc;
      cv::matchTemplate(a, b, ncc, cv::TM_CCOEFF_NORMED);
      ++tested;
      if (ncc.at<float>(0, 0) > 0.6) ++good;
    }
  }
  EXPECT_GT(tested, 200);
  EXPECT_GT(good, 0.7 * tested);  // the rest: occlusions, depth edges, weak texture
}

// A camera with lens distortion sees, at each raw pixel, the ray that the lens model assigns to it: its
// depth equals the ideal pinhole view's depth at the undistorted pixel.
TEST(Render, DistortedLensShowsEachRawPixelsRay) {
  Fixture f(3.0);
  Renderer r(f.sim->scene(), f.o.camera);
  const PinholeCamera pin = f.sim->rig().cam1;
  PinholeCamera lens = pin;
  lens.distortion_model = DistortionModel::kRadTan;
  lens.distortion = {-0.28, 0.07, 2e-4, -1e-4, 0.0};
  cv::Mat img_p, depth_p, img_d, depth_d;
  r.render(pin, f.truth.T_w_c1, 1, img_p, &depth_p);
  r.render(lens, f.truth.T_w_c1, 1, img_d, &depth_d);
  ASSERT_EQ(depth_d.size(), depth_p.size());
  std::vector<cv::Point2f> raw, ideal;
  for (int y = 4; y < pin.height - 4; y += 17)
    for (int x = 4; x < pin.width - 4; x += 17) raw.emplace_back(float(x), float(y));
  const cv::Matx33d K(pin.fx, 0, pin.cx, 0, pin.fy, pin.cy, 0, 0, 1);
  cv::undistortPoints(raw, ideal, K, lens.distortion, cv::noArray(), K);
  int compared = 0, agree = 0;
  for (size_t i = 0; i < raw.size(); ++i) {
    const int u = int(std::lround(ideal[i].x)), v = int(std::lround(ideal[i].y));
    if (u < 1 || v < 1 || u >= pin.width - 1 || v >= pin.height - 1) continue;
    const float z_ref = depth_p.at<float>(v, u), z = depth_d.at<float>(int(raw[i].y), int(raw[i].x));
    if (!std::isfinite(z_ref)) {
      agree += !std::isfinite(z);
      ++compared;
      continue;
    }
    ++compared;
    agree += std::abs(z - z_ref) < 0.02 * z_ref;  // nearest pixels on both sides: ~1 px apart at worst
  }
  ASSERT_GT(compared, 500);
  EXPECT_GT(double(agree) / compared, 0.9) << agree << " of " << compared;
  // The barrel lens shows more of the scene: its corners look outside the pinhole view.
  std::vector<cv::Point2f> corner = {{0.f, 0.f}}, corner_ideal;
  cv::undistortPoints(corner, corner_ideal, K, lens.distortion, cv::noArray(), K);
  EXPECT_LT(corner_ideal[0].x, -20.f);

  PinholeCamera folded = pin;
  folded.distortion_model = DistortionModel::kRadTan;
  folded.distortion = {-3.0, 0.0, 0.0, 0.0};
  EXPECT_THROW(r.render(folded, f.truth.T_w_c1, 1, img_d), std::invalid_argument);
}

// Per-camera gain and black level, and vignetting that darkens the corners against the centre.
TEST(Render, CameraGainOffsetAndVignetting) {
  Fixture f(3.0);
  CameraOptions c = f.o.camera;
  c.pixel_noise_sigma = 0.0;
  Renderer plain(f.sim->scene(), c);
  c.gain[1] = 1.3;
  c.offset_grey[1] = 8.0;
  Renderer sensor(f.sim->scene(), c);
  c.gain[1] = 1.0;
  c.offset_grey[1] = 0.0;
  c.vignetting = 0.4;
  Renderer vignetted(f.sim->scene(), c);
  const PinholeCamera& cam = f.sim->rig().cam1;
  cv::Mat ref, right, vig;
  plain.render(cam, f.truth.T_w_c1, 1, ref);
  sensor.render(cam, f.truth.T_w_c1, 1, right, nullptr, nullptr, 1);
  vignetted.render(cam, f.truth.T_w_c1, 1, vig);
  cv::Mat left_of_sensor;
  sensor.render(cam, f.truth.T_w_c1, 1, left_of_sensor, nullptr, nullptr, 0);
  EXPECT_EQ(cv::norm(left_of_sensor, ref, cv::NORM_INF), 0.0) << "the left camera keeps gain 1";
  double sum = 0;
  int n = 0;
  for (int y = 0; y < cam.height; y += 3)
    for (int x = 0; x < cam.width; x += 3) {
      const int a = ref.at<uchar>(y, x), b = right.at<uchar>(y, x);
      if (b >= 255 || a < 20) continue;  // saturated or too dark to measure a ratio
      sum += (b - 8.0) / a;
      ++n;
    }
  ASSERT_GT(n, 1000);
  EXPECT_NEAR(sum / n, 1.3, 0.02);
  const cv::Rect centre(cam.width / 2 - 20, cam.height / 2 - 20, 40, 40), corner(0, 0, 40, 40);
  EXPECT_NEAR(cv::mean(vig(centre))[0] / cv::mean(ref(centre))[0], 1.0, 0.01);
  EXPECT_LT(cv::mean(vig(corner))[0] / cv::mean(ref(corner))[0], 0.7);
}

// Motion blur: a camera turning about its y axis during the exposure sweeps the image sideways by
// f·ω·τ pixels, so in the image centre the blurred view is the stamp's view under a horizontal box of
// that length. Depth stays the stamp's; a zero exposure renders the instant, bit for bit.
TEST(Render, MotionBlurIsTheViewSweptOverTheExposure) {
  Fixture f(3.0);
  CameraOptions c = f.o.camera;
  c.pixel_noise_sigma = 0.0;
  Renderer r(f.sim->scene(), c);
  const PinholeCamera& cam = f.sim->rig().cam1;
  const double streak_px = 9.0;
  CameraMotion m;
  m.exposure_s = 0.01;
  m.omega_c = Vec3(0.0, streak_px / (cam.fx * m.exposure_s), 0.0);
  cv::Mat sharp, sharp_depth, blurred, blurred_depth, instant;
  r.render(cam, f.truth.T_w_c1, 1, sharp, &sharp_depth);
  r.render(cam, f.truth.T_w_c1, 1, blurred, &blurred_depth, nullptr, 0, &m);
  CameraMotion still = m;
  still.exposure_s = 0.0;
  r.render(cam, f.truth.T_w_c1, 1, instant, nullptr, nullptr, 0, &still);
  EXPECT_EQ(cv::norm(instant, sharp, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(blurred_depth, sharp_depth, cv::NORM_INF), 0.0) << "depth is the stamp's";
  const int n = r.blur_samples(cam, m, sharp_depth);
  EXPECT_EQ(n % 2, 1);
  EXPECT_GE(n, int(streak_px));

  cv::Mat boxed;
  cv::blur(sharp, boxed, cv::Size(int(streak_px), 1), cv::Point(-1, -1), cv::BORDER_REPLICATE);
  const cv::Rect centre(cam.width / 2 - 100, cam.height / 2 - 60, 200, 120);
  const double err_box = cv::norm(blurred(centre), boxed(centre), cv::NORM_L1) / centre.area();
  const double err_sharp = cv::norm(blurred(centre), sharp(centre), cv::NORM_L1) / centre.area();
  EXPECT_LT(err_box, 1.5) << "grey levels";
  EXPECT_LT(err_box, 0.25 * err_sharp) << "blur " << err_sharp;
}

// A camera on a turning rig: its own rate is the rig's in its frame, its centre moves with ω × p.
TEST(Render, CameraMotionFollowsTheRig) {
  const Pose T_w_i;  // identity
  Pose T_i_c;
  T_i_c.p = Vec3(0.0, 0.0, 1.0);
  T_i_c.q = exp_so3(Vec3(0.0, 0.0, M_PI / 2));
  const CameraMotion m = camera_motion(T_w_i, T_i_c, Vec3(1.0, 0.0, 0.0), Vec3(0.0, 0.2, 0.0), 0.005);
  EXPECT_NEAR((m.omega_c - Vec3(0.2, 0.0, 0.0)).norm(), 0.0, 1e-12);  // rig y is camera x
  // v_w = (1, 0, 0) + (0, 0.2, 0) × (0, 0, 1) = (1.2, 0, 0); in the camera frame: -y.
  EXPECT_NEAR((m.v_c - Vec3(0.0, -1.2, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_EQ(m.exposure_s, 0.005);
}

// A lake: flat water at the level of its centre, no object standing in it, and almost no texture in
// the image where the camera sees it (what makes the frames feature-poor), against textured land.
TEST(Render, LakeIsFlatFeaturelessWaterWithNothingInIt) {
  Fixture f(3.0);
  SceneOptions so = f.o.scene;
  const Vec3 c1 = f.truth.T_w_c1.p;
  so.lake_radius_m = 150.0;
  so.lake_center_m[0] = c1.x() + 90.0;  // ahead of the camera (the flight heads along +x)
  so.lake_center_m[1] = c1.y();
  const Scene lake = Scene::build(so, f.o.seed);
  const double level = lake.terrain_height(so.lake_center_m[0], so.lake_center_m[1]);
  int wet = 0;
  for (const Triangle& t : lake.triangles()) {
    const Eigen::Vector3f m = (t.v[0] + t.v[1] + t.v[2]) / 3.0f;
    const bool inside = lake.in_lake(m.x(), m.y(), 0.0);
    if (t.material == Material::kWater) {
      ++wet;
      for (const auto& v : t.v) EXPECT_NEAR(v.z(), level, 1e-3);
    } else if (t.material != Material::kTerrain && t.material != Material::kFarTerrain) {
      EXPECT_FALSE(inside) << "an object stands in the lake";
    }
  }
  EXPECT_GT(wet, 500);
  EXPECT_FALSE(f.sim->scene().in_lake(so.lake_center_m[0], so.lake_center_m[1], 0.0)) << "no lake by default";

  CameraOptions c = f.o.camera;
  c.pixel_noise_sigma = 0.0;
  Renderer r(lake, c);
  cv::Mat img, depth, ids;
  r.render(f.sim->rig().cam1, f.truth.T_w_c1, 1, img, &depth, &ids);
  cv::Mat water(img.size(), CV_8UC1, cv::Scalar(0)), land(img.size(), CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const int id = ids.at<int>(y, x);
      if (id < 0) continue;
      const Material m = lake.triangles()[id].material;
      if (m == Material::kWater) water.at<uchar>(y, x) = 255;
      if (m == Material::kTerrain) land.at<uchar>(y, x) = 255;
    }
  // Texture: mean absolute Laplacian away from the shore and from object edges.
  cv::Mat lap;
  cv::Laplacian(img, lap, CV_32F);
  lap = cv::abs(lap);
  cv::erode(water, water, cv::Mat::ones(7, 7, CV_8U));
  cv::erode(land, land, cv::Mat::ones(7, 7, CV_8U));
  ASSERT_GT(cv::countNonZero(water), 20000);
  ASSERT_GT(cv::countNonZero(land), 5000);
  const double tex_water = cv::mean(lap, water)[0], tex_land = cv::mean(lap, land)[0];
  EXPECT_LT(tex_water, 0.2 * tex_land) << "water " << tex_water << " land " << tex_land;
}
