// StereoDepth: cached rectification, OpenCV matching, disparity -> depth in the original left camera.
#include "flexstereo/depth/stereo_depth.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "flexstereo/depth/rectify_map.hpp"
#include "opencv_camera.hpp"
#include "wls_plugin.hpp"

namespace flexstereo::depth {
namespace {

cv::Matx33d to_cv(const Mat3& R) {
  cv::Matx33d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = R(r, c);
  return m;
}

/// Reuses `m` only if nobody else holds it (so results the caller kept are never overwritten).
void ensure_exclusive(cv::Mat& m, int rows, int cols, int type) {
  if (m.empty() || m.u == nullptr || m.u->refcount > 1 || m.rows != rows || m.cols != cols || m.type() != type) {
    m = cv::Mat(rows, cols, type);
  }
}

/// The value every pass writes for "no disparity" (OpenCV's own: one step below the smallest searched).
int16_t invalid_disparity16(const MatcherOptions& m) { return int16_t((m.min_disparity - 1) * 16); }

bool pose_finite(const Pose& T) {
  return T.p.allFinite() && T.q.coeffs().allFinite() && std::abs(T.q.norm() - 1.0) < 1e-6;
}

using detail::distortion_of;

bool is_fisheye(const PinholeCamera& c) {
  return c.has_distortion() && c.distortion_model == DistortionModel::kEquidistant;
}

/// Undistortion of raw pixels to normalised image coordinates. The default 5 iterations of
/// cv::undistortPoints leave ~0.1 px near the corners of strong lenses (KITTI k1 = -0.37); iterate to
/// convergence instead.
constexpr int kUndistortMaxIterations = 50;
/// match_brightness: the means are taken on every this-many-th row (still ~ 10⁵ pixels at 720×480).
constexpr int kBrightnessRowStride = 4;
constexpr double kUndistortEpsilon = 1e-10;

void undistort_normalised(const PinholeCamera& c, const std::vector<cv::Point2f>& px, std::vector<cv::Point2f>& out) {
  const cv::Matx33d K = to_cv(c.K());
  if (!c.has_distortion()) {
    out.resize(px.size());
    for (size_t i = 0; i < px.size(); ++i) {
      out[i] = {float((px[i].x - c.cx) / c.fx), float((px[i].y - c.cy) / c.fy)};
    }
  } else if (is_fisheye(c)) {
    cv::fisheye::undistortPoints(px, out, K, distortion_of(c));
  } else {
    cv::undistortPoints(px, out, K, distortion_of(c), cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, kUndistortMaxIterations,
                                         kUndistortEpsilon));
  }
}

}  // namespace

cv::Ptr<cv::StereoMatcher> create_matcher(const MatcherOptions& m) {
  if (m.type == MatcherType::kBM) {
    auto bm = cv::StereoBM::create(m.num_disparities, m.block_size);
    bm->setPreFilterType(m.prefilter_type);
    bm->setPreFilterSize(m.prefilter_size);
    bm->setPreFilterCap(m.prefilter_cap);
    bm->setMinDisparity(m.min_disparity);
    bm->setTextureThreshold(m.texture_threshold);
    bm->setUniquenessRatio(m.uniqueness_ratio);
    bm->setSpeckleWindowSize(m.speckle_size);
    bm->setSpeckleRange(m.speckle_range);
    bm->setDisp12MaxDiff(m.disp12_max_diff);
    return bm;
  }
  const int mode = m.sgbm_mode == "hh" ? cv::StereoSGBM::MODE_HH
                   : m.sgbm_mode == "3way" ? cv::StereoSGBM::MODE_SGBM_3WAY
                                           : cv::StereoSGBM::MODE_SGBM;
  return cv::StereoSGBM::create(m.min_disparity, m.num_disparities, m.block_size, m.sgbm_p1, m.sgbm_p2,
                                m.disp12_max_diff, m.prefilter_cap, m.uniqueness_ratio, m.speckle_size,
                                m.speckle_range, mode);
}

bool wls_available(std::string* why) { return wls::load(why) != nullptr; }

MatcherOptions full_pass_options(const MatcherOptions& m, const SearchOptions& s) {
  MatcherOptions f = m;
  if (s.mode == DisparitySearch::kSplit) f.num_disparities = s.split_disparity_px - m.min_disparity;
  f.speckle_size = m.speckle_size / s.row_binning;  // a binned pixel covers row_binning image pixels
  return f;
}

namespace {
/// P of the grid whose row k averages image rows [b·k, b·k + b): k = (v − (b − 1)/2) / b.
cv::Matx34d binned_rows(const cv::Matx34d& P, int b) {
  cv::Matx34d Pb = P;
  for (int j = 0; j < 4; ++j) Pb(1, j) = (P(1, j) - 0.5 * (b - 1) * P(2, j)) / b;
  return Pb;
}

/// The disparity range of `m` in pixels of a grid `k` times coarser (rounded out to a multiple of 16).
MatcherOptions scaled(const MatcherOptions& m, int k) {
  const auto floor_div = [](int a, int b) { return a >= 0 ? a / b : -((b - 1 - a) / b); };
  MatcherOptions c = m;
  c.min_disparity = floor_div(m.min_disparity, k);
  const int top = -floor_div(-(m.min_disparity + m.num_disparities), k);  // rounded up
  c.num_disparities = (top - c.min_disparity + 15) / 16 * 16;
  c.speckle_size = m.speckle_size / (k * k);  // 1/k² of the pixels per area
  return c;
}
MatcherOptions halved(const MatcherOptions& m) { return scaled(m, 2); }
}  // namespace

MatcherOptions near_pass_options(const MatcherOptions& m, const SearchOptions& s) {
  MatcherOptions h = halved(m);
  h.block_size = s.near_window_size;
  h.texture_threshold = int(std::lround(s.near_texture_scale * m.texture_threshold));
  return h;
}

MatcherOptions coarse_pass_options(const MatcherOptions& m, const SearchOptions& s) {
  MatcherOptions c = scaled(m, s.coarse_scale);
  c.block_size = s.coarse_window_size;
  return c;
}

MatcherOptions wls_pass_options(const MatcherOptions& m, const WlsOptions& w) {
  return w.match_scale == 2 ? halved(m) : m;
}

cv::Size StereoDepth::coarse_size() const {
  const int k = opt_.search.coarse_scale;
  return {(rig_.cam1.width + k - 1) / k, (rig_.cam1.height + k - 1) / k};
}

