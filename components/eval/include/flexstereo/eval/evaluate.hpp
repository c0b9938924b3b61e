#pragma once
// The paper's evaluation on one dataset, given estimated T_i1_i2 series per configuration (from the
// offline runner, or recorded from the live DDS components): pose RMSE / normalised RMSE, depth maps
// D(T), D(T̂), D(T_μ) with Δz / Δ#, and every output file (docs/evaluation.md):
//   OUT/metrics.json, OUT/report.md, OUT/plots/*.png (tools/plot_eval.py),
//   OUT/estimates/<config>_T_i1_i2.csv, _T_c1_c2.csv (dataset ground-truth CSV format),
//   OUT/errors/<config>.csv (per-estimate δ and normalised error), OUT/depth_errors.csv,
//   OUT/depth/<true|config>/<t_ns>.tiff (32-bit float, metres, NaN invalid).
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexstereo/common/config.hpp"
#include "flexstereo/dataset/dataset.hpp"
#include "flexstereo/depth/stereo_depth.hpp"
#include "flexstereo/eval/metrics.hpp"

namespace flexstereo::eval {

/// The paper's four configurations, in report order.
const std::vector<std::string>& all_configs();

struct EvalOptions {
  int frames_step = 10;          // depth maps on every Nth frame (1 = every frame)
  int max_depth_frames = 0;      // cap on evaluated depth frames (0 = no cap)
  // Which estimates get depth maps: the paper's four (imu_only's diverged pose rectifies nothing).
  std::vector<std::string> depth_configs = {"fixed", "visual_prior", "imu_prior", "full"};
  bool write_depth_maps = true;  // TIFFs of every evaluated frame (else only the triptych frames)
  int triptych_frames = 3;       // frames shown as D(T) | D(T̂) | D(T_μ)
  bool make_plots = true;        // run tools/plot_eval.py if python3 + matplotlib exist
  std::string wing_model;        // set by the caller: BaselinePrior::describe() of the prior used ("" = unknown)
  std::string python = "/usr/bin/python3";
  std::string plot_script;       // "" = <source tree>/tools/plot_eval.py
  // Floors of the true deviation's σ used for normalising: deviations below them do not change the
  // images measurably (1e-4 rad ≈ 0.05 px at f = 500 px; 0.1 mm of a 3 m baseline), and an axis the wing
  // barely moves (simulated pitch σ ~1e-8 rad) would otherwise turn estimator noise into huge NRMSE.
  // nrmse_median_raw in metrics.json is the unfloored value.
  double min_true_sigma_rot_rad = 1e-4, min_true_sigma_pos_m = 1e-4;
  double preview_min_depth_m = 10.0, preview_max_depth_m = 400.0;  // colour range of the triptych
  depth::DepthOptions depth;     // the depth stage used for every map (outputs other than depth off)
  // `flexstereo eval --mcap`: the recorded depth-map topic, and the configuration whose estimate the depth
  // component rectified with (its `baseline` input in bringup/eval_pipeline.yaml).
  std::string recorded_depth_topic = "/flexstereo/depth/image";
  std::string recorded_depth_config = "full";
  // Coverage over the pixels that can have depth (StereoVisibility): bands of rendered depth (upper
  // edges; near obstacles matter most) and the relative depth step that counts as occluded.
  std::vector<double> coverage_bands_m = {50.0, 150.0};
  double occlusion_tolerance = 0.01;

