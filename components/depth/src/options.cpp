// DepthOptions: YAML loading (bringup/params/depth.yaml), validation and the start-up summary.
#include <sstream>
#include <stdexcept>

#include "flexstereo/depth/stereo_depth.hpp"

namespace flexstereo::depth {

DepthOptions DepthOptions::from_config(const ConfigNode& c) {
  DepthOptions o;
  MatcherOptions& m = o.matcher;
  const std::string algo = c.get<std::string>("stereo_algorithm", "bm");
  if (algo == "bm") {
    m.type = MatcherType::kBM;
  } else if (algo == "sgbm") {
    m.type = MatcherType::kSGBM;
  } else {
    throw c.error("stereo_algorithm", "must be 'bm' or 'sgbm' (got '" + algo + "')");
  }
  const std::string pf = c.get<std::string>("prefilter_type", "xsobel");
  if (pf == "xsobel") {
    m.prefilter_type = cv::StereoBM::PREFILTER_XSOBEL;
  } else if (pf == "normalized_response") {
    m.prefilter_type = cv::StereoBM::PREFILTER_NORMALIZED_RESPONSE;
  } else {
    throw c.error("prefilter_type", "must be 'xsobel' or 'normalized_response' (got '" + pf + "')");
  }
  m.prefilter_size = c.get_int_in_range("prefilter_size", m.prefilter_size, 5, 255);
  m.prefilter_cap = c.get_int_in_range("prefilter_cap", m.prefilter_cap, 1, 63);
  m.block_size = c.get_int_in_range("correlation_window_size", m.block_size, 1, 255);
  m.min_disparity = c.get_int_in_range("min_disparity", m.min_disparity, -4096, 4096);
  m.num_disparities = c.get_int_in_range("disparity_range", m.num_disparities, 16, 4096);
  m.texture_threshold = c.get_int_in_range("texture_threshold", m.texture_threshold, 0, 1 << 20);
  m.uniqueness_ratio = c.get_int_in_range("uniqueness_ratio", m.uniqueness_ratio, 0, 100);
  m.speckle_size = c.get_int_in_range("speckle_size", m.speckle_size, 0, 1 << 20);
  m.speckle_range = c.get_int_in_range("speckle_range", m.speckle_range, 0, 1 << 16);
  m.disp12_max_diff = c.get_int_in_range("disp12_max_diff", m.disp12_max_diff, -1, 4096);
  m.sgbm_p1 = c.get_int_in_range("P1", m.sgbm_p1, 0, 1 << 24);
  m.sgbm_p2 = c.get_int_in_range("P2", m.sgbm_p2, 0, 1 << 24);
  m.sgbm_mode = c.get<std::string>("sgbm_mode", m.sgbm_mode);
  m.match_left_border = c.get<bool>("match_left_border", m.match_left_border);
  m.match_brightness = c.get<bool>("match_brightness", m.match_brightness);

  const ConfigNode se = c.child("disparity_search");
  SearchOptions& s = o.search;
  const std::string mode = se.get<std::string>("mode", "full");
  if (mode == "full") {
    s.mode = DisparitySearch::kFull;
  } else if (mode == "split") {
    s.mode = DisparitySearch::kSplit;
  } else if (mode == "adaptive") {
    s.mode = DisparitySearch::kAdaptive;
  } else {
    throw se.error("mode", "must be 'full', 'split' or 'adaptive' (got '" + mode + "')");
  }
  s.split_disparity_px = se.get_int_in_range("split_disparity_px", s.split_disparity_px, 1, 4096);
  s.near_window_size = se.get_int_in_range("near_window_size", s.near_window_size, 5, 255);
  s.near_texture_scale = se.get_in_range("near_texture_scale", s.near_texture_scale, 0.0, 100.0);
  s.fill_from_half = se.get<bool>("fill_from_half", s.fill_from_half);
  s.far_agreement_px = se.get_in_range("far_agreement_px", s.far_agreement_px, -1.0, 4096.0);
  s.row_binning = se.get_int_in_range("row_binning", s.row_binning, 1, 2);
  s.coarse_scale = se.get_int_in_range("coarse_scale", s.coarse_scale, 2, 16);
  s.coarse_window_size = se.get_int_in_range("coarse_window_size", s.coarse_window_size, 5, 255);
  s.coarse_min_pixels = se.get_int_in_range("coarse_min_pixels", s.coarse_min_pixels, 1, 1 << 20);
  s.range_margin_px = se.get_int_in_range("range_margin_px", s.range_margin_px, 0, 4096);
  s.min_range_px = se.get_int_in_range("min_range_px", s.min_range_px, 16, 4096);
  const ConfigNode ng = se.child("near_ground");
  SearchOptions::NearGround& n = s.near_ground;
  n.enabled = ng.get<bool>("enabled", n.enabled);
  n.enter_spread_px = ng.get_in_range("enter_spread_px", n.enter_spread_px, 0.0, 1e6);
  n.leave_spread_px = ng.get_in_range("leave_spread_px", n.leave_spread_px, 0.0, 1e6);
  n.window_size = ng.get_int_in_range("window_size", n.window_size, 5, 255);
  n.uniqueness_ratio = ng.get_int_in_range("uniqueness_ratio", n.uniqueness_ratio, 0, 1000);

  const std::string post = c.get<std::string>("post_filter", "none");
  if (post == "none") {
    o.post_filter = PostFilter::kNone;
  } else if (post == "wls") {
    o.post_filter = PostFilter::kWls;
  } else {
    throw c.error("post_filter", "must be 'none' or 'wls' (got '" + post + "')");
  }
  const ConfigNode wn = c.child("wls");
  WlsOptions& w = o.wls;
  w.lambda = wn.get_in_range("lambda", w.lambda, 0.0, 1e9);
  w.sigma_color = wn.get_in_range("sigma_color", w.sigma_color, 0.0, 1e3);
  w.lrc_threshold = wn.get_int_in_range("lrc_threshold", w.lrc_threshold, 0, 1 << 16);
  w.match_scale = wn.get_int_in_range("match_scale", w.match_scale, 1, 2);
  w.support_window_px = wn.get_int_in_range("support_window_px", w.support_window_px, 1, 255);
  w.min_support = wn.get_in_range("min_support", w.min_support, 0.0, 1.0);

  o.rectify_alpha = c.get_in_range("rectify_alpha", o.rectify_alpha, -1.0, 1.0);
  o.rebuild_threshold_px = c.get_in_range("rebuild_threshold_px", o.rebuild_threshold_px, 0.0, 1e3);
  o.rectify_map_tolerance_px = c.get_in_range("rectify_map_tolerance_px", o.rectify_map_tolerance_px, 0.0, 1.0);
  o.min_output_disparity_px = c.get_in_range("min_output_disparity_px", o.min_output_disparity_px, 0.0, 1e3);

  const ConfigNode out = c.child("outputs");
  o.output_disparity = out.get<bool>("disparity", o.output_disparity);
  o.output_point_cloud = out.get<bool>("point_cloud", o.output_point_cloud);
  o.output_obstacle = out.get<bool>("obstacle", o.output_obstacle);
  o.output_preview = out.get<bool>("preview", o.output_preview);

  const ConfigNode pv = c.child("preview");
  o.preview_min_depth_m = pv.get_in_range("min_depth_m", o.preview_min_depth_m, 1e-3, 1e6);
  o.preview_max_depth_m = pv.get_in_range("max_depth_m", o.preview_max_depth_m, 1e-3, 1e6);

  const ConfigNode ob = c.child("obstacle");
  ObstacleOptions& b = o.obstacle;
  b.roi_width_fraction = ob.get_in_range("roi_width_fraction", b.roi_width_fraction, 0.01, 1.0);
  b.roi_height_fraction = ob.get_in_range("roi_height_fraction", b.roi_height_fraction, 0.01, 1.0);
  b.nearest_percentile = ob.get_in_range("nearest_percentile", b.nearest_percentile, 0.0, 1.0);
  b.min_valid_fraction = ob.get_in_range("min_valid_fraction", b.min_valid_fraction, 0.0, 1.0);
  b.sample_stride = ob.get_int_in_range("sample_stride", b.sample_stride, 1, 64);
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(c.source() + ": " + e.what());
  }
  return o;
}

