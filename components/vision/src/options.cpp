#include "flexstereo/vision/options.hpp"

#include <limits>
#include <sstream>

namespace flexstereo::vision {
namespace {

template <typename E>
E parse_enum(const ConfigNode& c, const std::string& key, E fallback,
             std::initializer_list<std::pair<const char*, E>> table) {
  if (!c.has(key)) return fallback;
  const std::string v = c.get<std::string>(key, "");
  std::string allowed;
  for (const auto& [name, e] : table) {
    if (v == name) return e;
    allowed += std::string(allowed.empty() ? "" : "|") + name;
  }
  throw c.error(key, "unknown value '" + v + "' (expected " + allowed + ")");
}

}  // namespace

const char* to_string(FeatureType t) {
  switch (t) {
    case FeatureType::kOrb: return "orb";
    case FeatureType::kSift: return "sift";
    case FeatureType::kAkaze: return "akaze";
  }
  return "?";
}
const char* to_string(MatcherType t) { return t == MatcherType::kFlann ? "flann" : "bruteforce"; }
const char* to_string(SolverType t) { return t == SolverType::kOpenCv ? "opencv" : "opengv"; }
const char* to_string(GateMode t) { return t == GateMode::kPrior ? "prior" : "innovation"; }

VisionOptions VisionOptions::from_config(const ConfigNode& c) {
  VisionOptions o;
  const ConfigNode f = c.child("features");
  o.feature = parse_enum(f, "type", o.feature,
                         {{"orb", FeatureType::kOrb}, {"sift", FeatureType::kSift}, {"akaze", FeatureType::kAkaze}});
  o.max_features = f.get_int_in_range("max_features", o.max_features, 10, 100000);
  o.orb_scale_factor = f.get_in_range("orb_scale_factor", o.orb_scale_factor, 1.01, 4.0);
  o.orb_levels = f.get_int_in_range("orb_levels", o.orb_levels, 1, 16);
  o.orb_fast_threshold = f.get_int_in_range("orb_fast_threshold", o.orb_fast_threshold, 1, 255);
  o.orb_patch_size = f.get_int_in_range("orb_patch_size", o.orb_patch_size, 7, 127);
  o.sift_contrast_threshold = f.get_in_range("sift_contrast_threshold", o.sift_contrast_threshold, 1e-6, 1.0);
  o.akaze_threshold = f.get_in_range("akaze_threshold", o.akaze_threshold, 1e-7, 1.0);
  o.clahe_tiles = f.get_int_in_range("clahe_tiles", o.clahe_tiles, 0, 64);
  o.clahe_clip_limit = f.get_in_range("clahe_clip_limit", o.clahe_clip_limit, 0.1, 100.0);

  const ConfigNode m = c.child("matching");
  o.matcher = parse_enum(m, "matcher", o.matcher,
                         {{"bruteforce", MatcherType::kBruteForce}, {"flann", MatcherType::kFlann}});
  o.ratio = m.get_in_range("ratio", o.ratio, 0.1, 1.0);
  o.cross_check = m.get<bool>("cross_check", o.cross_check);
  o.prior_band = m.get<bool>("prior_band", o.prior_band);
  o.prior_band_k = m.get_in_range("prior_band_k", o.prior_band_k, 0.0, 100.0);
  o.guided = m.get<bool>("guided", o.guided);
  o.guided_margin = m.get_in_range("guided_margin", o.guided_margin, 1.0, 100.0);
  o.guided_cell_px = m.get_in_range("guided_cell_px", o.guided_cell_px, 2.0, 1000.0);
  o.guided_max_parallax_rad = m.get_in_range("guided_max_parallax_rad", o.guided_max_parallax_rad, 1e-3,
                                             std::numeric_limits<double>::infinity());
  o.subpixel = m.get<bool>("subpixel", o.subpixel);
  o.subpixel_window_px = m.get_int_in_range("subpixel_window_px", o.subpixel_window_px, 3, 63);
  o.subpixel_derotate = m.get<bool>("subpixel_derotate", o.subpixel_derotate);
  o.subpixel_max_shift_px = m.get_in_range("subpixel_max_shift_px", o.subpixel_max_shift_px, 0.1, 50.0);

  const ConfigNode r = c.child("ransac");
  o.solver = parse_enum(r, "solver", o.solver, {{"opengv", SolverType::kOpenGv}, {"opencv", SolverType::kOpenCv}});
  o.opencv_usac = r.get<bool>("opencv_usac", o.opencv_usac);
  o.ransac_threshold_rad = r.get_in_range("threshold_rad", o.ransac_threshold_rad, 1e-6, 0.1);
  o.ransac_max_iterations = r.get_int_in_range("max_iterations", o.ransac_max_iterations, 1, 1000000);
  o.ransac_confidence = r.get_in_range("confidence", o.ransac_confidence, 0.5, 0.999999);
  o.seed = r.get<int64_t>("seed", o.seed);

  const ConfigNode g = c.child("refine");
  o.refine = g.get<bool>("enabled", o.refine);
  o.refine_max_iterations = g.get_int_in_range("max_iterations", o.refine_max_iterations, 1, 1000);
  o.huber_rad = g.get_in_range("huber_rad", o.huber_rad, 1e-7, 0.1);
  o.prior_start = g.get<bool>("prior_start", o.prior_start);
  o.ambiguity_tolerance = g.get_in_range("ambiguity_tolerance", o.ambiguity_tolerance, 0.0, 1e9);
  o.small_sample_inliers = g.get_in_range("small_sample_inliers", o.small_sample_inliers, 0.0, 1e4);
  o.covariance_inflation = g.get_in_range("covariance_inflation", o.covariance_inflation, 1e-3, 1e6);
  o.scale_variance_factor = g.get_in_range("scale_variance_factor", o.scale_variance_factor, 1.0, 1e12);
  o.rotation_sigma_floor_rad = g.get_in_range("rotation_sigma_floor_rad", o.rotation_sigma_floor_rad, 0.0, 0.1);
  o.lens_error_fraction = g.get_in_range("lens_error_fraction", o.lens_error_fraction, 0.0, 1.0);
  o.lens_systematic_fraction = g.get_in_range("lens_systematic_fraction", o.lens_systematic_fraction, 0.0, 1.0);
  o.keypoint_sigma_px = g.get_in_range("keypoint_sigma_px", o.keypoint_sigma_px, 1e-3, 100.0);

  const ConfigNode q = c.child("quality");
  o.min_features = q.get_int_in_range("min_features", o.min_features, 5, 100000);
  o.min_matches = q.get_int_in_range("min_matches", o.min_matches, 5, 100000);
  o.min_inliers = q.get_int_in_range("min_inliers", o.min_inliers, 6, 100000);
  o.min_inlier_ratio = q.get_in_range("min_inlier_ratio", o.min_inlier_ratio, 0.0, 1.0);
  o.max_rotation_sigma_rad = q.get_in_range("max_rotation_sigma_rad", o.max_rotation_sigma_rad, 1e-9, 10.0);
  o.max_direction_sigma_rad = q.get_in_range("max_direction_sigma_rad", o.max_direction_sigma_rad, 1e-9, 10.0);
  o.min_cheirality_ratio = q.get_in_range("min_cheirality_ratio", o.min_cheirality_ratio, 0.0, 1.0);
  o.min_parallax_ratio = q.get_in_range("min_parallax_ratio", o.min_parallax_ratio, 0.0, 1e6);

  const ConfigNode k = c.child("gate");
  o.gate_k = k.get_in_range("k", o.gate_k, 0.1, 100.0);
  o.gate_mode = parse_enum(k, "mode", o.gate_mode, {{"innovation", GateMode::kInnovation}, {"prior", GateMode::kPrior}});
  o.gate_per_block = k.get<bool>("per_block", o.gate_per_block);
  o.gate_direction_nis = k.get_in_range("direction_nis", o.gate_direction_nis, 0.01, 1e6);
  o.gate_max_dropped_rotation_axes =
      k.get_int_in_range("max_dropped_rotation_axes", o.gate_max_dropped_rotation_axes, 0, 2);
  o.rotation_only = k.get<bool>("rotation_only", o.rotation_only);
  o.rotation_only_direction_sigma_rad =
      k.get_in_range("rotation_only_direction_sigma_rad", o.rotation_only_direction_sigma_rad, 0.1, 100.0);
  DayMatchOptions& a = o.gate_adapt;
  a.time_s = k.get_in_range("adapt_time_s", a.time_s, 0.0, 1e6);
  a.attack_time_s = k.get_in_range("adapt_attack_time_s", a.attack_time_s, 0.0, 1e6);
  a.sample_clip = k.get_in_range("adapt_sample_clip", a.sample_clip, 1.0, 1e6);

  o.validate(c.source());
  return o;
}

VisionOptions VisionOptions::load(const std::string& path) {
  const ConfigNode root = ConfigNode::load_file(path);
  if (!root.has("vision")) throw root.error("vision", "missing required section");
  VisionOptions o = from_config(root.child("vision"));
  root.check_all_used();
  return o;
}

void VisionOptions::validate(const std::string& where) const {
  auto bad = [&](const std::string& what) { throw ConfigError(where + ": vision options: " + what); };
  if (prior_band && prior_band_k < gate_k) {
    bad("matching.prior_band_k must be >= gate.k, or the band would hide deviations the gate accepts");
  }
  if (min_inliers < 6) bad("quality.min_inliers must be >= 6 (5-point sample + 1)");
  if (min_matches < min_inliers) bad("quality.min_matches must be >= quality.min_inliers");
  if (seed < -1) bad("ransac.seed must be -1 (time-seeded) or >= 0");
  if (subpixel_window_px % 2 == 0) bad("matching.subpixel_window_px must be odd");
}

std::string VisionOptions::describe() const {
  std::ostringstream os;
  os << "vision options:\n"
     << "  features: type=" << to_string(feature) << " max_features=" << max_features
     << " orb(scale=" << orb_scale_factor << " levels=" << orb_levels << " fast=" << orb_fast_threshold
     << " patch=" << orb_patch_size << ") sift_contrast=" << sift_contrast_threshold
     << " akaze_threshold=" << akaze_threshold << " clahe(tiles=" << clahe_tiles << " clip=" << clahe_clip_limit
     << ")\n"
     << "  matching: matcher=" << to_string(matcher) << " ratio=" << ratio << " cross_check=" << cross_check
     << " prior_band=" << prior_band << " prior_band_k=" << prior_band_k << " guided=" << guided
     << " guided_margin=" << guided_margin << " guided_cell_px=" << guided_cell_px
     << " guided_max_parallax_rad=" << guided_max_parallax_rad << " subpixel=" << subpixel
     << " subpixel_window_px=" << subpixel_window_px << " subpixel_derotate=" << subpixel_derotate << " subpixel_max_shift_px=" << subpixel_max_shift_px
     << "\n"
     << "  ransac: solver=" << to_string(solver) << " opencv_usac=" << opencv_usac
     << " threshold_rad=" << ransac_threshold_rad << " max_iterations=" << ransac_max_iterations
     << " confidence=" << ransac_confidence << " seed=" << seed << "\n"
     << "  refine: enabled=" << refine << " max_iterations=" << refine_max_iterations
     << " huber_rad=" << huber_rad << " prior_start=" << prior_start
     << " ambiguity_tolerance=" << ambiguity_tolerance << " small_sample_inliers=" << small_sample_inliers
     << " covariance_inflation=" << covariance_inflation << " scale_variance_factor=" << scale_variance_factor
     << " rotation_sigma_floor_rad=" << rotation_sigma_floor_rad << " lens_error_fraction=" << lens_error_fraction
     << " lens_systematic_fraction=" << lens_systematic_fraction
     << " keypoint_sigma_px=" << keypoint_sigma_px
     << "\n"
     << "  quality: min_features=" << min_features << " min_matches=" << min_matches
     << " min_inliers=" << min_inliers << " min_inlier_ratio=" << min_inlier_ratio
     << " max_rotation_sigma_rad=" << max_rotation_sigma_rad
     << " max_direction_sigma_rad=" << max_direction_sigma_rad
     << " min_cheirality_ratio=" << min_cheirality_ratio << " min_parallax_ratio=" << min_parallax_ratio << "\n"
     << "  gate: k=" << gate_k << " mode=" << to_string(gate_mode) << " per_block=" << gate_per_block << " direction_nis=" << gate_direction_nis << " max_dropped_rotation_axes=" << gate_max_dropped_rotation_axes
     << " rotation_only=" << rotation_only
     << " rotation_only_direction_sigma_rad=" << rotation_only_direction_sigma_rad
     << " adapt(time_s=" << gate_adapt.time_s << " attack_time_s=" << gate_adapt.attack_time_s
     << " sample_clip=" << gate_adapt.sample_clip << ")\n";
  return os.str();
}

}  // namespace flexstereo::vision
