#pragma once
// Depth of the left camera from a stereo pair whose relative pose T_c1_c2 varies (the flexing wing).
// Knows OpenCV, nothing of DDS (like image_pipeline's StereoProcessor). Pipeline per frame:
//   undistort (radtan or equidistant, from the cameras) and rectify in one remap: cv::stereoRectify (or
//   cv::fisheye::stereoRectify) with R, t of x2 = R x1 + t, i.e. T_c2_c1 = T_c1_c2^-1, maps cached and
//   rebuilt only when the pose moved by more than `rebuild_threshold_px` of induced epipolar shift;
//   StereoBM (paper) or SGBM on the rectified pair; z_rect = f·b/d; mapped back to the ORIGINAL left
//   camera pixel grid through a precomputed inverse map (docs/depth.md), NaN where invalid.
#include <cstdint>
#include <memory>
#include <limits>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "flexstereo/common/camera.hpp"
#include "flexstereo/common/config.hpp"

namespace flexstereo::depth {

enum class MatcherType { kBM, kSGBM };

/// Block-matching parameters, named like stereo_image_proc's disparity node. Texture, uniqueness and
/// speckle defaults are stricter than stereo_image_proc's (10, 15, 100/4): at 100+ m a false match costs
/// tens of metres, so fewer but reliable matches win (measured on the default flight, docs/depth.md).
struct MatcherOptions {
  MatcherType type = MatcherType::kBM;  // paper: StereoBM
  int prefilter_type = cv::StereoBM::PREFILTER_XSOBEL;  // BM only (0 normalized response, 1 x-Sobel)
  int prefilter_size = 9;      // BM only, odd 5..255
  int prefilter_cap = 31;      // 1..63
  int block_size = 15;         // correlation window, odd (BM 5..255, SGBM 1..)
  int min_disparity = 0;       // px
  int num_disparities = 128;   // px, multiple of 16 (paper overlap disparities 12..140)
  int texture_threshold = 80;  // BM only
  int uniqueness_ratio = 50;   // percent
  int speckle_size = 200;      // px, 0 disables speckle filtering
  int speckle_range = 2;       // px
  int disp12_max_diff = 1;     // px, <0 disables the left-right check
  int sgbm_p1 = 200;           // SGBM smoothness penalties (stereo_image_proc defaults)
  int sgbm_p2 = 400;
  std::string sgbm_mode = "sgbm";  // sgbm | hh | 3way
  // OpenCV's matchers leave the left min_disparity + num_disparities columns invalid (the full search
  // would leave the right image). With this, the rectified pair is padded on the left by that many black
  // columns, so those pixels are matched over the disparities that stay inside the right image (black
  // has no texture to match). Costs that share of width in matching time.
  bool match_left_border = false;
  // Scale the rectified right image so its mean brightness equals the left's (over the pixels both
  // show): cameras that expose or amplify differently otherwise bias every block cost.
  bool match_brightness = false;
};

/// Central region of interest for the obstacle summary, as fractions of the left image.
struct ObstacleOptions {
  double roi_width_fraction = 0.5;
  double roi_height_fraction = 0.5;
  double nearest_percentile = 0.02;   // robust "nearest": this quantile of valid ROI depths
  double min_valid_fraction = 0.05;   // summary valid only if this fraction of the ROI has depth
  int sample_stride = 2;              // every Nth pixel in x and y (cost, not accuracy)
};

/// Which disparities are searched at which resolution (docs/depth.md, "Disparity search").
enum class DisparitySearch {
  kFull,   // every disparity of [min_disparity, min_disparity + num_disparities) at full resolution
  kSplit,  // far range [min_disparity, split_disparity_px) at full resolution; the whole range at half
           // resolution, whose disparities >= split_disparity_px win (a near pixel is never placed far)
  kAdaptive,  // every frame, a pass at 1/coarse_scale resolution over the whole range finds the largest
              // disparity the scene has; the full-resolution pass searches only up to it plus a margin
};

struct SearchOptions {
  DisparitySearch mode = DisparitySearch::kFull;
  int split_disparity_px = 32;      // split: full-resolution range ends here; multiple of 16 above min_disparity
  int near_window_size = 9;         // split: BM window of the half-resolution pass (odd, 5..255)
  double near_texture_scale = 1.0;  // split: half-resolution texture_threshold = this × texture_threshold
  // split: a full-resolution (far) disparity is kept only where the half-resolution pass found one within
  // this many px of it: the far pass never sees the near disparities, so a near pixel can find a wrong
  // minimum there that passes its uniqueness test; the half-resolution pass saw the whole range. < 0: off.
  double far_agreement_px = 2.0;
  // split: pixels the full-resolution pass leaves invalid take a valid half-resolution disparity of any
  // range (coverage at half the precision there).
  bool fill_from_half = false;
  // adaptive: the coarse pass matches the rectified pair shrunk by coarse_scale in both directions
  // (INTER_AREA) over the whole range, with a coarse_window_size block (coarse pixels) and the matcher's
  // other thresholds. The full-resolution range then ends range_margin_px above the largest disparity
  // that at least coarse_min_pixels coarse pixels reach, rounded up to a multiple of 16 and at least
  // min_range_px; a full-resolution minimum on that range's upper edge is dropped (the true one may lie
  // beyond it). A coarse pixel that is too near only costs time; one too far could hide an obstacle, so
  // the margin and the support are on the safe side.
  int coarse_scale = 4;
  int coarse_window_size = 7;
  int coarse_min_pixels = 8;
  int range_margin_px = 8;
  int min_range_px = 32;
  // 2: the full-width pass (split: the far pass) matches the rows averaged in pairs (the rectification
  // samples each pair's centre). The disparity is horizontal, so its precision is kept while half the
  // pixels are matched; the window then spans twice as many image rows, and each binned row's
  // disparity serves both of its rows. 1: off.
  int row_binning = 1;
  // adaptive with row_binning 2 and bm (else inactive, DepthOptions::near_ground_active): every row is
  // matched while the ground is near. Binning averages the
  // block over 2 x window image rows, across which a near ground's disparity changes by more than the
  // matcher tolerates (about baseline / height px per row). The change across the binned block, from
  // the coarse pass (the same on either grid), switches the next pair to every row above
  // enter_spread_px and back below leave_spread_px, with the every-row block and uniqueness test.
  struct NearGround {
    bool enabled = false;
    double enter_spread_px = 2.0;
    double leave_spread_px = 1.8;
    int window_size = 15;
    int uniqueness_ratio = 50;
  } near_ground;
};

/// Post-filter of the matcher's disparity (docs/depth.md, "Quality mode").
enum class PostFilter {
  kNone,
  kWls,  // OpenCV ximgproc's DisparityWLSFilter: left and right disparities, left-right confidence,
         // edge-aware weighted least squares guided by the rectified left image
};

struct WlsOptions {
  double lambda = 8000.0;     // regularisation (smoothness) of the weighted least squares
  double sigma_color = 1.5;   // how strongly guide-image edges stop the smoothing
  int lrc_threshold = 24;     // left-right consistency threshold [1/16 px] of the confidence
  int match_scale = 2;        // match and filter at 1/match_scale resolution (1 or 2), back by nearest
  int support_window_px = 9;  // window (match resolution, odd) over which the confidence is averaged ...
  double min_support = 0.5;   // ... invalid where that mean confidence is below this fraction of full
};

/// What the last frame's disparity search did, for diagnostics and tests.
struct SearchInfo {
  // Matches whose block reaches outside either camera's view (the black a rectification leaves): the
  // step from black to image is a strong edge that matches the other image's step, a phantom match.
  size_t view_edge_rejected = 0;
  int searched_disparities = 0;  // the full-resolution pass's range this frame (adaptive: the coarse pass's choice)
  int coarse_max_px = -1;        // adaptive: the largest supported coarse disparity [full-resolution px], -1: none
  size_t range_edge_rejected = 0;  // adaptive: minima on the searched range's upper edge, dropped
  // near_ground: rate [px per image row] at which the coarse pass's disparity grows down the image (the
  // same on either row grid; over level ground about baseline / height), NaN: too few samples or off.
  double coarse_row_gradient_px = std::numeric_limits<double>::quiet_NaN();
  int row_binning = 1;  // the rows this pair was matched with (near_ground: chosen from the pair before)
  bool split = false;
  size_t near_from_half = 0;    // rectified pixels given the half-resolution disparity (>= split)
  size_t filled_from_half = 0;  // fill_from_half: pixels below the split filled from the half-resolution pass
  size_t far_disagreeing = 0;   // far-pass disparities dropped: the half-resolution pass disagreed or had none
  size_t far_edge_rejected = 0; // full-resolution minima on the far range's near edge (half resolution's result instead)
  size_t below_min_output = 0;  // matched disparities dropped below min_output_disparity_px
};

struct DepthOptions {
  MatcherOptions matcher;
  SearchOptions search;
  PostFilter post_filter = PostFilter::kNone;
  WlsOptions wls;
  ObstacleOptions obstacle;
  /// stereoRectify free scaling: 0 = rectified images show only valid pixels (zoomed, no black border;
  /// the overlap is all stereo can use), 1 = all source pixels kept, -1 = OpenCV default.
  double rectify_alpha = 0.0;
  /// Rebuild rectification maps when f·(|Δrotation| + |Δbaseline direction|) exceeds this [px].
  double rebuild_threshold_px = 0.1;
  /// The remap tables are interpolated from exact nodes within this error [px] (rectify_map.hpp); 0: exact
  /// at every pixel.
  double rectify_map_tolerance_px = 0.025;
  /// Disparities below this [px] are invalid in every output; 0: off. A depth's error grows as z²: with
  /// a matcher's disparity noise σ_d its relative error is σ_d / d (docs/depth.md, "Quality mode").
  double min_output_disparity_px = 0.0;
  bool output_disparity = true;    // float disparity for stereo_msgs/DisparityImage
  bool output_point_cloud = false; // xyz float32 in c1, organised like the left image
  bool output_obstacle = true;
  bool output_preview = false;     // colour-mapped inverse depth (CV_8UC3, BGR)
  double preview_min_depth_m = 5.0;     // colour scale of the preview (inverse depth, clamped)
  double preview_max_depth_m = 500.0;