int StereoDepth::matched_rows() const { return (rig_.cam1.height + grid_rows_ - 1) / grid_rows_; }

cv::Matx34d StereoDepth::rectified_P1() const { return binned_rows(P1_, grid_rows_); }

MatcherOptions StereoDepth::grid_matcher(const MatcherOptions& base, int rows) const {
  MatcherOptions m = base;
  if (opt_.near_ground_active() && rows == 1) {
    m.block_size = opt_.search.near_ground.window_size;
    m.uniqueness_ratio = opt_.search.near_ground.uniqueness_ratio;
  }
  return m;
}

MatcherOptions StereoDepth::grid_full_pass(const MatcherOptions& base, int rows) const {
  SearchOptions s = opt_.search;
  s.row_binning = rows;
  return full_pass_options(grid_matcher(base, rows), s);
}

void StereoDepth::choose_next_grid(double coarse_row_gradient_px) {
  const SearchOptions::NearGround& n = opt_.search.near_ground;
  if (!opt_.near_ground_active() || !std::isfinite(coarse_row_gradient_px)) return;  // no evidence: the grid stays
  // The disparity change across the binned block's image rows.
  const double spread = coarse_row_gradient_px * opt_.search.row_binning * opt_.matcher.block_size;
  const int next = grid_rows_ == 1 ? (spread < n.leave_spread_px ? opt_.search.row_binning : 1)
                                   : (spread > n.enter_spread_px ? 1 : grid_rows_);
  if (next != grid_rows_) {
    grid_rows_ = next;
    have_maps_ = false;  // the maps, the views and the valid region belong to the grid
  }
}

StereoDepth::~StereoDepth() = default;
StereoDepth::StereoDepth(StereoDepth&&) noexcept = default;
StereoDepth& StereoDepth::operator=(StereoDepth&&) noexcept = default;

StereoDepth::StereoDepth(const StereoRig& rig, const DepthOptions& options)
    : rig_(rig), opt_(options), grid_rows_(options.search.row_binning) {
  opt_.validate();
  rig_.cam1.validate("StereoDepth: rig.cam1");
  rig_.cam2.validate("StereoDepth: rig.cam2");
  if (rig_.cam1.width != rig_.cam2.width || rig_.cam1.height != rig_.cam2.height) {
    throw std::invalid_argument("StereoDepth: cam1 and cam2 must have the same image size");
  }
  if (opt_.post_filter == PostFilter::kWls) {
    // The filter switches the left matcher's own filters off (uniqueness, speckle, left-right check):
    // the confidence replaces them.
    std::string why;
    const wls::CreateFn create = wls::load(&why);
    if (!create) throw std::invalid_argument("StereoDepth: post_filter wls: " + why);
    matcher_ = create_matcher(wls_pass_options(opt_.matcher, opt_.wls));
    wls_.reset(create(matcher_, opt_.wls.lambda, opt_.wls.sigma_color, opt_.wls.lrc_threshold));
  } else {
    matcher_ = create_matcher(full_pass_options(opt_.matcher, opt_.search));
  }
  if (opt_.search.mode == DisparitySearch::kSplit) near_matcher_ = create_matcher(near_pass_options(opt_.matcher, opt_.search));
  if (opt_.search.mode == DisparitySearch::kAdaptive) {
    const cv::Size cs = coarse_size();
    if (std::min(cs.width, cs.height) < opt_.search.coarse_window_size) {
      // StereoBM asserts on a block larger than its image: refused here, not on the first pair.
      throw std::invalid_argument("StereoDepth: disparity_search.coarse_scale " + std::to_string(opt_.search.coarse_scale) +
                                  " makes a " + std::to_string(cs.width) + "x" + std::to_string(cs.height) +
                                  " coarse image, smaller than coarse_window_size " +
                                  std::to_string(opt_.search.coarse_window_size));
    }
    coarse_matcher_ = create_matcher(coarse_pass_options(opt_.matcher, opt_.search));
  }
  if (opt_.near_ground_active()) every_row_matcher_ = create_matcher(grid_full_pass(opt_.matcher, 1));
  // Normalised undistorted ray of every raw left pixel: independent of T_c1_c2, computed once.
  const PinholeCamera& c = rig_.cam1;
  std::vector<cv::Point2f> px;
  px.reserve(size_t(c.width) * c.height);
  for (int v = 0; v < c.height; ++v)
    for (int u = 0; u < c.width; ++u) px.emplace_back(float(u), float(v));
  undistort_normalised(c, px, ray_xy_);
}

void StereoDepth::set_matcher_thresholds(const MatcherOptions& m) {
  const MatcherOptions& o = opt_.matcher;
  auto fixed = [](const char* field, bool same) {
    if (!same) throw std::invalid_argument(std::string("matcher.") + field + " cannot change while running");
  };
  fixed("type", m.type == o.type);
  fixed("prefilter_type", m.prefilter_type == o.prefilter_type);
  fixed("prefilter_size", m.prefilter_size == o.prefilter_size);
  fixed("prefilter_cap", m.prefilter_cap == o.prefilter_cap);
  fixed("block_size", m.block_size == o.block_size);
  fixed("min_disparity", m.min_disparity == o.min_disparity);
  fixed("num_disparities", m.num_disparities == o.num_disparities);
  fixed("sgbm_p1", m.sgbm_p1 == o.sgbm_p1);
  fixed("sgbm_p2", m.sgbm_p2 == o.sgbm_p2);
  fixed("sgbm_mode", m.sgbm_mode == o.sgbm_mode);
  fixed("match_left_border", m.match_left_border == o.match_left_border);
  fixed("match_brightness", m.match_brightness == o.match_brightness);
  if (opt_.post_filter == PostFilter::kWls) {
    // The WLS filter owns the matcher's filters (its confidence replaces them).
    fixed("uniqueness_ratio (post_filter wls)", m.uniqueness_ratio == o.uniqueness_ratio);
    fixed("speckle_size (post_filter wls)", m.speckle_size == o.speckle_size);
    fixed("speckle_range (post_filter wls)", m.speckle_range == o.speckle_range);
    fixed("texture_threshold (post_filter wls)", m.texture_threshold == o.texture_threshold);
    fixed("disp12_max_diff (post_filter wls)", m.disp12_max_diff == o.disp12_max_diff);
  }
  auto non_negative = [](const char* field, int v) {
    if (v < 0) throw std::invalid_argument(std::string("matcher.") + field + " must be >= 0");
  };
  non_negative("uniqueness_ratio", m.uniqueness_ratio);
  non_negative("speckle_size", m.speckle_size);
  non_negative("speckle_range", m.speckle_range);
  non_negative("texture_threshold", m.texture_threshold);
  auto apply = [](cv::StereoMatcher& matcher, const MatcherOptions& t) {
    matcher.setSpeckleWindowSize(t.speckle_size);
    matcher.setSpeckleRange(t.speckle_range);
    matcher.setDisp12MaxDiff(t.disp12_max_diff);
    if (auto* bm = dynamic_cast<cv::StereoBM*>(&matcher)) {
      bm->setTextureThreshold(t.texture_threshold);
      bm->setUniquenessRatio(t.uniqueness_ratio);
    } else if (auto* sgbm = dynamic_cast<cv::StereoSGBM*>(&matcher)) {
      sgbm->setUniquenessRatio(t.uniqueness_ratio);
    }
  };
  // Each matcher as the constructor derived it (its speckle area in its own pixels).
  apply(*matcher_, opt_.post_filter == PostFilter::kWls ? wls_pass_options(m, opt_.wls) : full_pass_options(m, opt_.search));
  if (near_matcher_) apply(*near_matcher_, near_pass_options(m, opt_.search));
  if (coarse_matcher_) apply(*coarse_matcher_, coarse_pass_options(m, opt_.search));
  // The every-row grid keeps its own uniqueness test (near_ground.uniqueness_ratio).
  if (every_row_matcher_) apply(*every_row_matcher_, grid_full_pass(m, 1));
  opt_.matcher = m;
}

