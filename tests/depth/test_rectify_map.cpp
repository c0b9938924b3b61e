// The interpolated rectification tables against OpenCV's exact ones, for the lenses flexstereo takes.
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "flexstereo/depth/rectify_map.hpp"

namespace flexstereo::depth {
namespace {

struct LensCase {
  const char* name;
  std::vector<double> D;
  bool fisheye;
  cv::Matx33d R;
  cv::Matx34d P;
};

// Largest difference between two CV_16SC2 + CV_16UC1 tables, in px.
double table_difference(const cv::Mat& a1, const cv::Mat& a2, const cv::Mat& b1, const cv::Mat& b2) {
  cv::Mat ax, ay, bx, by;
  cv::convertMaps(a1, a2, ax, ay, CV_32FC1);
  cv::convertMaps(b1, b2, bx, by, CV_32FC1);
  return std::max(cv::norm(ax, bx, cv::NORM_INF), cv::norm(ay, by, cv::NORM_INF));
}

TEST(RectifyMap, InterpolatedTablesStayWithinToleranceOfOpenCvs) {
  const cv::Size size(720, 480);
  const cv::Matx33d K(500, 0, 361.5, 0, 498, 238.2, 0, 0, 1);
  // Rectifying rotations and projections as each rig needs them: the wing's pinhole cameras toed in and
  // rolled, rectified at about the raw focal length; a car's radtan pair nearly parallel (KITTI); an
  // equidistant pair turned a little. Every row, and rows binned in pairs (half fy and cy).
  auto rotation = [](double rx, double ry, double rz) {
    cv::Matx33d R;
    cv::Rodrigues(cv::Vec3d(rx, ry, rz), R);
    return R;
  };
  const std::vector<LensCase> lenses = {
      {"pinhole wing", {}, false, rotation(0.02, -0.25, 0.05), cv::Matx34d(520, 0, 300, 0, 0, 520, 250, 0, 0, 0, 1, 0)},
      {"radtan car", {-0.37, 0.20, 2e-4, 1.5e-3, -0.07}, false, rotation(0.003, -0.012, 0.001),
       cv::Matx34d(470, 0, 365, 0, 0, 470, 236, 0, 0, 0, 1, 0)},
      {"equidistant", {-0.01, 0.05, -0.05, 0.01}, true, rotation(0.01, -0.06, 0.02),
       cv::Matx34d(400, 0, 360, 0, 0, 400, 240, 0, 0, 0, 1, 0)},
  };
  const double tolerance = 0.025, table_step = 1.0 / 32.0;
  for (const LensCase& lens : lenses) {
    cv::Matx34d binned = lens.P;
    binned(1, 1) *= 0.5;
    binned(1, 2) = 0.5 * (lens.P(1, 2) - 0.5);  // binned row r is the mean of image rows 2r and 2r + 1
    for (const auto& [Pm, rows] : {std::pair{lens.P, size.height}, std::pair{binned, size.height / 2}}) {
      SCOPED_TRACE(std::string(lens.name) + ", rows " + std::to_string(rows));
      const cv::Matx33d& R = lens.R;
      const cv::Size grid(size.width, rows);
      const cv::Mat D = lens.D.empty() ? cv::Mat() : cv::Mat(lens.D, true).reshape(1, 1);
      cv::Mat e1, e2, i1, i2, o1, o2;
      const RectifyMapStats exact = rectify_map(K, D, lens.fisheye, R, Pm, grid, size, 0.0, e1, e2);
      EXPECT_EQ(exact.node_step_px, 1);
      // Tolerance 0 is OpenCV's own map, bit for bit.
      if (lens.fisheye) {
        cv::fisheye::initUndistortRectifyMap(K, D, R, Pm.get_minor<3, 3>(0, 0), grid, CV_16SC2, o1, o2);
      } else {
        cv::initUndistortRectifyMap(K, D, R, Pm, grid, CV_16SC2, o1, o2);
      }
      EXPECT_EQ(table_difference(e1, e2, o1, o2), 0.0);

      const RectifyMapStats fast = rectify_map(K, D, lens.fisheye, R, Pm, grid, size, tolerance, i1, i2);
      EXPECT_GE(fast.node_step_px, 4) << "smooth lenses need few nodes";
      EXPECT_LE(fast.max_error_px, tolerance);
      ASSERT_EQ(i1.size(), grid);
      ASSERT_EQ(i1.type(), CV_16SC2);
      ASSERT_EQ(i2.type(), CV_16UC1);
      // Either table rounds to 1/32 px: they may differ by one step where the exact value sits near a
      // rounding boundary, and by the interpolation's error.
      EXPECT_LE(table_difference(i1, i2, e1, e2), table_step + tolerance + 1e-6);
    }
  }
}

TEST(RectifyMap, FallsBackToTheExactMapWhereNoGridMeetsTheTolerance) {
  // A tolerance below what float interpolation can resolve: every grid fails the check.
  const cv::Matx33d K(500, 0, 360, 0, 500, 240, 0, 0, 1);
  const cv::Matx34d P(500, 0, 360, 0, 0, 500, 240, 0, 0, 0, 1, 0);
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(0.0, 0.3, 0.0), R);
  cv::Mat m1, m2;
  const cv::Mat D = (cv::Mat_<double>(1, 5) << -0.4, 0.3, 0, 0, -0.1);
  const RectifyMapStats s = rectify_map(K, D, false, R, P, cv::Size(720, 480), cv::Size(720, 480), 1e-9, m1, m2);
  EXPECT_EQ(s.node_step_px, 1);
  EXPECT_EQ(m1.size(), cv::Size(720, 480));
}

}  // namespace
}  // namespace flexstereo::depth