  static DepthOptions from_config(const ConfigNode& c);  // keys as in bringup/params/depth.yaml
  /// Throws std::invalid_argument naming the field when a value would make OpenCV assert.
  void validate() const;
  std::string summary() const;  // one line per parameter, printed at start
  /// search.near_ground is enabled and applies: adaptive search, row_binning 2, bm, no post-filter.
  bool near_ground_active() const;
};

enum class DepthStatus { kOk, kBadInput, kBadPose, kBadGeometry };
const char* to_string(DepthStatus s);

/// Nearest obstacle in the central ROI; angles in the left optical frame (x right, y down, z forward):
/// azimuth = atan2(x, z) (positive right), elevation = atan2(-y, hypot(x, z)) (positive up).
struct ObstacleSummary {
  bool valid = false;
  double nearest_depth_m = NAN;   // `nearest_percentile` quantile of ROI z depths
  double azimuth_rad = NAN, elevation_rad = NAN;
  double median_depth_m = NAN;    // ROI
  double valid_fraction_image = 0.0, valid_fraction_roi = 0.0;
  cv::Rect roi;
};

/// What stereo_msgs/DisparityImage needs besides the image.
struct DisparityInfo {
  float f = 0.f;             // rectified focal length [px]
  float t = 0.f;             // rectified baseline [m]
  float min_disparity = 0.f, max_disparity = 0.f;
  float delta_d = 1.f / 16.f;
  cv::Rect valid_window;     // in the rectified image
};

/// Output of one frame. Buffers are reused by the next process() call unless you hold a reference to
/// them (then fresh ones are allocated), so keeping a cv::Mat from here is always safe.
struct DepthFrame {
  DepthStatus status = DepthStatus::kBadInput;
  std::string message;            // why a frame was skipped
  cv::Mat depth_m;                // CV_32FC1, original left image grid, z in c1 [m], NaN = invalid
  cv::Mat disparity_px;           // CV_32FC1, rectified left grid; < min_disparity = invalid (ROS)
  DisparityInfo disparity_info;
  cv::Mat points_c1;              // CV_32FC3 (x, y, z) in c1 [m], NaN = invalid (if requested)
  cv::Mat preview_bgr;            // CV_8UC3 (if requested)
  ObstacleSummary obstacle;       // (if requested)
  SearchInfo search;              // what the disparity search did
  bool maps_rebuilt = false;
  bool ok() const { return status == DepthStatus::kOk; }
};

namespace wls {
class Filter;  // the WLS plugin's filter (src/wls_plugin.hpp)
}

class StereoDepth {
 public:
  StereoDepth(const StereoRig& rig, const DepthOptions& options);
  ~StereoDepth();
  StereoDepth(StereoDepth&&) noexcept;
  StereoDepth& operator=(StereoDepth&&) noexcept;