double StereoDepth::induced_shift_px(const Pose& a, const Pose& b) const {
  // Rectification depends on the rotation and the baseline *direction* only; |t| just scales depth.
  const double f = f_rect_ > 0 ? f_rect_ : std::max(rig_.cam1.fx, rig_.cam2.fx);
  const double d_rot = log_so3(a.q.conjugate() * b.q).norm();
  const double d_dir = std::atan2(a.p.cross(b.p).norm(), a.p.dot(b.p));
  return f * (d_rot + d_dir);
}

bool StereoDepth::rebuild_maps(const Pose& T_c1_c2, std::string& why) {
  const cv::Size size(rig_.cam1.width, rig_.cam1.height);
  // OpenCV wants x2 = R x1 + T: that is T_c2_c1 = T_c1_c2^-1.
  const Pose T_c2_c1 = T_c1_c2.inverse();
  const cv::Matx33d R = to_cv(T_c2_c1.q.toRotationMatrix());
  const cv::Vec3d t(T_c2_c1.p.x(), T_c2_c1.p.y(), T_c2_c1.p.z());
  const cv::Matx33d K1 = to_cv(rig_.cam1.K()), K2 = to_cv(rig_.cam2.K());
  cv::Matx33d R1, R2;
  cv::Matx34d P1, P2;
  cv::Matx44d Q;
  cv::Rect roi1, roi2;
  const cv::Mat D1 = distortion_of(rig_.cam1), D2 = distortion_of(rig_.cam2);
  const bool fisheye1 = is_fisheye(rig_.cam1), fisheye2 = is_fisheye(rig_.cam2);
  if (fisheye1 && fisheye2) {
    // Both equidistant: OpenCV's fisheye rectification; `balance` plays the role of alpha.
    cv::Mat R1m, R2m, P1m, P2m, Qm;
    cv::fisheye::stereoRectify(K1, D1, K2, D2, size, R, t, R1m, R2m, P1m, P2m, Qm, cv::CALIB_ZERO_DISPARITY, size,
                               std::clamp(opt_.rectify_alpha, 0.0, 1.0));
    R1 = R1m;
    R2 = R2m;
    P1 = P1m;
    P2 = P2m;
    roi1 = roi2 = cv::Rect(0, 0, size.width, size.height);
  } else {
    // radtan or none (a fisheye camera beside a radtan one: its lens is left out of the choice of the
    // common view, the maps below still undistort it exactly).
    cv::stereoRectify(K1, fisheye1 ? cv::Mat() : D1, K2, fisheye2 ? cv::Mat() : D2, size, R, t, R1, R2, P1, P2, Q,
                      cv::CALIB_ZERO_DISPARITY, opt_.rectify_alpha, size, &roi1, &roi2);
  }
  if (std::abs(P2(1, 3)) > std::abs(P2(0, 3))) {
    why = "T_c1_c2 makes a vertical stereo pair (camera 2 above/below camera 1): unsupported";
    return false;
  }
  if (P2(0, 3) >= 0.0) {
    why = "camera 2 is not to the right of camera 1 in T_c1_c2 (disparities would be negative)";
    return false;
  }
  const double f = P1(0, 0);
  if (!(std::isfinite(f) && f > 0.0)) {
    why = "stereoRectify produced a degenerate projection";
    return false;
  }
  // One remap per image undistorts and rectifies, straight into the grid the matcher sees: with
  // row_binning, each binned row is sampled at the centre of its image rows (bilinear: the mean of the
  // two rows for 2), so binning costs no extra pass and the maps and the remap shrink with it.
  const cv::Size matched(size.width, matched_rows());
  auto init_map = [&](const cv::Matx33d& K, const cv::Mat& D, bool fisheye, const cv::Matx33d& Rr,
                      const cv::Matx34d& P, cv::Mat& mx, cv::Mat& my) {
    rectify_map(K, D, fisheye, Rr, binned_rows(P, grid_rows_), matched, size, opt_.rectify_map_tolerance_px, mx,
                my);
  };
  init_map(K1, D1, fisheye1, R1, P1, map1x_, map1y_);
  init_map(K2, D2, fisheye2, R2, P2, map2x_, map2y_);

  // Inverse map original (raw) left pixel -> rectified pixel (nearest, no interpolation across depth
  // edges) with z_c1 = z_rect / s, s = (R1·ray).z and ray the pixel's undistorted normalised ray. Rebuilt
  // with the maps, i.e. on most pairs of a flexing wing, so written branch-free in single precision for
  // the compiler to vectorise (with -fno-trapping-math, CMakeLists.txt: 0.4 ms instead of 1.3): NaN rays
  // fail every comparison, and a coordinate inside (-0.5, size - 0.5) rounds by +0.5 and truncation.
  const int W = size.width, H = size.height;
  inv_index_.resize(size_t(W) * H);
  inv_k_.resize(size_t(W) * H);
  const cv::Matx33f Rf = R1;
  const float fx = float(P1(0, 0)), fy = float(P1(1, 1)), cx = float(P1(0, 2)), cy = float(P1(1, 2));
  const float ff = float(f), u_max = float(W) - 0.5f, v_max = float(H) - 0.5f;
  const cv::Point2f* ray = ray_xy_.data();
  int32_t* index = inv_index_.data();
  float* k = inv_k_.data();
  for (size_t i = 0; i < size_t(W) * H; ++i) {
    const float x = ray[i].x, y = ray[i].y;
    const float rz = Rf(2, 0) * x + Rf(2, 1) * y + Rf(2, 2);
    const float inv_rz = 1.f / rz;
    const float ur = fx * (Rf(0, 0) * x + Rf(0, 1) * y + Rf(0, 2)) * inv_rz + cx;
    const float vr = fy * (Rf(1, 0) * x + Rf(1, 1) * y + Rf(1, 2)) * inv_rz + cy;
    const bool ok = (rz > 1e-9f) & (ur > -0.5f) & (ur < u_max) & (vr > -0.5f) & (vr < v_max);
    // The index in float (exact below 2^24 pixels): SSE2 has no 32-bit integer multiply.
    const int32_t at = int32_t(float(int32_t(vr + 0.5f)) * float(W) + float(int32_t(ur + 0.5f)));
    index[i] = ok ? at : -1;
    k[i] = ok ? ff * inv_rz : 0.f;
  }
  R1_ = R1;
  P1_ = P1;
  f_rect_ = f;
  const MatcherOptions m = grid_matcher(opt_.matcher, grid_rows_);
  roi_valid_ = cv::getValidDisparityROI(roi1, roi2, m.min_disparity, m.num_disparities, m.block_size);
  if (m.match_left_border && roi_valid_.width > 0) {
    // Matched up to the left image's own valid region (less the window's half width).
    const int left = std::max(roi1.x + m.block_size / 2, 0);
    roi_valid_ = cv::Rect(left, roi_valid_.y, roi_valid_.x + roi_valid_.width - left, roi_valid_.height);
  }
  find_view_limits();
  T_maps_ = T_c1_c2;
  have_maps_ = true;
  ++rebuilds_;
  return true;
}