void DepthOptions::validate() const {
  auto bad = [](const std::string& what) { throw std::invalid_argument("depth options: " + what); };
  const MatcherOptions& m = matcher;
  if (m.num_disparities <= 0 || m.num_disparities % 16 != 0) bad("disparity_range must be a positive multiple of 16");
  if (m.block_size % 2 == 0) bad("correlation_window_size must be odd");
  if (m.type == MatcherType::kBM && (m.block_size < 5 || m.block_size > 255)) {
    bad("correlation_window_size must be in [5, 255] for bm");
  }
  if (m.prefilter_size % 2 == 0 || m.prefilter_size < 5 || m.prefilter_size > 255) {
    bad("prefilter_size must be odd in [5, 255]");
  }
  if (m.prefilter_cap < 1 || m.prefilter_cap > 63) bad("prefilter_cap must be in [1, 63]");
  if (m.type == MatcherType::kSGBM && m.sgbm_p2 <= m.sgbm_p1) bad("P2 must be greater than P1");
  if (m.sgbm_mode != "sgbm" && m.sgbm_mode != "hh" && m.sgbm_mode != "3way") bad("sgbm_mode must be sgbm|hh|3way");
  const SearchOptions& s = search;
  if (s.row_binning != 1 && s.row_binning != 2) bad("disparity_search.row_binning must be 1 or 2");
  if (s.mode == DisparitySearch::kSplit) {
    if (m.type != MatcherType::kBM) bad("disparity_search.mode split needs stereo_algorithm bm");
    if (m.min_disparity < 0) bad("disparity_search.mode split needs min_disparity >= 0");
    const int far = s.split_disparity_px - m.min_disparity;
    if (far <= 0 || far % 16 != 0 || s.split_disparity_px >= m.min_disparity + m.num_disparities) {
      bad("disparity_search.split_disparity_px must be min_disparity + a positive multiple of 16, below "
          "min_disparity + disparity_range");
    }
    if (s.near_window_size % 2 == 0 || s.near_window_size < 5 || s.near_window_size > 255) {
      bad("disparity_search.near_window_size must be odd in [5, 255]");
    }
    if (!(s.near_texture_scale >= 0.0)) bad("disparity_search.near_texture_scale must be >= 0");
  }
  if (s.near_ground.enabled) {
    const SearchOptions::NearGround& n = s.near_ground;
    if (!(n.leave_spread_px <= n.enter_spread_px)) bad("disparity_search.near_ground.leave_spread_px must be <= enter_spread_px");
    if (n.window_size % 2 == 0 || n.window_size < 5 || n.window_size > 255) {
      bad("disparity_search.near_ground.window_size must be odd in [5, 255]");
    }
    if (n.uniqueness_ratio < 0) bad("disparity_search.near_ground.uniqueness_ratio must be >= 0");
  }
  if (s.mode == DisparitySearch::kAdaptive) {
    if (s.coarse_scale < 2) bad("disparity_search.coarse_scale must be >= 2");
    if (s.coarse_window_size % 2 == 0 || s.coarse_window_size < 5 || s.coarse_window_size > 255) {
      bad("disparity_search.coarse_window_size must be odd in [5, 255]");
    }
    if (s.coarse_min_pixels < 1) bad("disparity_search.coarse_min_pixels must be >= 1");
    if (s.range_margin_px < 0) bad("disparity_search.range_margin_px must be >= 0");
    if (s.min_range_px < 16 || s.min_range_px % 16 != 0) bad("disparity_search.min_range_px must be a positive multiple of 16");
  }
  if (post_filter == PostFilter::kWls) {
    std::string why;
    if (!wls_available(&why)) bad("post_filter wls: " + why);
    if (s.mode != DisparitySearch::kFull) bad("post_filter wls needs disparity_search.mode full");
    if (s.row_binning != 1) bad("post_filter wls needs disparity_search.row_binning 1 (wls.match_scale halves it)");
    const WlsOptions& w = wls;
    if (w.match_scale != 1 && w.match_scale != 2) bad("wls.match_scale must be 1 or 2");
    if (w.support_window_px < 1 || w.support_window_px % 2 == 0) bad("wls.support_window_px must be odd and >= 1");
    if (!(w.min_support >= 0.0 && w.min_support <= 1.0)) bad("wls.min_support must be in [0, 1]");
    if (!(w.lambda >= 0.0)) bad("wls.lambda must be >= 0");
    if (!(w.sigma_color > 0.0)) bad("wls.sigma_color must be > 0");
    if (w.lrc_threshold < 0) bad("wls.lrc_threshold must be >= 0");
  }
  if (!(rectify_alpha >= -1.0 && rectify_alpha <= 1.0)) bad("rectify_alpha must be in [-1, 1]");
  if (!(rebuild_threshold_px >= 0.0)) bad("rebuild_threshold_px must be >= 0");
  if (!(rectify_map_tolerance_px >= 0.0)) bad("rectify_map_tolerance_px must be >= 0");
  if (!(min_output_disparity_px >= 0.0)) bad("min_output_disparity_px must be >= 0");
  if (min_output_disparity_px >= m.min_disparity + m.num_disparities) {
    bad("min_output_disparity_px must be below min_disparity + disparity_range (no disparity could pass)");
  }
  if (!(preview_min_depth_m > 0.0 && preview_max_depth_m > preview_min_depth_m)) {
    bad("preview depth range must satisfy 0 < min_depth_m < max_depth_m");
  }
  const ObstacleOptions& b = obstacle;
  if (!(b.roi_width_fraction > 0 && b.roi_width_fraction <= 1 && b.roi_height_fraction > 0 &&
        b.roi_height_fraction <= 1)) {
    bad("obstacle ROI fractions must be in (0, 1]");
  }
  if (!(b.nearest_percentile >= 0 && b.nearest_percentile <= 1)) bad("nearest_percentile must be in [0, 1]");
  if (b.sample_stride < 1) bad("obstacle sample_stride must be >= 1");
}

