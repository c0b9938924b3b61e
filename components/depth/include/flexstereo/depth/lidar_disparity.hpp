#pragma once
// Disparity against lidar depth: which relative pose rectifies a real pair right (docs/real-data.md,
// "Which pose rectifies KITTI right"). A pan (rotation about camera 2's y axis) error δ of the pose a
// horizontal pair is rectified with shifts every rectified right-image x by ≈ f·δ: a constant disparity
// offset that epipolar geometry barely sees and known depth sees directly. With the lidar depth z of a
// point in the rectified left frame, d_lidar = f·B/z; the matcher's disparity there minus d_lidar, pooled
// over the points, is that offset. A translation-direction z error scales the offset with image x, hence
// the fit offset + slope·(u - c_x).
#include <array>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "flexstereo/dataset/real_stereo.hpp"
#include "flexstereo/depth/stereo_depth.hpp"

namespace flexstereo::depth {

struct LidarDisparityOptions {
  double min_range_m = 5.0, max_range_m = 40.0;  // the range docs/real-data.md scores depth over
  // Robust line fit: points further than clip_mads robust sigmas (1.4826·MAD) from the current fit, or
  // clip_floor_px when that is smaller, are left out of the next pass; matcher blunders (occlusions, the
  // lidar seeing past a depth edge) are tens of px, sub-pixel matching errors well under 1 px.
  double clip_mads = 3.0;
  double clip_floor_px = 1.0;
  int fit_passes = 4;
};

struct LidarDisparityOffset {
  size_t n_points = 0;      // lidar points in range and in the rectified left view
  size_t n_measured = 0;    // ... where the matcher has a disparity
  size_t n_fit = 0;         // ... kept by the robust fit
  double f_px = 0.0, cx_px = 0.0, baseline_m = 0.0;  // of the rectification
  double median_px = NAN;   // median of d - d_lidar
  double fit_offset_px = NAN;         // d - d_lidar = offset + slope·(u - cx)
  double fit_slope_px_per_px = NAN;
  double fit_residual_sigma_px = NAN; // 1.4826·MAD of the fit's residuals
  // The pan error of the rectifying pose these offsets equal, as an estimate-minus-truth rotation about
  // camera 2's y axis (bench_vision's convention): δ = -atan(offset / f).
  double median_pan_deg = NAN, fit_pan_deg = NAN;
};

/// Pools d - d_lidar over pairs. `disparity_px` is the matcher's disparity on the rectified left grid
/// (DepthFrame::disparity_px, <= 0 or not finite = none), R1/P1 the rectification (c1 -> rectified left),
/// `points_c1` lidar points in the unrectified left camera frame.
class LidarDisparityAccumulator {
 public:
  explicit LidarDisparityAccumulator(const LidarDisparityOptions& o = {}) : o_(o) {}
  void add(const cv::Mat& disparity_px, const cv::Matx33d& R1, const cv::Matx34d& P1, double baseline_m,
           const std::vector<Vec3>& points_c1);
  LidarDisparityOffset result() const;

 private:
  LidarDisparityOptions o_;
  LidarDisparityOffset r_;
  std::vector<double> u_, e_;  // rectified left column, d - d_lidar
};

/// Rectifies every pair of `seq` that has a lidar scan with `T_c1_c2` through `stage` (its matcher gives
/// the disparity) and pools d - d_lidar over them. No scans: n_points = 0.
LidarDisparityOffset lidar_disparity_offset(StereoDepth& stage, const dataset::RealStereoSequence& seq,
                                            const dataset::RealLidar& lidar, const Pose& T_c1_c2,
                                            const LidarDisparityOptions& o = {});

/// Vertical disparity dy [px] of rectified matches fitted as c0 + c1·X + c2·Y + c3·X·Y + c4·d + c5·Y·d
/// (X, Y normalised rectified left coordinates, d = disparity / f). The rigid motions each leave their
/// own shape: tilt (about x) c0, roll (about z) c1, pan (about y) c3, a y / z baseline component c4 / c5;
/// c2 is a vertical scale no rigid pose makes (intrinsics). `pan_deg` is the pan that c3 equals, i.e.
/// what a pose estimator fitting these rows would add to the rectifying pose's rotation about y.
struct VerticalPanFit {
  static constexpr int kTerms = 6;
  size_t n_fit = 0;
  std::array<double, kTerms> coeff_px{};
  double residual_sigma_px = NAN;
  double pan_deg = NAN;
};
VerticalPanFit vertical_disparity_pan(const std::vector<cv::Point2f>& left_px, const std::vector<float>& dy_px,
                                      const std::vector<float>& dx_px, const cv::Matx34d& P1,
                                      const LidarDisparityOptions& o = {});

/// Least squares of A x = y, refitted `passes` times without the rows whose residual exceeds
/// max(clip_mads·1.4826·MAD, clip_floor); the first pass clips around the median of y.
struct RobustFit {
  Eigen::VectorXd x;
  size_t n_used = 0;
  double residual_sigma = NAN;  // 1.4826·MAD of all rows' residuals
};
RobustFit robust_least_squares(const Eigen::MatrixXd& A, const Eigen::VectorXd& y, double clip_mads, double clip_floor,
                               int passes);

/// The report's rows (`flexstereo realdata`, bench_vision): a header, then one row per rectification.
void print_lidar_disparity_header(double f_px);
void print_lidar_disparity(const std::string& rectification, const LidarDisparityOffset& l);

}  // namespace flexstereo::depth