namespace {
/// Pixels a block centred on a pixel reaches beyond it, pre-filter included, in the grid it matches.
int block_reach(const MatcherOptions& m, int block_size) {
  const bool normalized = m.type == MatcherType::kBM && m.prefilter_type == cv::StereoBM::PREFILTER_NORMALIZED_RESPONSE;
  return block_size / 2 + (normalized ? m.prefilter_size / 2 : 1);  // x-Sobel (BM, SGBM): one pixel
}
}  // namespace

void StereoDepth::find_view_limits() {
  const MatcherOptions m = grid_matcher(opt_.matcher, grid_rows_);
  const SearchOptions& s = opt_.search;
  // The block's reach along the row in image pixels: the widest of the passes in use (each matches its
  // own grid).
  // Only columns count: black rows lie on the same rectified rows of both images and match each other
  // at every disparity alike, while a black-to-image step across the row is a strong x-gradient that
  // finds the other image's step (measured on tuning flights: the block's rows too cost a tenth of the
  // near band's coverage and removed no further error).
  int reach = block_reach(m, m.block_size);
  if (opt_.post_filter == PostFilter::kWls) reach *= opt_.wls.match_scale;
  if (s.mode == DisparitySearch::kSplit) reach = std::max(reach, 2 * block_reach(m, s.near_window_size));
  view_reach_ = reach;
  const int W = rig_.cam1.width, H = rig_.cam1.height, b = grid_rows_;
  const cv::Mat* maps[2] = {&map1x_, &map2x_};
  const PinholeCamera* cams[2] = {&rig_.cam1, &rig_.cam2};
  for (int k = 0; k < 2; ++k) {
    // A rectified pixel shows the camera when all four source pixels of its bilinear sample are inside.
    const int sw = cams[k]->width - 2, sh = cams[k]->height - 2;
    view_lo_[k].resize(size_t(H));
    view_hi_[k].resize(size_t(H));
    for (int v = 0; v < H; ++v) {
      if (v % b != 0) {  // the image rows of one binned row share its map row
        view_lo_[k][size_t(v)] = view_lo_[k][size_t(v - 1)];
        view_hi_[k][size_t(v)] = view_hi_[k][size_t(v - 1)];
        continue;
      }
      const cv::Vec2s* xy = maps[k]->ptr<cv::Vec2s>(v / b);
      const auto inside = [&](int u) { return xy[u][0] >= 0 && xy[u][0] <= sw && xy[u][1] >= 0 && xy[u][1] <= sh; };
      int a = 0, z = W - 1;
      while (a < W && !inside(a)) ++a;
      while (z >= a && !inside(z)) --z;
      view_lo_[k][size_t(v)] = a;  // lo > hi: the row shows nothing of this camera
      view_hi_[k][size_t(v)] = z;
    }
  }
}

size_t StereoDepth::reject_small_disparities() {
  if (!(opt_.min_output_disparity_px > 0.0)) return 0;
  const int min16 = int(std::ceil(opt_.min_output_disparity_px * 16.0));
  const int16_t valid16 = int16_t(opt_.matcher.min_disparity * 16), invalid = invalid_disparity16(opt_.matcher);
  size_t n = 0;
  for (int y = 0; y < disp16_.rows; ++y) {
    int16_t* d = disp16_.ptr<int16_t>(y);
    for (int x = 0; x < disp16_.cols; ++x) {
      if (d[x] >= valid16 && d[x] < min16) d[x] = invalid, ++n;
    }
  }
  return n;
}

size_t StereoDepth::reject_view_edges() {
  const MatcherOptions& m = opt_.matcher;
  const int W = rig_.cam1.width, H = rig_.cam1.height;
  const int16_t invalid = invalid_disparity16(m), d_min = int16_t(m.min_disparity * 16);
  const int d_top = m.min_disparity + m.num_disparities;  // no disparity reaches this
  size_t rejected = 0;
  const auto drop = [&](int16_t& d, bool out) {
    rejected += out;
    d = out ? invalid : d;
  };
  for (int v = 0; v < H; ++v) {
    int16_t* d = disp16_.ptr<int16_t>(v);
    const int l_lo = std::max(0, view_lo_[0][size_t(v)] + view_reach_);
    const int l_hi = std::min(W - 1, view_hi_[0][size_t(v)] - view_reach_);
    const int r_lo = view_lo_[1][size_t(v)] + view_reach_, r_hi = view_hi_[1][size_t(v)] - view_reach_;
    if (l_lo > l_hi) {
      for (int u = 0; u < W; ++u) drop(d[u], d[u] >= d_min);
      continue;
    }
    for (int u = 0; u < l_lo; ++u) drop(d[u], d[u] >= d_min);
    for (int u = l_hi + 1; u < W; ++u) drop(d[u], d[u] >= d_min);
    // The right image's block is centred on u − d (in 1/16 px): only columns near its view's edges can
    // leave it.
    for (int u = l_lo; u <= std::min(l_hi, r_lo + d_top); ++u) drop(d[u], d[u] >= d_min && u * 16 - d[u] < r_lo * 16);
    for (int u = std::max(l_lo, r_hi + m.min_disparity); u <= l_hi; ++u) {
      drop(d[u], d[u] >= d_min && u * 16 - d[u] > r_hi * 16);
    }
  }
  return rejected;
}