bool DepthOptions::near_ground_active() const {
  return search.near_ground.enabled && search.mode == DisparitySearch::kAdaptive && search.row_binning == 2 &&
         matcher.type == MatcherType::kBM && post_filter == PostFilter::kNone;
}

std::string DepthOptions::summary() const {
  const MatcherOptions& m = matcher;
  std::ostringstream s;
  s << "depth: stereo_algorithm=" << (m.type == MatcherType::kBM ? "bm" : "sgbm")
    << " prefilter_type=" << (m.prefilter_type == cv::StereoBM::PREFILTER_XSOBEL ? "xsobel" : "normalized_response")
    << " prefilter_size=" << m.prefilter_size << " prefilter_cap=" << m.prefilter_cap
    << " correlation_window_size=" << m.block_size << " min_disparity=" << m.min_disparity
    << " disparity_range=" << m.num_disparities << " texture_threshold=" << m.texture_threshold
    << " uniqueness_ratio=" << m.uniqueness_ratio << " speckle_size=" << m.speckle_size
    << " speckle_range=" << m.speckle_range << " disp12_max_diff=" << m.disp12_max_diff
    << " match_left_border=" << (m.match_left_border ? "true" : "false")
    << " match_brightness=" << (m.match_brightness ? "true" : "false");
  if (m.type == MatcherType::kSGBM) s << " P1=" << m.sgbm_p1 << " P2=" << m.sgbm_p2 << " sgbm_mode=" << m.sgbm_mode;
  const SearchOptions& se = search;
  s << "\ndepth: disparity_search mode="
    << (se.mode == DisparitySearch::kFull ? "full" : se.mode == DisparitySearch::kSplit ? "split" : "adaptive")
    << " row_binning=" << se.row_binning;
  if (se.mode == DisparitySearch::kAdaptive) {
    s << " coarse_scale=" << se.coarse_scale << " coarse_window_size=" << se.coarse_window_size
      << " coarse_min_pixels=" << se.coarse_min_pixels << " range_margin_px=" << se.range_margin_px
      << " min_range_px=" << se.min_range_px;
  }
  if (se.near_ground.enabled && !near_ground_active()) {
    s << " near_ground=inactive (needs mode adaptive, row_binning 2, stereo_algorithm bm, post_filter none)";
  } else if (se.near_ground.enabled) {
    const SearchOptions::NearGround& n = se.near_ground;
    s << " near_ground={enter_spread_px=" << n.enter_spread_px << " leave_spread_px=" << n.leave_spread_px
      << " window_size=" << n.window_size << " uniqueness_ratio=" << n.uniqueness_ratio << "}";
  }
  if (se.mode == DisparitySearch::kSplit) {
    s << " split_disparity_px=" << se.split_disparity_px << " near_window_size=" << se.near_window_size
      << " near_texture_scale=" << se.near_texture_scale << " far_agreement_px=" << se.far_agreement_px
      << " fill_from_half=" << (se.fill_from_half ? "true" : "false");
  }
  s << "\ndepth: post_filter=" << (post_filter == PostFilter::kWls ? "wls" : "none");
  if (post_filter == PostFilter::kWls) {
    s << " lambda=" << wls.lambda << " sigma_color=" << wls.sigma_color << " lrc_threshold=" << wls.lrc_threshold
      << " match_scale=" << wls.match_scale << " support_window_px=" << wls.support_window_px
      << " min_support=" << wls.min_support;
  }
  s << "\ndepth: rectify_alpha=" << rectify_alpha << " rebuild_threshold_px=" << rebuild_threshold_px
    << " rectify_map_tolerance_px=" << rectify_map_tolerance_px << " min_output_disparity_px=" << min_output_disparity_px
    << " outputs{disparity=" << output_disparity << " point_cloud=" << output_point_cloud
    << " obstacle=" << output_obstacle << " preview=" << output_preview << "} preview=[" << preview_min_depth_m
    << ", " << preview_max_depth_m << "] m"
    << "\ndepth: obstacle roi=" << obstacle.roi_width_fraction << "x" << obstacle.roi_height_fraction
    << " nearest_percentile=" << obstacle.nearest_percentile << " min_valid_fraction=" << obstacle.min_valid_fraction
    << " sample_stride=" << obstacle.sample_stride;
  return s.str();
}

const char* to_string(DepthStatus s) {
  switch (s) {
    case DepthStatus::kOk: return "ok";
    case DepthStatus::kBadInput: return "bad_input";
    case DepthStatus::kBadPose: return "bad_pose";
    case DepthStatus::kBadGeometry: return "bad_geometry";
  }
  return "unknown";
}

}  // namespace flexstereo::depth