  /// left/right CV_8UC1 of the rig's camera sizes; T_c1_c2 the (estimated) pose for this pair.
  /// Never throws for bad frames: status/message say why, and the cached state is kept.
  void process(const cv::Mat& left, const cv::Mat& right, const Pose& T_c1_c2, DepthFrame& out);
  DepthFrame process(const cv::Mat& left, const cv::Mat& right, const Pose& T_c1_c2);

  /// Changes the matcher's thresholds between frames: uniqueness_ratio, speckle_size, speckle_range,
  /// texture_threshold (BM) and disp12_max_diff, what OpenCV's matcher applies without new maps or
  /// buffers. Throws std::invalid_argument naming the field when `m` differs in anything else (type,
  /// window, disparities, pre-filter, SGBM penalties, padding) or a threshold is negative (but
  /// disp12_max_diff, where < 0 switches the check off); the matcher is then unchanged.
  void set_matcher_thresholds(const MatcherOptions& m);
  /// Whether process() fills DepthFrame::disparity_px (a conversion of every pixel, for a reader only).
  void set_output_disparity(bool on) { opt_.output_disparity = on; }
  /// Epipolar shift [px] that switching the maps from `a` to `b` would correct (rebuild criterion).
  double induced_shift_px(const Pose& a, const Pose& b) const;