DepthFrame StereoDepth::process(const cv::Mat& left, const cv::Mat& right, const Pose& T_c1_c2) {
  DepthFrame out;
  process(left, right, T_c1_c2, out);
  return out;
}

void StereoDepth::process(const cv::Mat& left, const cv::Mat& right, const Pose& T_c1_c2, DepthFrame& out) {
  out.maps_rebuilt = false;
  auto skip = [&](DepthStatus s, const std::string& msg) {
    out.status = s;
    out.message = msg;
  };
  const auto check_image = [](const cv::Mat& im, const PinholeCamera& cam, const char* name) -> std::string {
    if (im.empty()) return std::string(name) + " image is empty";
    if (im.type() != CV_8UC1) return std::string(name) + " image must be CV_8UC1 (mono8), got type " + std::to_string(im.type());
    if (im.cols != cam.width || im.rows != cam.height) {
      return std::string(name) + " image is " + std::to_string(im.cols) + "x" + std::to_string(im.rows) +
             ", camera expects " + std::to_string(cam.width) + "x" + std::to_string(cam.height);
    }
    return {};
  };
  std::string why = check_image(left, rig_.cam1, "left");
  if (why.empty()) why = check_image(right, rig_.cam2, "right");
  if (!why.empty()) return skip(DepthStatus::kBadInput, why);
  const double b = T_c1_c2.p.norm();
  if (!pose_finite(T_c1_c2) || !(b > 0.0)) return skip(DepthStatus::kBadPose, "T_c1_c2 is not a finite pose with a non-zero baseline");

  if (!have_maps_ || induced_shift_px(T_maps_, T_c1_c2) > opt_.rebuild_threshold_px) {
    // rebuild_maps() checks everything before touching members: on failure the old maps stay.
    if (!rebuild_maps(T_c1_c2, why)) return skip(DepthStatus::kBadGeometry, why);
    out.maps_rebuilt = true;
  }

  const MatcherOptions& m = opt_.matcher;
  const bool split = opt_.search.mode == DisparitySearch::kSplit;
  const MatcherOptions full = grid_full_pass(opt_.matcher, grid_rows_);
  const int pad = m.match_left_border ? full.min_disparity + full.num_disparities : 0;
  if (pad > 0) {
    // Remap into views of padded buffers whose left `pad` columns stay black.
    const int W = rig_.cam1.width, H = matched_rows();
    for (cv::Mat* p : {&padded_left_, &padded_right_}) {
      if (p->rows != H || p->cols != W + pad) *p = cv::Mat::zeros(H, W + pad, CV_8UC1);
    }
    rect_left_ = padded_left_.colRange(pad, pad + W);
    rect_right_ = padded_right_.colRange(pad, pad + W);
  }
  const cv::Mat* src_left = &left;
  const cv::Mat* src_right = &right;
  if (grid_rows_ != 1) {
    // Sampling every second row: a vertical [1 2 1]/4 first, so each sample is a mean over its rows
    // (bilinear alone weights the two nearest image rows by where the sample falls: aliasing).
    static const cv::Mat ky = (cv::Mat_<float>(3, 1) << 0.25f, 0.5f, 0.25f), kx = cv::Mat::ones(1, 1, CV_32F);
    cv::sepFilter2D(left, smooth_left_, -1, kx, ky);
    cv::sepFilter2D(right, smooth_right_, -1, kx, ky);
    src_left = &smooth_left_;
    src_right = &smooth_right_;
  }
  cv::remap(*src_left, rect_left_, map1x_, map1y_, cv::INTER_LINEAR);
  cv::remap(*src_right, rect_right_, map2x_, map2y_, cv::INTER_LINEAR);
  if (m.match_brightness) {
    // Means over the pixels both rectified images show (black = outside a camera's view), on every
    // kBrightnessRowStride-th row: a mean over tens of thousands of pixels, at a fraction of the cost.
    const auto rows = [](const cv::Mat& im) {
      return cv::Mat((im.rows + kBrightnessRowStride - 1) / kBrightnessRowStride, im.cols, im.type(), im.data,
                     im.step[0] * kBrightnessRowStride);
    };
    const cv::Mat l_rows = rows(rect_left_), r_rows = rows(rect_right_);
    cv::compare(l_rows, 0, both_, cv::CMP_GT);
    cv::compare(r_rows, 0, mask_, cv::CMP_GT);
    cv::bitwise_and(both_, mask_, both_);
    const double l = cv::mean(l_rows, both_)[0], r = cv::mean(r_rows, both_)[0];
    if (l > 0.0 && r > 0.0) rect_right_.convertTo(rect_right_, -1, l / r);
  }

  out.search = SearchInfo{};
  out.search.searched_disparities = full.num_disparities;
  out.search.row_binning = grid_rows_;
  if (opt_.post_filter == PostFilter::kWls) {
    match_wls();
  } else {
    if (opt_.search.mode == DisparitySearch::kAdaptive) out.search.searched_disparities = choose_range(out.search);
    match_full_width(pad, out.search);
  }
  if (split) match_near_half(out.search);
  out.search.view_edge_rejected = reject_view_edges();
  out.search.below_min_output = reject_small_disparities();
  choose_next_grid(out.search.coarse_row_gradient_px);

  disparity_to_depth(b, out);
  if (opt_.output_disparity) {
    ensure_exclusive(out.disparity_px, disp16_.rows, disp16_.cols, CV_32FC1);
    disp16_.convertTo(out.disparity_px, CV_32F, 1.0 / 16.0);
  } else {
    out.disparity_px.release();
  }
  const int searched_top = split ? m.min_disparity + m.num_disparities : full.min_disparity + out.search.searched_disparities;
  const float min_reported = std::max(float(m.min_disparity), float(opt_.min_output_disparity_px));
  out.disparity_info = {float(f_rect_), float(b), min_reported, float(searched_top - 1), 1.f / 16.f, roi_valid_};
  if (opt_.output_point_cloud) {
    ensure_exclusive(out.points_c1, out.depth_m.rows, out.depth_m.cols, CV_32FC3);
    for (int v = 0; v < out.depth_m.rows; ++v) {
      const float* z = out.depth_m.ptr<float>(v);
      const cv::Point2f* n = ray_xy_.data() + size_t(v) * out.depth_m.cols;
      cv::Vec3f* p = out.points_c1.ptr<cv::Vec3f>(v);
      for (int u = 0; u < out.depth_m.cols; ++u) {
        p[u] = {n[u].x * z[u], n[u].y * z[u], z[u]};  // NaN propagates
      }
    }
  } else {
    out.points_c1.release();
  }
  if (opt_.output_obstacle) summarise_obstacle(out);
  if (opt_.output_preview) {
    out.preview_bgr = colorize_depth(out.depth_m, opt_.preview_min_depth_m, opt_.preview_max_depth_m);
  } else {
    out.preview_bgr.release();
  }
  out.status = DepthStatus::kOk;
  out.message.clear();
}

