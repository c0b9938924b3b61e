// Distorted cameras: raw pixels undistort to the ideal pinhole's bearings (round trip through OpenCV's
// projection), and a distorted rendering of a synthetic pair gives the same pose as the undistorted one.
#include <gtest/gtest.h>

#include <cstdio>
#include <numeric>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "flexstereo/vision/derotation.hpp"
#include "flexstereo/vision/undistort.hpp"
#include "synthetic_scene.hpp"
#include "test_helpers.hpp"

namespace flexstereo::vision::test {
namespace {

PinholeCamera with_distortion(PinholeCamera c, DistortionModel m) {
  c.distortion_model = m;
  // Strong but realistic: KITTI-like barrel radtan (k1 k2 p1 p2 k3), a wide-angle equidistant lens.
  c.distortion = m == DistortionModel::kRadTan ? std::vector<double>{-0.37, 0.20, 2e-3, 1.4e-3, -0.07}
                                               : std::vector<double>{-0.02, 0.01, -0.005, 0.001};
  return c;
}

// The raw image a distorted camera sees: each raw pixel samples the ideal image at its undistorted point.
cv::Mat distort_image(const cv::Mat& ideal, const PinholeCamera& cam) {
  std::vector<cv::Point2f> px;
  for (int v = 0; v < ideal.rows; ++v)
    for (int u = 0; u < ideal.cols; ++u) px.emplace_back(static_cast<float>(u), static_cast<float>(v));
  const Bearings b = undistorted_bearings(cam, px);
  cv::Mat map_x(ideal.size(), CV_32F), map_y(ideal.size(), CV_32F);
  for (size_t i = 0; i < px.size(); ++i) {
    Eigen::Vector2d uv;
    cam.project(b[i], uv);  // ideal pinhole pixel
    map_x.at<float>(static_cast<int>(px[i].y), static_cast<int>(px[i].x)) = static_cast<float>(uv.x());
    map_y.at<float>(static_cast<int>(px[i].y), static_cast<int>(px[i].x)) = static_cast<float>(uv.y());
  }
  cv::Mat raw;
  // Rays outside the ideal view stay black, as a lens' unlit rim does. (A replicated border would draw
  // streaks no lens makes, which the vision stage's contrast equalisation turns into features.)
  cv::remap(ideal, raw, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return raw;
}

TEST(VisionDistortion, UndistortedBearingsInvertTheProjection) {
  const PinholeCamera ideal = paper_rig().cam1;
  for (DistortionModel m : {DistortionModel::kRadTan, DistortionModel::kEquidistant}) {
    const PinholeCamera cam = with_distortion(ideal, m);
    std::vector<cv::Point2f> px;
    Bearings truth;
    for (double x = -0.6; x <= 0.6; x += 0.1) {
      for (double y = -0.4; y <= 0.4; y += 0.1) {
        const Vec3 f = Vec3(x, y, 1.0).normalized();
        Eigen::Vector2d uv;
        ASSERT_TRUE(project_distorted(cam, f, uv));
        px.emplace_back(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
        truth.push_back(f);
      }
    }
    const Bearings b = undistorted_bearings(cam, px);
    double worst = 0.0;
    for (size_t i = 0; i < b.size(); ++i) worst = std::max(worst, std::acos(std::min(1.0, b[i].dot(truth[i]))));
    // float pixels: 1e-4 px ~ 2e-7 rad at f = 500
    EXPECT_LT(worst, 2e-6) << to_string(m);
  }
  // No distortion: the ideal pinhole exactly.
  const Bearings b = undistorted_bearings(ideal, {cv::Point2f(10.f, 20.f)});
  EXPECT_LT((b[0] - ideal.bearing({10.0, 20.0})).norm(), 1e-12);
}

// The stage's tabulated bearings against the exact undistortion, over every 3rd pixel of the image
// and a step past its edges, for KITTI-strength radtan and a fisheye: within 0.01 px at f wherever the
// lens has a ray (this radtan folds over in the image's corners; there the table must not invent one).
TEST(VisionDistortion, BearingTableMatchesTheExactUndistortion) {
  const PinholeCamera ideal = paper_rig().cam1;
  for (DistortionModel m : {DistortionModel::kRadTan, DistortionModel::kEquidistant}) {
    const PinholeCamera cam = with_distortion(ideal, m);
    std::vector<cv::Point2f> px;
    for (float v = -1.5f; v <= cam.height + 0.5f; v += 3.1f)
      for (float u = -1.5f; u <= cam.width + 0.5f; u += 3.1f) px.emplace_back(u, v);
    px.emplace_back(-50.f, 10.f);  // off the table: the exact path
    const Bearings exact = undistorted_bearings(cam, px), table = BearingTable(cam)(px);
    const std::vector<cv::Point2d> back = project_distorted(cam, exact);
    ASSERT_EQ(exact.size(), table.size());
    double worst = 0.0;
    size_t at = 0, with_ray = 0;
    for (size_t i = 0; i < exact.size(); ++i) {
      if (std::hypot(back[i].x - px[i].x, back[i].y - px[i].y) > 1e-3) continue;
      ++with_ray;
      if ((exact[i] - table[i]).norm() > worst) worst = (exact[i] - table[i]).norm(), at = i;
    }
    EXPECT_GT(with_ray, 0.9 * px.size()) << to_string(m);
    EXPECT_LT(worst * cam.fx, 0.01) << to_string(m) << " at pixel " << px[at].x << ", " << px[at].y;
  }
  const Bearings b = BearingTable(ideal)({cv::Point2f(10.f, 20.f)});
  EXPECT_LT((b[0] - ideal.bearing({10.0, 20.0})).norm(), 1e-12);
}

// The right image derotated onto camera 1's grid (a radtan camera beside a fisheye, the paper's toe-in):
// a point at infinity lands on the pixel camera 1 sees it at, raw right pixels map there and back, and
// the warp samples camera 2 where that point is.
TEST(VisionDistortion, DerotationPutsFarPointsOnTheLeftPixel) {
  const StereoRig rig = paper_rig();
  const PinholeCamera cam1 = with_distortion(rig.cam1, DistortionModel::kRadTan);
  const PinholeCamera cam2 = with_distortion(rig.cam2, DistortionModel::kEquidistant);
  const Mat3 R = rig.T_c1_c2(rig.T_i1_i2_nominal).q.toRotationMatrix();
  const BearingTable b1(cam1), b2(cam2);
  const Derotation d(cam1, b1, cam2, R);
  auto inside = [](const PinholeCamera& c, const Eigen::Vector2d& uv) {
    return uv.x() > 2 && uv.y() > 2 && uv.x() < c.width - 3 && uv.y() < c.height - 3;
  };
  double worst_far = 0.0, worst_trip = 0.0;
  int n = 0;
  for (double x = -0.3; x <= 0.3; x += 0.05) {
    for (double y = -0.2; y <= 0.2; y += 0.05) {
      const Vec3 f1 = Vec3(x, y, 1.0).normalized();  // a direction in camera 1
      Eigen::Vector2d u1, u2;
      if (!project_distorted(cam1, f1, u1) || !project_distorted(cam2, R.transpose() * f1, u2) || !inside(cam2, u2))
        continue;
      ++n;
      const cv::Point2f w = d.to_warped(b2, {cv::Point2f(float(u2.x()), float(u2.y()))})[0];
      worst_far = std::max(worst_far, std::hypot(w.x - u1.x(), w.y - u1.y()));
      const cv::Point2f back = d.from_warped(b1, {w})[0];
      worst_trip = std::max(worst_trip, std::hypot(back.x - u2.x(), back.y - u2.y()));
    }
  }
  EXPECT_GT(n, 50);
  EXPECT_LT(worst_far, 0.01);
  EXPECT_LT(worst_trip, 0.01);
  // A right image whose value is its own column: the warp's value at a left pixel is the column of
  // camera 2 it sampled (fixed-point maps: 1/32 px).
  cv::Mat column(cam2.height, cam2.width, CV_32FC1);
  for (int v = 0; v < column.rows; ++v)
    for (int u = 0; u < column.cols; ++u) column.at<float>(v, u) = float(u);
  cv::Mat warped;
  d.warp(column, warped);
  ASSERT_EQ(warped.size(), cv::Size(cam1.width, cam1.height));
  double worst_sample = 0.0;
  for (int v = 120; v < 360; v += 20) {
    for (int u = 180; u < 540; u += 20) {
      const cv::Point2f expected = d.from_warped(b1, {cv::Point2f(float(u), float(v))})[0];
      if (expected.x < 1 || expected.x > cam2.width - 2) continue;
      worst_sample = std::max(worst_sample, std::abs(double(warped.at<float>(v, u)) - expected.x));
    }
  }
  EXPECT_LT(worst_sample, 0.05);
}

TEST(VisionDistortion, DistortedRenderingGivesTheUndistortedPose) {
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  std::mt19937 rng(17);
  const Pose T = pose_perturb(prior.T_mu, (Vec6() << 0.7 * prior.sigma(0), 0, 0, 0, 0, 0).finished());
  const RenderedPair pair = render_pair(make_scene(rig.cam1, 5), rig, T, 1.5, rng);
  const VisionResult r0 = VisionRelativePose(seeded_options(), rig, prior).process(pair.left, pair.right);
  ASSERT_EQ(r0.status, VisionStatus::kAccepted) << r0.message;
  const double e0 = rad2deg(rotation_error_rad(pair.T_c1_c2.q, r0.q_c1_c2));
  for (DistortionModel m : {DistortionModel::kRadTan, DistortionModel::kEquidistant}) {
    StereoRig drig = rig;
    drig.cam1 = with_distortion(rig.cam1, m);
    drig.cam2 = with_distortion(rig.cam2, m);
    const cv::Mat left = distort_image(pair.left, drig.cam1), right = distort_image(pair.right, drig.cam2);
    const VisionResult r = VisionRelativePose(seeded_options(), drig, prior).process(left, right);
    ASSERT_EQ(r.status, VisionStatus::kAccepted) << to_string(m) << ": " << r.message;
    const double e = rad2deg(rotation_error_rad(pair.T_c1_c2.q, r.q_c1_c2));
    const double d = rad2deg(rotation_error_rad(r0.q_c1_c2, r.q_c1_c2));
    std::printf("%s: rotation error %.4f deg (undistorted rendering %.4f), difference %.4f deg, inliers %d / %d\n",
                to_string(m), e, e0, d, r.num_inliers, r0.num_inliers);
    EXPECT_LT(e, 0.1) << to_string(m);
    EXPECT_LT(d, 0.1) << to_string(m);
    // Ignoring the distortion is clearly worse: the undistortion is what makes it work.
    StereoRig naive = drig;
    for (PinholeCamera* c : {&naive.cam1, &naive.cam2}) {
      c->distortion_model = DistortionModel::kNone;
      c->distortion.clear();
    }
    const VisionResult rn = VisionRelativePose(seeded_options(), naive, prior).process(left, right);
    if (rn.has_solution) {
      EXPECT_GT(rad2deg(rotation_error_rad(pair.T_c1_c2.q, rn.q_c1_c2)), 2.0 * e) << to_string(m);
    }
  }
}

// A calibration is least sure where its lens model bends the rays most. With the lens's k1 off by 3 %
// (a calibration whose board never reached the image's corners), weighing each match by the angle the
// model bends it there (`lens_error_fraction`) keeps the rotation closer to the truth than equal weights.
TEST(VisionDistortion, LensErrorWeightingResistsAMiscalibratedLens) {
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  StereoRig truth = rig, calibrated = rig;
  for (StereoRig* r : {&truth, &calibrated}) {
    r->cam1 = with_distortion(rig.cam1, DistortionModel::kRadTan);
    r->cam2 = with_distortion(rig.cam2, DistortionModel::kRadTan);
  }
  calibrated.cam1.distortion[0] *= 1.03;
  calibrated.cam2.distortion[0] *= 1.03;
  EXPECT_EQ(lens_bend_rad(rig.cam1, {100.f, 50.f}, rig.cam1.bearing({100.0, 50.0})), 0.0);  // pinhole: none
  const cv::Point2f centre(float(truth.cam1.cx), float(truth.cam1.cy)), corner(120.f, 80.f);
  const auto bend = [&](const cv::Point2f& px) { return lens_bend_rad(truth.cam1, px, undistorted_bearings(truth.cam1, {px})[0]); };
  EXPECT_LT(bend(centre), 1e-9);
  EXPECT_GT(bend(corner), 0.02);  // k1 = -0.37 bends a ray near the corner by degrees

  double sum_equal = 0.0, sum_weighted = 0.0;
  const int n = 4;
  for (int k = 0; k < n; ++k) {
    std::mt19937 rng(31 + k);
    const Pose T = pose_perturb(prior.T_mu, (Vec6() << 0.5 * prior.sigma(0), 0, 0, 0, 0, 0).finished());
    const RenderedPair pair = render_pair(make_scene(rig.cam1, 7 + k), rig, T, 1.5, rng);
    const cv::Mat left = distort_image(pair.left, truth.cam1), right = distort_image(pair.right, truth.cam2);
    for (double fraction : {0.0, 0.08}) {
      VisionOptions o = seeded_options();
      o.lens_error_fraction = fraction;
      const VisionResult r = VisionRelativePose(o, calibrated, prior).process(left, right);
      ASSERT_TRUE(r.has_solution) << r.message;
      const double e = rad2deg(rotation_error_rad(pair.T_c1_c2.q, r.q_c1_c2));
      (fraction == 0.0 ? sum_equal : sum_weighted) += e / n;
      std::printf("pair %d, lens_error_fraction %.2f: rotation error %.4f deg, inliers %d\n", k, fraction, e, r.num_inliers);
    }
  }
  std::printf("mean rotation error: equal weights %.4f deg, lens-weighted %.4f deg\n", sum_equal, sum_weighted);
  EXPECT_LT(sum_weighted, 0.9 * sum_equal);
}

// A lens model off by the same share of its bend at every ray moves the pose by G e, which no number
// of matches averages away: lens_model_covariance must be the covariance of that shift. Exact bearings
// through a KITTI-like radtan lens, every draw's four shares applied to them, the pose refined again.
TEST(VisionDistortion, SystematicLensCovarianceIsTheSpreadALensErrorCauses) {
  const StereoRig rig = paper_rig();
  const BaselinePrior prior = paper_prior(rig);
  const PinholeCamera cam1 = with_distortion(rig.cam1, DistortionModel::kRadTan);
  const PinholeCamera cam2 = with_distortion(rig.cam2, DistortionModel::kRadTan);
  const Pose T_c1_c2 = rig.T_c1_c2(prior.T_mu), T_c2_c1 = T_c1_c2.inverse();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  Bearings f1, f2, bend1, bend2;
  while (f1.size() < 300) {
    const double z = 20.0 + 200.0 * (0.5 + 0.5 * uni(rng));
    const Vec3 X(0.6 * z * uni(rng), 0.4 * z * uni(rng), z), X2 = T_c2_c1.transform(X);
    Eigen::Vector2d u1, u2;
    if (!project_distorted(cam1, X, u1) || !project_distorted(cam2, X2, u2)) continue;
    if (u2.x() < 0 || u2.x() > cam2.width || u2.y() < 0 || u2.y() > cam2.height) continue;
    if (u1.x() < 0 || u1.x() > cam1.width || u1.y() < 0 || u1.y() > cam1.height) continue;
    f1.push_back(X.normalized());
    f2.push_back(X2.normalized());
    bend1.push_back(lens_bend(cam1, cv::Point2f(float(u1.x()), float(u1.y())), f1.back()));
    bend2.push_back(lens_bend(cam2, cv::Point2f(float(u2.x()), float(u2.y())), f2.back()));
    EXPECT_NEAR(bend1.back().dot(f1.back()), 0.0, 1e-12);  // tangent, as long as the bend's angle
    EXPECT_NEAR(bend1.back().norm(), lens_bend_rad(cam1, cv::Point2f(float(u1.x()), float(u1.y())), f1.back()), 1e-6);
  }
  EXPECT_EQ(lens_bend(rig.cam1, {100.f, 50.f}, rig.cam1.bearing({100.0, 50.0})).norm(), 0.0);  // pinhole: none

  VisionOptions o = seeded_options();
  o.huber_rad = 1.0;            // quadratic: the covariance is the linear effect
  o.ransac_threshold_rad = 1.0;  // and every match stays in
  const double fraction = 0.02;
  std::vector<int> all(f1.size());
  std::iota(all.begin(), all.end(), 0);
  const CameraRelativePose truth{T_c1_c2.q, T_c1_c2.p.normalized()};
  const Mat5 S = lens_model_covariance(f1, f2, {}, all, truth, bend1, bend2, fraction, o.huber_rad);
  EXPECT_GT(std::sqrt(S(1, 1)), 1e-4);  // pan: a differential lens error leans on it
  EXPECT_EQ(lens_model_covariance(f1, f2, {}, all, truth, {}, {}, fraction, o.huber_rad), Mat5::Zero());

  const int draws = 400;
  Mat5 sample = Mat5::Zero();
  for (int d = 0; d < draws; ++d) {
    Eigen::Vector4d e;
    for (int k = 0; k < 4; ++k) e(k) = fraction * n01(rng);
    Bearings g1(f1.size()), g2(f2.size());
    for (size_t i = 0; i < f1.size(); ++i) {
      g1[i] = (f1[i] + e(0) * bend1[i] + e(1) * f1[i].cross(bend1[i])).normalized();
      g2[i] = (f2[i] + e(2) * bend2[i] + e(3) * f2[i].cross(bend2[i])).normalized();
    }
    const RefinedPose p = refine_relative_pose(g1, g2, all, truth, o);
    Vec5 x;  // estimate - truth in the perturbation of `perturb` at the truth
    x.head<3>() = log_so3(truth.q_c1_c2.conjugate() * p.pose.q_c1_c2);
    x.tail<2>() = tangent_basis(truth.t_c1_c2).transpose() * p.pose.t_c1_c2;
    sample += x * x.transpose() / draws;
  }
  // 400 draws: a sample covariance within ~10 %; the map is linear to a share of 2 %.
  std::printf("systematic lens covariance: predicted pan sigma %.4f deg, sampled %.4f deg\n",
              rad2deg(std::sqrt(S(1, 1))), rad2deg(std::sqrt(sample(1, 1))));
  EXPECT_LT((sample - S).norm(), 0.2 * S.norm());
}

}  // namespace
}  // namespace flexstereo::vision::test
