// `flexstereo realdata`: the report of depth::evaluate_real_sequence over every real sequence found
// (rectification residual, depth maps, depth against Velodyne), printed and written as JSON.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "flexstereo/common/config.hpp"
#include "flexstereo/common/data_dir.hpp"
#include "flexstereo/depth/cli.hpp"
#include "flexstereo/depth/realdata.hpp"
#include <spdlog/spdlog.h>

namespace fs = std::filesystem;

namespace flexstereo::depth {
namespace {

struct RealDataArgs {
  std::string data_dir = std::string(FLEXSTEREO_DEFAULT_SHARED_DIR) + "/data";
  std::string out_dir;
  std::string params;       // "": the shipped bringup/params/depth.yaml (find_data)
  std::string best_params;  // "": the shipped bringup/params/depth_real.yaml
  int figure_pair = -1;
  int pair_stride = 1;
};

DepthOptions load_options(const std::string& path) {
  const ConfigNode c = ConfigNode::load_file(path);
  DepthOptions o = DepthOptions::from_config(c);
  c.check_all_used();
  return o;
}

bool is_sequence(const fs::path& p) {
  return fs::exists(p / "calib/calib_cam_to_cam.txt") || fs::exists(p / "calibration/stereo.yaml");
}

nlohmann::json to_json(const LidarDisparityOffset& l) {
  return {{"points", l.n_points},       {"measured", l.n_measured},
          {"fit_points", l.n_fit},      {"f_px", l.f_px},
          {"median_px", l.median_px},   {"fit_offset_px", l.fit_offset_px},
          {"fit_slope_px_per_px", l.fit_slope_px_per_px},
          {"fit_residual_sigma_px", l.fit_residual_sigma_px},
          {"median_pan_deg", l.median_pan_deg}, {"fit_pan_deg", l.fit_pan_deg}};
}

nlohmann::json to_json(const VerticalDisparity& v) {
  return {{"n_matches", v.abs_dy_px.size()}, {"median_px", v.median_px}, {"p90_px", v.p90_px}};
}

void run_realdata(const RealDataArgs& a) {
  RealDataOptions o;
  o.default_mode = load_options(a.params.empty() ? find_data("bringup/params/depth.yaml") : a.params);
  o.best_mode = load_options(a.best_params.empty() ? find_data("bringup/params/depth_real.yaml") : a.best_params);
  o.figure_pair = a.figure_pair;
  o.pair_stride = a.pair_stride;
  o.figures_dir = a.out_dir;
  fs::create_directories(a.out_dir);
  std::vector<fs::path> dirs;
  if (is_sequence(a.data_dir)) {
    dirs.push_back(a.data_dir);
  } else {
    if (!fs::is_directory(a.data_dir)) throw std::runtime_error("realdata: " + a.data_dir + ": folder not found");
    for (const auto& e : fs::directory_iterator(a.data_dir))
      if (e.is_directory() && is_sequence(e.path())) dirs.push_back(e.path());
    std::sort(dirs.begin(), dirs.end());
  }
  if (dirs.empty()) {
    throw std::runtime_error("realdata: " + a.data_dir + " holds no KITTI raw or BoofCV stereo sequence");
  }
  nlohmann::json out = nlohmann::json::object();
  for (const auto& d : dirs) {
    spdlog::info("realdata: {} ...", d.string());
    const SequenceResult r = evaluate_real_sequence(d.string(), o);
    nlohmann::json j_official;
    std::printf("\n== %s: %zu pairs ==\n", r.name.c_str(), r.n_pairs);
    std::printf("vertical disparity |dy| of SIFT matches: rectified median %.3f px, p90 %.3f px (%zu matches); "
                "raw images median %.3f px, p90 %.3f px (%zu matches)\n",
                r.rectified.median_px, r.rectified.p90_px, r.rectified.abs_dy_px.size(), r.raw.median_px,
                r.raw.p90_px, r.raw.abs_dy_px.size());
    std::printf("rectified focal length %.1f px\n", r.f_rect_px);
    const VerticalPanFit& vp = r.rectified_pan;
    std::printf("signed dy = %+.3f %+.3f X %+.3f Y %+.3f XY %+.3f d %+.3f Yd px (X, Y, d normalised; %zu matches "
                "fitted, residual sigma %.3f px): the XY term equals a pan of %+.3f deg\n",
                vp.coeff_px[0], vp.coeff_px[1], vp.coeff_px[2], vp.coeff_px[3], vp.coeff_px[4], vp.coeff_px[5],
                vp.n_fit, vp.residual_sigma_px, vp.pan_deg);
    if (!r.official.abs_dy_px.empty()) {
      std::printf("KITTI's official rectification (f %.1f px): |dy| median %.3f px, p90 %.3f px (%zu matches); "
                  "scaled to f %.1f px: %.3f px\n",
                  r.f_official_px, r.official.median_px, r.official.p90_px, r.official.abs_dy_px.size(), r.f_rect_px,
                  r.official.median_px * r.f_rect_px / r.f_official_px);
      j_official = {{"f_px", r.f_official_px}, {"vertical_disparity", to_json(r.official)}};
    }
    std::printf("left-image pixels with depth: best mode %.1f %%, default mode %.1f %%\n",
                100 * r.best_valid_fraction, 100 * r.default_valid_fraction);
    nlohmann::json j = {{"pairs", r.n_pairs},
                        {"f_rect_px", r.f_rect_px},
                        {"vertical_disparity_rectified", to_json(r.rectified)},
                        {"vertical_disparity_raw", to_json(r.raw)},
                        {"vertical_disparity_fit", {{"terms", {"1", "X", "Y", "XY", "d", "Yd"}},
                                                    {"coeff_px", r.rectified_pan.coeff_px},
                                                    {"matches", r.rectified_pan.n_fit},
                                                    {"residual_sigma_px", r.rectified_pan.residual_sigma_px},
                                                    {"pan_deg", r.rectified_pan.pan_deg}}},
                        {"best_valid_fraction", r.best_valid_fraction},
                        {"default_valid_fraction", r.default_valid_fraction},
                        {"figures", r.figures}};
    for (const auto& [name, dy] : r.per_pair_median_dy_px) j["per_pair_median_dy_px"][name] = dy;
    if (!j_official.is_null()) j["kitti_official_rectification"] = j_official;
    if (!r.lidar.empty()) {
      std::printf("depth vs Velodyne (%zu scans, %.0f-%.0f m, %zu points in view):\n", r.n_lidar_scans,
                  o.lidar_min_range_m, o.lidar_max_range_m, r.lidar.front().score.n_points);
      std::printf("  %-20s | covered | median rel. error | median z - z_lidar\n", "method");
      for (const auto& m : r.lidar) {
        std::printf("  %-20s | %5.1f %% | %6.2f %%          | %+.3f m\n", m.method.c_str(), 100 * m.score.coverage,
                    100 * m.score.median_rel_error, m.score.median_signed_error_m);
        j["lidar"][m.method] = {{"points", m.score.n_points},
                                {"covered", m.score.n_covered},
                                {"coverage", m.score.coverage},
                                {"median_rel_error", m.score.median_rel_error},
                                {"median_signed_error_m", m.score.median_signed_error_m}};
      }
    }
    if (r.lidar_disparity.n_points > 0) {
      print_lidar_disparity_header(r.lidar_disparity.f_px);
      print_lidar_disparity("the calibration", r.lidar_disparity);
      j["lidar_disparity_calibration"] = to_json(r.lidar_disparity);
    }
    for (const auto& f : r.figures) std::printf("figure %s\n", f.c_str());
    out[r.name] = j;
  }
  const std::string json_path = (fs::path(a.out_dir) / "realdata.json").string();
  std::ofstream f(json_path);
  if (!f) throw std::runtime_error("realdata: cannot write " + json_path);
  f << out.dump(2) << "\n";
  std::printf("written %s\n", json_path.c_str());
}

}  // namespace

void add_realdata_command(CLI::App& app) {
  auto args = std::make_shared<RealDataArgs>();
  CLI::App* cmd = app.add_subcommand(
      "realdata", "Depth stage on real unrectified stereo (KITTI raw, BoofCV): rectification residual, depth maps, "
                  "KITTI depth vs Velodyne next to bare OpenCV SGBM/BM (docs/real-data.md)");
  cmd->add_option("--data", args->data_dir, "a KITTI raw / BoofCV folder, or a folder holding several")
      ->capture_default_str();
  cmd->add_option("--out", args->out_dir, "output folder: real-*.png figures and realdata.json")->required();
  cmd->add_option("--params", args->params, "default-mode depth.yaml (default: the shipped bringup/params/depth.yaml)");
  cmd->add_option("--best-params", args->best_params,
                  "best-mode depth YAML (default: the shipped bringup/params/depth_real.yaml)");
  cmd->add_option("--figure-pair", args->figure_pair,
                  "pair index shown in the figures (default: the first pair with a lidar scan, else 0)");
  cmd->add_option("--pair-stride", args->pair_stride, "evaluate every Nth pair (pairs with a lidar scan always)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->callback([args] { run_realdata(*args); });
}

}  // namespace flexstereo::depth