void StereoDepth::match_full_width(int pad, SearchInfo& info) {
  const MatcherOptions full = grid_full_pass(opt_.matcher, grid_rows_);
  cv::StereoMatcher& matcher = grid_rows_ == 1 && every_row_matcher_ ? *every_row_matcher_ : *matcher_;
  const int range = info.searched_disparities;
  // The padded buffers hold `pad` black columns for the whole range; a shorter range needs fewer.
  const int used = pad > 0 ? std::max(0, full.min_disparity + range) : 0;
  const cv::Mat L = pad > 0 ? padded_left_.colRange(pad - used, padded_left_.cols) : rect_left_;
  const cv::Mat R = pad > 0 ? padded_right_.colRange(pad - used, padded_right_.cols) : rect_right_;
  if (matcher.getNumDisparities() != range) matcher.setNumDisparities(range);
  // Straight into disp16_ when nothing is cut off or brought back to every row.
  const bool binned = grid_rows_ != 1;
  cv::Mat& raw = binned ? binned_disp_ : used > 0 ? padded_disp_ : disp16_;
  matcher.compute(L, R, raw);
  if (range < full.num_disparities) {
    // A minimum on the range's upper edge (OpenCV reports it without sub-pixel refinement, at the last
    // disparity): the true disparity may lie beyond the range, so it is dropped rather than kept short.
    cv::compare(raw, (full.min_disparity + range - 1) * 16, mask_, cv::CMP_GE);
    info.range_edge_rejected = size_t(cv::countNonZero(mask_));
    raw.setTo(invalid_disparity16(opt_.matcher), mask_);
  }
  if (&raw == &disp16_) return;
  const cv::Mat valid = raw.colRange(used, raw.cols);
  if (!binned) {
    valid.copyTo(disp16_);  // continuous: disparity_to_depth indexes it
  } else {
    // Each binned row back to its image rows; disparities are in full-width pixels already.
    cv::resize(valid, disp16_, cv::Size(rig_.cam1.width, rig_.cam1.height), 0, 0, cv::INTER_NEAREST);
  }
}

int StereoDepth::choose_range(SearchInfo& info) {
  const MatcherOptions& m = opt_.matcher;
  const SearchOptions& s = opt_.search;
  const MatcherOptions c = coarse_pass_options(m, s);
  const int k = s.coarse_scale;
  const cv::Size size = coarse_size();
  const int pad = m.match_left_border ? std::max(0, c.min_disparity + c.num_disparities) : 0;
  for (cv::Mat* p : {&coarse_padded_left_, &coarse_padded_right_}) {
    if (p->rows != size.height || p->cols != size.width + pad) *p = cv::Mat::zeros(size.height, size.width + pad, CV_8UC1);
  }
  cv::Mat cl = coarse_padded_left_.colRange(pad, pad + size.width), cr = coarse_padded_right_.colRange(pad, pad + size.width);
  cv::resize(rect_left_, cl, size, 0, 0, cv::INTER_AREA);  // each coarse pixel the mean of what it covers
  cv::resize(rect_right_, cr, size, 0, 0, cv::INTER_AREA);
  coarse_matcher_->compute(coarse_padded_left_, coarse_padded_right_, coarse_disp_);
  // Histogram of the valid coarse disparities [coarse px], without blocks that leave a camera's view
  // (the phantom matches of reject_view_edges(), which would only widen the range). A coarse block
  // spans many image rows, so here every row it covers counts: its step along a slanted bottom edge
  // matches too.
  const int reach = block_reach(c, c.block_size) * k, H = rig_.cam1.height;
  hist_.assign(size_t(c.num_disparities), 0);
  for (int r = 0; r < size.height; ++r) {
    const int16_t* d = coarse_disp_.ptr<int16_t>(r) + pad;
    int l_lo = 0, l_hi = rig_.cam1.width - 1, r_lo = 0, r_hi = l_hi;
    for (int v = std::max(0, r * k - reach); v <= std::min(H - 1, r * k + k - 1 + reach); ++v) {
      l_lo = std::max(l_lo, view_lo_[0][size_t(v)]);
      l_hi = std::min(l_hi, view_hi_[0][size_t(v)]);
      r_lo = std::max(r_lo, view_lo_[1][size_t(v)]);
      r_hi = std::min(r_hi, view_hi_[1][size_t(v)]);
    }
    l_lo += reach, l_hi -= reach, r_lo += reach, r_hi -= reach;
    for (int uc = 0; uc < size.width; ++uc) {
      const int i = (d[uc] >> 4) - c.min_disparity;  // floor of the coarse disparity, from the range's start
      if (d[uc] < c.min_disparity * 16 || i >= c.num_disparities) continue;
      const int u = uc * k + k / 2, ur = u - (d[uc] * k) / 16;
      if (u < l_lo || u > l_hi || ur < r_lo || ur > r_hi) continue;
      ++hist_[size_t(i)];
    }
  }
  if (opt_.near_ground_active()) info.coarse_row_gradient_px = coarse_row_gradient(pad);  // its only reader
  int support = 0, top = -1;
  for (int i = c.num_disparities - 1; i >= 0 && top < 0; --i) {
    support += hist_[size_t(i)];
    if (support >= s.coarse_min_pixels) top = i + c.min_disparity;
  }
  const MatcherOptions full = full_pass_options(m, s);
  if (top < 0) {
    info.coarse_max_px = -1;
    return std::min(s.min_range_px, full.num_disparities);
  }
  info.coarse_max_px = (top + 1) * k;  // the coarse pixel [top, top + 1) in full-resolution px
  const int need = info.coarse_max_px + s.range_margin_px - full.min_disparity;
  return std::clamp((need + 15) / 16 * 16, std::min(s.min_range_px, full.num_disparities), full.num_disparities);
}