  const DepthOptions& options() const { return opt_; }
  /// The rectified pair as the matcher saw it: with row_binning 2 its rows are binned (half height),
  /// and rectified_P1() is its projection.
  const cv::Mat& rectified_left() const { return rect_left_; }
  const cv::Mat& rectified_right() const { return rect_right_; }
  const cv::Matx33d& R1() const { return R1_; }  // rotation c1 -> rectified left frame
  const cv::Matx34d& P1() const { return P1_; }   // full rectified grid: disparity and depth images
  cv::Matx34d rectified_P1() const;               // the grid of rectified_left()
  int map_rebuilds() const { return rebuilds_; }

 private:
  bool rebuild_maps(const Pose& T_c1_c2, std::string& why);
  int matched_rows() const;  // rows of the rectified pair the matcher sees (row_binning)
  /// `base` as the grid of `rows` matches with it (near_ground: its window and uniqueness on every row).
  MatcherOptions grid_matcher(const MatcherOptions& base, int rows) const;
  /// full_pass_options() of grid_matcher(base, rows) on that grid.
  MatcherOptions grid_full_pass(const MatcherOptions& base, int rows) const;
  /// near_ground: the grid of the next pair from this pair's coarse row gradient (hysteresis).
  void choose_next_grid(double coarse_row_gradient_px);
  cv::Size coarse_size() const;  // adaptive: the coarse pair's size (the image shrunk by coarse_scale, rounded up)
  void disparity_to_depth(double baseline_m, DepthFrame& out) const;
  void summarise_obstacle(DepthFrame& out) const;
  /// split: half-resolution pass over the whole range, merged into disp16_ (the full-resolution far pass).
  void match_near_half(SearchInfo& info);
  /// INTER_AREA half-resolution pair into the half_padded_* buffers (left-padded by `pad` black columns).
  void make_half_pair(int pad);
  /// post_filter wls: left and right disparities, filtered, low-confidence pixels invalid, into disp16_.
  void match_wls();
  /// The full-width pass over the rectified pair (its buffers padded by `pad` for the whole range) into
  /// disp16_, rows binned or not, over info.searched_disparities (adaptive: edge minima dropped).
  void match_full_width(int pad, SearchInfo& info);
  /// Per image row, the columns of each rectified image whose matching block (and pre-filter) stays
  /// inside that camera's view along the row: from the maps, shrunk by the block's reach.
  void find_view_limits();
  /// Invalidates disparities whose block in the left or the right image leaves its view.
  size_t reject_view_edges();
  /// Invalidates disparities below min_output_disparity_px; returns how many.
  size_t reject_small_disparities();
  /// adaptive: the coarse pass over the whole range; returns the full-resolution range to search.
  int choose_range(SearchInfo& info);
  double coarse_row_gradient(int pad);  // SearchInfo::coarse_row_gradient_px of the coarse pass just run