  static EvalOptions from_config(const ConfigNode& c);  // bringup/params/eval.yaml
  std::string summary() const;
};

struct DepthStats {
  bool present = false;
  bool published = false;  // maps the depth component published (recorded), not recomputed offline
  size_t frames = 0;
  double dz_mean_m = NAN, dz_median_m = NAN, incomplete_mean = NAN, incomplete_median = NAN;
  // Extras against the renderer's ground-truth depth instead of D(T).
  double dz_mean_vs_rendered_m = NAN, incomplete_mean_vs_rendered = NAN;
  // Over the pixels that can have depth (EvalOptions::coverage_bands_m): mean over frames of each
  // frame's covered fraction, overall and per band, and of its RMS, mean absolute and mean relative
  // error against the rendered depth.
  double coverage_mean = NAN, dz_covered_mean_m = NAN, dz_covered_abs_mean_m = NAN, dz_covered_rel_mean = NAN;
  std::vector<double> coverage_band_mean;
};

struct ConfigMetrics {
  size_t num_estimates = 0;
  Vec3 rmse_rot_deg = Vec3::Constant(NAN), rmse_pos_mm = Vec3::Constant(NAN);
  double nrmse_median = NAN, nrmse_mean = NAN, nrmse_p25 = NAN, nrmse_p75 = NAN;
  double nrmse_median_raw = NAN;  // σ not floored (only > 0 required)
  Vec6 nrmse_axis = Vec6::Constant(NAN);  // per-axis RMSE / floored σ: which axes dominate
  // From a recording: mean NEES (6 dof) of the published covariance, and the estimates' health.
  double nees_mean = NAN;
  std::map<std::string, size_t> status_counts;  // "ok" | "degraded" | "reset" | "uninitialized" -> estimates
  DepthStats depth;
};

/// What a recording of the path that flies holds, for the report: where it came from and message counts.
/// `pairs` (the flight's) and `depth_maps` (those scored) are filled by evaluate_estimates.
struct FlownCounts {
  std::string source;  // the recording; empty = the estimates were not recorded from DDS
  size_t pairs = 0, depth_maps = 0, depth_summaries = 0, vision_measurements = 0, diagnostics = 0,
         diagnostics_not_ok = 0;
  // Vision's measurements by status (accepted, rejected_gate, feature_poor, degenerate, invalid_input):
  // an accepted one contributes information to the filter, the others are prior substitutes.
  std::map<std::string, size_t> vision_status;
};

/// What the path that flies recorded besides its estimates (`flexstereo eval --mcap`): the depth maps the
/// depth component published, the estimates' covariances and health, and message counts.
struct FlownRecord {
  FlownCounts counts;
  std::string depth_config = "full";     // whose estimate the depth component rectified with
  std::vector<int64_t> depth_stamps;     // capture stamps of the recorded depth maps, increasing
  std::function<cv::Mat(int64_t)> load_depth;  // CV_32FC1 metres, NaN invalid
  std::map<std::string, std::vector<Mat6>> cov_theta_p;  // per configuration, aligned with its estimates
  std::map<std::string, std::map<std::string, size_t>> status_counts;
};

struct EvalResult {
  double scene_depth_mean_m = NAN;           // over valid pixels of every D(T)
  double scene_depth_mean_rendered_m = NAN;  // over the renderer's ground truth of the same frames
  Vec6 true_sigma = Vec6::Zero();            // σ of the true deviation (rad, m)
  double sigma_floor_rot_rad = 0, sigma_floor_pos_m = 0;  // floors used for the NRMSE
  std::map<std::string, ConfigMetrics> configs;
  std::vector<int64_t> triptych_t_ns;
  DepthStats true_pose_depth;                // the depth stage with the true pose (coverage of the matcher itself)
  std::vector<double> coverage_bands_m;      // EvalOptions::coverage_bands_m of this evaluation
  struct SweepPoint {
    double multiplier = 1.0;
    std::map<std::string, ConfigMetrics> configs;  // pose metrics only
  };
  std::vector<SweepPoint> noise_sweep;       // filled by the runner on --noise-sweep
  FlownCounts flown;                         // with a recording: its source, the flight's pairs, the counts
  int frames_step = 1;                       // offline depth maps: every Nth evaluated frame
  RigImus rig_imus = RigImus::kTwo;          // the evaluated rig's IMUs (sensor.yaml `imus`)
  std::string wing_model;                    // EvalOptions::wing_model
  nlohmann::json json;                       // what metrics.json holds
  std::string out_dir, report_path, metrics_path;
};

/// Estimated T_i1_i2 per configuration ("fixed", "visual_prior", "imu_prior", "full" or any other
/// name), each in time order. Writes every output under out_dir; throws std::runtime_error naming the
/// problem (no ground truth, unknown depth config without estimates, unwritable directory, ...).
/// With `flown`, every recorded depth map is scored as `flown->depth_config`'s (the maps that flew), the
/// other configurations' maps are recomputed offline on every frames_step-th of those frames, and the
/// covariances give each configuration's NEES.
EvalResult evaluate_estimates(const dataset::Dataset& ds,
                              const std::map<std::string, std::vector<StampedPose>>& estimates_by_config,
                              const EvalOptions& options, const std::string& out_dir,
                              const FlownRecord* flown = nullptr);

/// Pose metrics only (RMSE, normalised errors against the true deviation's σ); used by the sweep.
ConfigMetrics evaluate_pose(const std::vector<StampedPose>& truth, const std::vector<StampedPose>& estimates,
                            const Vec6& true_sigma);

/// (Re)writes OUT/metrics.json and OUT/report.md from r, then runs the plots. evaluate_estimates calls
/// it; call again after adding r.noise_sweep.
void write_outputs(EvalResult& r, const EvalOptions& options);

/// tools/plot_eval.py on OUT (it plots whatever OUT/metrics.json and the data files beside it hold);
/// a warning, not an error, when plotting is off or python/matplotlib are missing.
void run_plots(const std::string& out_dir, const EvalOptions& options);

}  // namespace flexstereo::eval