double StereoDepth::coarse_row_gradient(int pad) {
  // Pairs of valid coarse disparities kRowGap coarse rows apart in the same column; the change per
  // image row is (d1 - d0) / 16 coarse px x k full px / (kRowGap k image rows). The mean of the middle
  // half of the changes: robust to obstacles' edges, and finer than one median of 1/16-px steps.
  constexpr int kRowGap = 4;
  constexpr size_t kMinSamples = 64;
  const MatcherOptions c = coarse_pass_options(opt_.matcher, opt_.search);
  const int16_t invalid_below = int16_t(c.min_disparity * 16);
  // The changes are whole 1/16-px steps within +-16 x the coarse range: counted in a histogram, whose
  // middle half is summed exactly (the same multiset a sort would give, in O(n)).
  const int span = 16 * c.num_disparities;
  gradient_histogram_.assign(size_t(2 * span + 1), 0);
  size_t n = 0;
  for (int r = 0; r + kRowGap < coarse_disp_.rows; ++r) {
    const int16_t* d0 = coarse_disp_.ptr<int16_t>(r) + pad;
    const int16_t* d1 = coarse_disp_.ptr<int16_t>(r + kRowGap) + pad;
    for (int u = 0; u + pad < coarse_disp_.cols; ++u) {
      if (d0[u] >= invalid_below && d1[u] >= invalid_below) {
        ++gradient_histogram_[size_t(std::clamp(d1[u] - d0[u], -span, span) + span)];
        ++n;
      }
    }
  }
  if (n < kMinSamples) return std::numeric_limits<double>::quiet_NaN();
  // Sorted positions [n/4, 3n/4): each bin contributes the part of its run inside them.
  const size_t lo = n / 4, hi = (3 * n) / 4;
  size_t at = 0;
  double sum = 0.0;
  for (size_t b = 0; b < gradient_histogram_.size() && at < hi; ++b) {
    const size_t end = at + gradient_histogram_[b];
    const size_t inside = std::min(end, hi) - std::min(std::max(at, lo), std::min(end, hi));
    sum += double(inside) * (double(b) - span);
    at = end;
  }
  return sum / double(hi - lo) / (16.0 * kRowGap);
}

void StereoDepth::make_half_pair(int pad) {
  // Half of the full grid in both directions (binned rows are halved already).
  const int w = (rect_left_.cols + 1) / 2, h = (rig_.cam1.height + 1) / 2;
  for (cv::Mat* p : {&half_padded_left_, &half_padded_right_}) {
    if (p->rows != h || p->cols != w + pad) *p = cv::Mat::zeros(h, w + pad, CV_8UC1);
  }
  half_left_ = half_padded_left_.colRange(pad, pad + w);
  half_right_ = half_padded_right_.colRange(pad, pad + w);
  // INTER_AREA: each half-resolution pixel the mean of its 2×2 (no aliasing of the texture).
  cv::resize(rect_left_, half_left_, half_left_.size(), 0, 0, cv::INTER_AREA);
  cv::resize(rect_right_, half_right_, half_right_.size(), 0, 0, cv::INTER_AREA);
}

void StereoDepth::match_wls() {
  const MatcherOptions& m = opt_.matcher;
  const WlsOptions& w = opt_.wls;
  const MatcherOptions mo = wls_pass_options(m, w);
  const int W = rig_.cam1.width, H = rig_.cam1.height;
  const int pad = m.match_left_border ? mo.min_disparity + mo.num_disparities : 0;
  cv::Mat L, R;
  if (w.match_scale == 2) {
    make_half_pair(pad);
    L = half_padded_left_;
    R = half_padded_right_;
  } else if (m.match_left_border) {
    L = padded_left_;
    R = padded_right_;
  } else {
    L = rect_left_;
    R = rect_right_;
  }
  matcher_->compute(L, R, padded_disp_);
  wls_->run(L, R, padded_disp_, wls_filtered_, wls_confidence_);
  // Pixels whose neighbourhood had too little left-right-consistent support: invalid, not interpolated.
  cv::boxFilter(wls_confidence_, wls_support_, CV_32F, cv::Size(w.support_window_px, w.support_window_px));
  cv::compare(wls_support_, w.min_support * 255.0, mask_, cv::CMP_LT);
  wls_filtered_.setTo(invalid_disparity16(m), mask_);
  const cv::Mat valid = wls_filtered_.colRange(pad, wls_filtered_.cols);
  if (w.match_scale == 2) {
    cv::resize(valid, disp16_, cv::Size(W, H), 0, 0, cv::INTER_NEAREST);
    cv::add(disp16_, disp16_, disp16_);  // half-resolution px -> full-resolution px
  } else {
    valid.copyTo(disp16_);
  }
}