  StereoRig rig_;
  DepthOptions opt_;
  cv::Ptr<cv::StereoMatcher> matcher_;       // split: the full-resolution far pass
  cv::Ptr<cv::StereoMatcher> near_matcher_;  // split: the half-resolution pass
  cv::Ptr<cv::StereoMatcher> coarse_matcher_;  // adaptive: the coarse pass
  cv::Ptr<cv::StereoMatcher> every_row_matcher_;  // near_ground: the full-width pass on every row
  int grid_rows_ = 1;  // row binning of the maps and the pass in use (near_ground switches it)
  std::unique_ptr<wls::Filter> wls_;         // wls: the plugin's right matcher + DisparityWLSFilter
  bool have_maps_ = false;
  Pose T_maps_;                         // pose the maps were built for
  cv::Mat map1x_, map1y_, map2x_, map2y_;  // CV_16SC2 + CV_16UC1 fixed-point maps
  cv::Matx33d R1_ = cv::Matx33d::eye();
  cv::Matx34d P1_;
  double f_rect_ = 0.0;
  cv::Rect roi_valid_;
  // Inverse map: for each original left pixel, the rectified pixel index (-1 = outside) and the factor
  // k = f_rect / s with s the z of R1·K1⁻¹[u v 1]ᵀ, so z_c1 = b·k / d (docs/depth.md).
  std::vector<int32_t> inv_index_;
  std::vector<float> inv_k_;
  // find_view_limits(): per image row, [view_lo_, view_hi_] of the left (0) and the right (1) image.
  std::vector<int> view_lo_[2], view_hi_[2];
  int view_reach_ = 0;     // the block's reach [px] reject_view_edges() keeps from the view's edge
  std::vector<int> hist_;  // adaptive: coarse disparity histogram
  std::vector<uint32_t> gradient_histogram_;  // adaptive: coarse row-to-row disparity changes (coarse_row_gradient)
  // Undistorted normalised ray (x/z, y/z) of every raw left pixel (row-major); NaN where the lens model
  // has no inverse. Fixed by the calibration, computed once.
  std::vector<cv::Point2f> ray_xy_;
  cv::Mat rect_left_, rect_right_, disp16_;
  cv::Mat padded_left_, padded_right_, padded_disp_;  // match_left_border: rect_* are views into padded_*
  cv::Mat both_;                                       // match_brightness: pixels both images show
  cv::Mat smooth_left_, smooth_right_, binned_disp_;   // row_binning 2: raw images smoothed vertically, disparity
  cv::Mat half_padded_left_, half_padded_right_, half_padded_disp_, half_left_, half_right_, half_disp_;  // split
  cv::Mat near_up_, mask_, hole_;                                                                        // split merge
  cv::Mat coarse_padded_left_, coarse_padded_right_, coarse_disp_;                                       // adaptive
  cv::Mat wls_filtered_, wls_confidence_, wls_support_;                                                  // wls
  int rebuilds_ = 0;
};

/// Whether post_filter wls can run here: its plugin (libflexstereo_depth_wls.so, OpenCV contrib's
/// ximgproc) loads; else false with the reason in `why`, and validate() refuses wls with it.
bool wls_available(std::string* why = nullptr);

/// The OpenCV matcher for these options (also what "bare OpenCV" comparisons use).
cv::Ptr<cv::StereoMatcher> create_matcher(const MatcherOptions& m);
/// The matchers of a disparity search: full resolution (split: [min_disparity, split_disparity_px); speckle
/// area / row_binning) and,
/// for split, the half-resolution pass over the whole range halved (rounded up to a multiple of 16),
/// `near_window_size`, texture × `near_texture_scale`, speckle area / 4, disparities in half-resolution px.
MatcherOptions full_pass_options(const MatcherOptions& m, const SearchOptions& s);
MatcherOptions near_pass_options(const MatcherOptions& m, const SearchOptions& s);
/// adaptive: the coarse pass, the whole range in coarse pixels (rounded out to a multiple of 16),
/// `coarse_window_size`, speckle area / coarse_scale².
MatcherOptions coarse_pass_options(const MatcherOptions& m, const SearchOptions& s);
/// The matcher of post_filter wls (match_scale 2: the range halved as for split's half-resolution pass).
MatcherOptions wls_pass_options(const MatcherOptions& m, const WlsOptions& w);

/// Runs a throw-away stage with `options` on a synthetic textured pair of `size` (the paper's rig, no
/// toe-in, its cameras scaled to it; disparity 8 px): a first pair, then one with the maps rebuilt. What a process sets up
/// lazily on its first pair (OpenCV's thread pool and code paths, first touches of the stage's large
/// buffers) is then done before a real one arrives; with freed memory kept by the allocator (the launch
/// runtime's `retain_memory`) the real stage's buffers reuse these pages. Returns the last frame (for a
/// caller that also warms its outputs) and the wall time in `ms`. Throws std::invalid_argument as the
/// StereoDepth constructor does.
DepthFrame warm_up(const DepthOptions& options, cv::Size size, double* ms = nullptr);

/// Colour-mapped inverse depth (JET, near = red), NaN black; used for the preview and the reports.
cv::Mat colorize_depth(const cv::Mat& depth_m, double min_depth_m, double max_depth_m);

}  // namespace flexstereo::depth