void StereoDepth::match_near_half(SearchInfo& info) {
  const MatcherOptions& m = opt_.matcher;
  const MatcherOptions near = near_pass_options(m, opt_.search);
  const int W = rig_.cam1.width, H = rig_.cam1.height;
  const int pad = m.match_left_border ? near.min_disparity + near.num_disparities : 0;
  // One StereoBM call over the whole half-resolution pair.
  make_half_pair(pad);
  near_matcher_->compute(half_padded_left_, half_padded_right_, half_padded_disp_);
  const int w = half_left_.cols;
  half_disp_ = half_padded_disp_.colRange(pad, pad + w);
  // Back to the full-resolution grid (each half pixel covers 2×2) and to full-resolution pixels (×2).
  cv::resize(half_disp_, near_up_, cv::Size(W, H), 0, 0, cv::INTER_NEAREST);
  cv::add(near_up_, near_up_, near_up_);

  const int split16 = opt_.search.split_disparity_px * 16;
  // A full-resolution minimum on the far range's near edge (OpenCV reports it without sub-pixel
  // refinement, exactly at (split - 1)·16): the true disparity may lie beyond it, so it is never kept
  // (never clamped to the edge). Such a pixel takes the half-resolution result instead, invalid or not
  // (that pass's invalid values stay below min_disparity·16).
  cv::compare(disp16_, split16 - 16, mask_, cv::CMP_GE);
  info.far_edge_rejected = size_t(cv::countNonZero(mask_));
  near_up_.copyTo(disp16_, mask_);
  if (opt_.search.far_agreement_px >= 0.0) {
    // The far pass's disparity stands only where the whole-range half-resolution pass agrees with it.
    cv::absdiff(disp16_, near_up_, hole_);
    cv::compare(hole_, opt_.search.far_agreement_px * 16.0, mask_, cv::CMP_GT);
    cv::compare(disp16_, m.min_disparity * 16, hole_, cv::CMP_GE);  // valid in the far pass
    cv::bitwise_and(mask_, hole_, mask_);
    info.far_disagreeing = size_t(cv::countNonZero(mask_));
    disp16_.setTo(invalid_disparity16(m), mask_);
  }
  // Near pixels: whatever the far pass found, a half-resolution disparity >= the split wins.
  cv::compare(near_up_, split16, mask_, cv::CMP_GE);
  info.near_from_half = size_t(cv::countNonZero(mask_));
  near_up_.copyTo(disp16_, mask_);
  if (opt_.search.fill_from_half) {
    // Holes the far pass left take a valid half-resolution disparity (below the split, at half precision).
    cv::compare(disp16_, std::max(1, m.min_disparity) * 16, hole_, cv::CMP_LT);
    cv::compare(near_up_, std::max(1, m.min_disparity) * 16, mask_, cv::CMP_GE);
    cv::bitwise_and(hole_, mask_, mask_);
    info.filled_from_half = size_t(cv::countNonZero(mask_));
    near_up_.copyTo(disp16_, mask_);
  }
  info.split = true;
}

void StereoDepth::disparity_to_depth(double baseline_m, DepthFrame& out) const {
  const int W = rig_.cam1.width, H = rig_.cam1.height;
  ensure_exclusive(out.depth_m, H, W, CV_32FC1);
  const int16_t* d16 = disp16_.ptr<int16_t>();
  const int16_t d_min = int16_t(std::max(1, opt_.matcher.min_disparity * 16));  // d <= 0: no finite depth
  const float scale = float(baseline_m * 16.0);  // disparities are fixed-point ×16
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::Mat& depth = out.depth_m;
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      float* z = depth.ptr<float>(v);
      const int32_t* idx = inv_index_.data() + size_t(v) * W;
      const float* k = inv_k_.data() + size_t(v) * W;
      for (int u = 0; u < W; ++u) {
        const int16_t d = idx[u] >= 0 ? d16[idx[u]] : int16_t(-1);
        z[u] = d >= d_min ? scale * k[u] / float(d) : nan;
      }
    }
  }, 8);
}

void StereoDepth::summarise_obstacle(DepthFrame& out) const {
  const ObstacleOptions& o = opt_.obstacle;
  const cv::Mat& depth = out.depth_m;
  ObstacleSummary s;
  const int rw = std::max(1, int(std::lround(depth.cols * o.roi_width_fraction)));
  const int rh = std::max(1, int(std::lround(depth.rows * o.roi_height_fraction)));
  s.roi = cv::Rect((depth.cols - rw) / 2, (depth.rows - rh) / 2, rw, rh);
  std::vector<std::pair<float, int>> samples;
  samples.reserve(size_t(rw / o.sample_stride + 1) * (rh / o.sample_stride + 1));
  size_t n_roi = 0, n_image = 0, n_image_valid = 0;
  for (int v = 0; v < depth.rows; v += o.sample_stride) {
    const float* z = depth.ptr<float>(v);
    const bool in_rows = v >= s.roi.y && v < s.roi.y + s.roi.height;
    for (int u = 0; u < depth.cols; u += o.sample_stride) {
      const bool valid = std::isfinite(z[u]);
      ++n_image;
      n_image_valid += valid;
      if (in_rows && u >= s.roi.x && u < s.roi.x + s.roi.width) {
        ++n_roi;
        if (valid) samples.emplace_back(z[u], v * depth.cols + u);
      }
    }
  }
  s.valid_fraction_image = n_image ? double(n_image_valid) / n_image : 0.0;
  s.valid_fraction_roi = n_roi ? double(samples.size()) / n_roi : 0.0;
  if (!samples.empty()) {
    const size_t k = std::min(samples.size() - 1, size_t(o.nearest_percentile * (samples.size() - 1) + 0.5));
    std::nth_element(samples.begin(), samples.begin() + k, samples.end());
    const auto nearest = samples[k];
    const size_t mid = samples.size() / 2;
    std::nth_element(samples.begin(), samples.begin() + mid, samples.end());
    s.median_depth_m = samples[mid].first;
    s.nearest_depth_m = nearest.first;
    const cv::Point2f& n = ray_xy_[size_t(nearest.second)];
    const double x = n.x, y = n.y;
    s.azimuth_rad = std::atan2(x, 1.0);
    s.elevation_rad = std::atan2(-y, std::hypot(x, 1.0));
    s.valid = s.valid_fraction_roi >= o.min_valid_fraction;
  }
  out.obstacle = s;
}

cv::Mat colorize_depth(const cv::Mat& depth_m, double min_depth_m, double max_depth_m) {
  CV_Assert(depth_m.type() == CV_32FC1 && min_depth_m > 0 && max_depth_m > min_depth_m);
  // Inverse depth spreads the near range (what matters for avoidance) over the colour scale; whole-image
  // OpenCV operations (vectorised), the conversion to 8 bits clamps to the scale.
  const double inv_lo = 1.0 / max_depth_m, inv_hi = 1.0 / min_depth_m;
  cv::Mat inv, gray, valid;
  cv::divide(1.0, depth_m, inv);
  inv.convertTo(gray, CV_8U, 255.0 / (inv_hi - inv_lo), -255.0 * inv_lo / (inv_hi - inv_lo));
  // Shown: finite and > 0 (NaN, ±inf, 0 and negative depths are black).
  cv::inRange(depth_m, std::numeric_limits<float>::denorm_min(), std::numeric_limits<float>::max(), valid);
  const cv::Mat invalid = valid == 0;
  cv::Mat bgr;
  cv::applyColorMap(gray, bgr, cv::COLORMAP_JET);
  bgr.setTo(cv::Scalar::all(0), invalid);
  return bgr;
}

}  // namespace flexstereo::depth
