// metrics.json, report.md (tables next to the paper's numbers, docs/evaluation.md) and the plot script.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "flexstereo/eval/evaluate.hpp"
#include "flexstereo/filter/options.hpp"
#include "flexstereo/common/data_dir.hpp"
#include "flexstereo/common/measurements.hpp"
#include "paper.hpp"
#include <spdlog/spdlog.h>

namespace flexstereo::eval {
namespace {

// The depth floors the report checks on the simulated flights (docs/evaluation.md).
constexpr double kFloorIncompleteFull = 0.15, kFloorDzFraction = 0.03, kFloorIncompleteFixed = 0.5;

nlohmann::json num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }
nlohmann::json vec(const Vec3& v) { return {num(v.x()), num(v.y()), num(v.z())}; }

// Coverage over the pixels that can have depth (EvalResult::coverage_bands_m), beside the paper's Δ#.
void add_coverage_json(nlohmann::json& j, const DepthStats& d) {
  nlohmann::json bands = nlohmann::json::array();
  for (double c : d.coverage_band_mean) bands.push_back(num(c));
  j["coverage_mean"] = num(d.coverage_mean);
  j["coverage_band_mean"] = bands;
  j["dz_covered_mean_m"] = num(d.dz_covered_mean_m);
  j["dz_covered_abs_mean_m"] = num(d.dz_covered_abs_mean_m);
  j["dz_covered_rel_mean"] = num(d.dz_covered_rel_mean);
}

nlohmann::json config_json(const ConfigMetrics& m) {
  nlohmann::json j = {{"rmse_rot_deg", vec(m.rmse_rot_deg)}, {"rmse_pos_mm", vec(m.rmse_pos_mm)},
                      {"nrmse_median", num(m.nrmse_median)}, {"nrmse_mean", num(m.nrmse_mean)},
                      {"nrmse_p25", num(m.nrmse_p25)}, {"nrmse_p75", num(m.nrmse_p75)},
                      {"nrmse_median_raw", num(m.nrmse_median_raw)},
                      {"nrmse_axis", {num(m.nrmse_axis[0]), num(m.nrmse_axis[1]), num(m.nrmse_axis[2]),
                                      num(m.nrmse_axis[3]), num(m.nrmse_axis[4]), num(m.nrmse_axis[5])}},
                      {"num_estimates", m.num_estimates}};
  if (std::isfinite(m.nees_mean)) j["nees_mean"] = m.nees_mean;
  if (!m.status_counts.empty()) j["status_counts"] = m.status_counts;
  if (m.depth.present) {
    const DepthStats& d = m.depth;
    j["depth"] = {{"dz_mean_m", num(d.dz_mean_m)}, {"dz_median_m", num(d.dz_median_m)},
                  {"incomplete_mean", num(d.incomplete_mean)}, {"incomplete_median", num(d.incomplete_median)},
                  {"frames", d.frames}, {"published", d.published}, {"dz_mean_vs_rendered_m", num(d.dz_mean_vs_rendered_m)},
                  {"incomplete_mean_vs_rendered", num(d.incomplete_mean_vs_rendered)}};
    add_coverage_json(j["depth"], d);
  }
  return j;
}

std::string f(double x, const char* fmt = "%.3g") {
  if (!std::isfinite(x)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, fmt, x);
  return b;
}

std::string pct(double x) { return std::isfinite(x) ? f(100 * x, "%.1f") + " %" : "–"; }

// " (accepted 790 = 98.6 %, contributing to the filter; rejected_gate 11)" from vision's status counts.
std::string vision_breakdown(const FlownCounts& c) {
  if (c.vision_status.empty() || c.vision_measurements == 0) return "";
  const std::string accepted_name = to_string(VisionStatus::kAccepted);
  const auto acc = c.vision_status.find(accepted_name);
  const size_t accepted = acc == c.vision_status.end() ? 0 : acc->second;
  std::string s = " (accepted " + std::to_string(accepted) + " = " +
                  pct(double(accepted) / double(c.vision_measurements)) + ", contributing to the filter";
  for (const auto& [status, n] : c.vision_status)
    if (status != accepted_name) s += "; " + status + " " + std::to_string(n);
  return s + ")";
}

// How much of the scene gets depth at all: the share of the pixels that can have depth (rendered, in
// the right camera's view, not occluded there) with an estimate, per band of rendered depth.
std::string coverage_md(const EvalResult& r) {
  if (!std::isfinite(r.true_pose_depth.coverage_mean) || r.coverage_bands_m.size() != 2) return "";
  const std::string near = f(r.coverage_bands_m[0], "%.0f"), far = f(r.coverage_bands_m[1], "%.0f");
  std::ostringstream s;
  s << "\nCoverage of the pixels that can have depth (rendered depth exists, the point is in the right camera's view and not "
       "occluded there), mean over frames, and the error of the covered pixels against the rendered depth: RMS (the few "
       "pixels across depth edges and the far ones dominate it), mean |Δz|, and mean |Δz| / z:\n\n"
    << "| depth from | coverage | < " << near << " m | " << near << "–" << far << " m | > " << far
    << " m | Δz covered, RMS [m] (% of scene depth) | mean \\|Δz\\| [m] (% of scene depth) | mean \\|Δz\\| / z |\n"
    << "|---|---|---|---|---|---|---|---|\n";
  auto row = [&](const std::string& name, const DepthStats& d) {
    s << "| " << name << " | " << pct(d.coverage_mean);
    for (size_t b = 0; b < 3; ++b) s << " | " << (b < d.coverage_band_mean.size() ? pct(d.coverage_band_mean[b]) : "–");
    s << " | " << f(d.dz_covered_mean_m) << " (" << pct(d.dz_covered_mean_m / r.scene_depth_mean_rendered_m) << ") | "
      << f(d.dz_covered_abs_mean_m) << " (" << pct(d.dz_covered_abs_mean_m / r.scene_depth_mean_rendered_m) << ") | "
      << pct(d.dz_covered_rel_mean) << " |\n";
  };
  row("true pose", r.true_pose_depth);
  for (const std::string& c : all_configs()) {
    const auto it = r.configs.find(c);
    if (it != r.configs.end() && it->second.depth.present) row(c, it->second.depth);
  }
  s << "\n![depth coverage per band](plots/coverage.png)\n";
  return s.str();
}

nlohmann::json floors_json(const EvalResult& r, std::string& md) {
  nlohmann::json j = nlohmann::json::object();
  std::ostringstream s;
  auto check = [&](const std::string& name, bool available, bool pass, const std::string& text) {
    j[name] = {{"available", available}, {"pass", available && pass}};
    s << "| " << text << " | " << (available ? (pass ? "**pass**" : "**FAIL**") : "not evaluated") << " |\n";
  };
  s << "| floor | result |\n|---|---|\n";
  const auto full = r.configs.find("full"), fixed = r.configs.find("fixed");
  const bool has_full = full != r.configs.end() && full->second.depth.present;
  const bool has_fixed = fixed != r.configs.end() && fixed->second.depth.present;
  check("full_incomplete_mean_le_15pct", has_full, has_full && full->second.depth.incomplete_mean <= kFloorIncompleteFull,
        "full: Δ# mean " + (has_full ? pct(full->second.depth.incomplete_mean) : "–") + " ≤ 15 %");
  check("full_dz_mean_le_3pct_scene", has_full && std::isfinite(r.scene_depth_mean_m),
        has_full && full->second.depth.dz_mean_m <= kFloorDzFraction * r.scene_depth_mean_m,
        "full: Δz mean " + (has_full ? f(full->second.depth.dz_mean_m) : "–") + " m ≤ 3 % of scene depth (" +
            f(kFloorDzFraction * r.scene_depth_mean_m) + " m)");
  check("fixed_incomplete_mean_gt_50pct", has_fixed, has_fixed && fixed->second.depth.incomplete_mean > kFloorIncompleteFixed,
        "fixed: Δ# mean " + (has_fixed ? pct(fixed->second.depth.incomplete_mean) : "–") + " > 50 %");
  md = s.str();
  return j;
}

/// Where the numbers came from when they were recorded from the DDS components, and what the recording saw.
std::string flown_markdown(const EvalResult& r) {
  std::ostringstream s;
  std::string published;
  for (const auto& [c, m] : r.configs) {
    if (m.depth.published) published = c;
  }
  s << "## The path that flies\n\nEvery estimate below was published by the filter components over DDS and recorded in `"
    << r.flown.source << "`. The flight had " << r.flown.pairs << " stereo pairs; the depth component published "
    << r.flown.depth_maps << " depth maps (" << pct(r.flown.pairs ? double(r.flown.depth_maps) / double(r.flown.pairs) : NAN)
    << "; it drops the pairs it cannot finish before the next one arrives, and best-effort maps can be lost on the way to "
       "the recorder) and " << r.flown.depth_summaries << " summaries. Vision published " << r.flown.vision_measurements
    << " relative poses" << vision_breakdown(r.flown) << ". /diagnostics: " << r.flown.diagnostics << " messages, " << r.flown.diagnostics_not_ok
    << " with a status above OK.\n\n";
  if (!published.empty()) {
    s << "Depth: **" << published << "**'s row scores every recorded map as published. The other configurations' maps "
      << "are recomputed offline by the same depth stage from their recorded estimates, on "
      << (r.frames_step == 1 ? std::string("all") : "every " + std::to_string(r.frames_step) + "th")
      << " of those frames (each costs a depth computation).\n\n";
  }
  s << "| configuration | estimates | NEES mean (6 dof; 95 % of single draws in [1.24, 14.4]) | health (estimates per status) |\n"
       "|---|---|---|---|\n";
  for (const std::string& c : all_configs()) {
    const auto it = r.configs.find(c);
    if (it == r.configs.end()) continue;
    std::string health;
    for (const auto& [status, n] : it->second.status_counts) health += (health.empty() ? "" : ", ") + status + " " + std::to_string(n);
    s << "| " << c << " | " << it->second.num_estimates << " | " << f(it->second.nees_mean) << " | " << health << " |\n";
  }
  s << "\n";
  return s.str();
}

// Which inputs each configuration fuses, and which of them this rig has.
std::string sources_markdown(const EvalResult& r) {
  std::ostringstream s;
  s << "Sources:";
  const char* sep = " ";
  for (const std::string& c : all_configs()) {
    s << sep << c << " = " << filter::sources_of(filter::mode_from_string(c));
    sep = "; ";
  }
  s << ". ";
  if (!r.wing_model.empty()) s << "Wing prior: " << r.wing_model << ". ";
  if (r.rig_imus == RigImus::kTwo) {
    s << "This rig has an IMU on each camera (sensor.yaml `imus: 2`): every source.\n\n";
  } else {
    s << "This rig has " << (r.rig_imus == RigImus::kOne ? "one IMU, shared by both cameras" : "no IMU")
      << " (sensor.yaml `imus: " << static_cast<int>(r.rig_imus)
      << "`), which says nothing of the flex between the cameras: the configurations that need two IMUs are not run.\n\n";
  }
  return s.str();
}

std::string report_markdown(const EvalResult& r, const std::string& floors_md) {
  std::ostringstream s;
  s << "# flexstereo evaluation\n\n"
    << "Reproduces the paper's evaluation (Hinzmann et al., *Flexible Stereo*). How every metric is computed: "
       "`docs/evaluation.md`. Every number below can be recomputed from the files next to this report "
       "(`estimates/*.csv` in the dataset's ground-truth format, `depth/*/<t_ns>.tiff`, `errors/*.csv`, "
       "`depth_errors.csv`, `metrics.json`).\n\n";
  if (!r.flown.source.empty()) s << flown_markdown(r);
  s << "True deviation σ (Table \"gt\"): rotation [" << f(r.true_sigma[0] * 180 / M_PI) << ", "
    << f(r.true_sigma[1] * 180 / M_PI) << ", " << f(r.true_sigma[2] * 180 / M_PI) << "] deg (paper 1.9, 7.1e-3, 1.3e-2), "
    << "position [" << f(r.true_sigma[3] * 1e3) << ", " << f(r.true_sigma[4] * 1e3) << ", " << f(r.true_sigma[5] * 1e3)
    << "] mm (paper 0.27, 3.0, 50.5).\n\n";
  s << sources_markdown(r);

  s << "## Relative pose RMSE (Table \"est\")\n\n"
    << "| configuration | δθx [deg] | δθy [deg] | δθz [deg] | Δpx [mm] | Δpy [mm] | Δpz [mm] | NRMSE median (paper) | NRMSE mean | unfloored median | estimates |\n"
    << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& c : all_configs()) {
    const auto it = r.configs.find(c);
    if (it == r.configs.end()) continue;
    const ConfigMetrics& m = it->second;
    s << "| " << c << " | " << f(m.rmse_rot_deg.x()) << " | " << f(m.rmse_rot_deg.y()) << " | " << f(m.rmse_rot_deg.z())
      << " | " << f(m.rmse_pos_mm.x()) << " | " << f(m.rmse_pos_mm.y()) << " | " << f(m.rmse_pos_mm.z()) << " | "
      << f(m.nrmse_median) << " (" << f(paper::nrmse_median(c)) << ") | " << f(m.nrmse_mean) << " | "
      << f(m.nrmse_median_raw) << " | " << m.num_estimates << " |\n";
    for (const paper::PoseRmse& p : paper::kRmse) {
      if (c == p.config) {
        s << "| *paper " << c << "* | " << p.rot_deg[0] << " | " << p.rot_deg[1] << " | " << p.rot_deg[2] << " | "
          << p.pos_mm[0] << " | " << p.pos_mm[1] << " | " << p.pos_mm[2] << " | | | | |\n";
      }
    }
  }
  s << "\nNRMSE: per estimate ‖δ ⊘ σ̃‖/√6 with σ̃ the true deviation's σ floored at (" << f(r.sigma_floor_rot_rad)
    << " rad, " << f(r.sigma_floor_pos_m) << " m) per axis; \"unfloored\" uses σ itself (docs/evaluation.md). The paper does not define its "
       "normalisation, so compare the per-axis RMSE above (Table \"est\") first.\n"
    << "\n![error over time](plots/pose_errors.png)\n\n![normalised RMSE](plots/nrmse_box.png)\n\n";
  if (r.flown.pairs > 0) {
    s << "Each configuration's error inside the ±3σ it published: `plots/consistency_<config>.png`, e.g.\n\n"
         "![full: error and published 3 sigma](plots/consistency_full.png)\n\n";
  }

  s << "## Depth maps\n\nMean scene depth over the valid pixels of D(T): **" << f(r.scene_depth_mean_m, "%.1f")
    << " m** (paper " << paper::kSceneDepthM << " m; renderer ground truth of the same frames: " << f(r.scene_depth_mean_rendered_m, "%.1f") << " m).\n\n"
    << "| configuration | Δz mean [m] | Δz median [m] | Δ# mean | Δ# median | frames | Δz / Δ# vs rendered depth |\n"
    << "|---|---|---|---|---|---|---|\n";
  for (const std::string& c : all_configs()) {
    const auto it = r.configs.find(c);
    if (it == r.configs.end() || !it->second.depth.present) continue;
    const DepthStats& d = it->second.depth;
    s << "| " << c << (d.published ? " (published)" : "") << " | " << f(d.dz_mean_m) << " | " << f(d.dz_median_m) << " | " << pct(d.incomplete_mean) << " | "
      << pct(d.incomplete_median) << " | " << d.frames << " | " << f(d.dz_mean_vs_rendered_m) << " m / "
      << pct(d.incomplete_mean_vs_rendered) << " |\n";
  }
  for (const auto& [name, d] : {std::pair{"full (estimate)", paper::kDepthFull}, std::pair{"fixed", paper::kDepthFixed}}) {
    s << "| *paper " << name << "* | " << d.dz_mean_m << " | " << d.dz_median_m << " | " << pct(d.incomplete_mean) << " | "
      << pct(d.incomplete_median) << " | | |\n";
  }
  s << coverage_md(r);
  s << "\nRelative to the scene depth: paper full Δz mean = "
    << f(100 * paper::kDepthFull.dz_mean_m / paper::kSceneDepthM, "%.1f") << " %, fixed "
    << f(100 * paper::kDepthFixed.dz_mean_m / paper::kSceneDepthM, "%.1f") << " %.\n\n" << floors_md << "\n"
    << "![depth errors](plots/depth_box.png)\n\n";
  for (int64_t t : r.triptych_t_ns) s << "![triptych " << t << "](plots/triptych_" << t << ".png)\n\n";

  if (!r.noise_sweep.empty()) {
    s << "## IMU noise sweep (paper Fig. \"noise\")\n\n| noise variance × | configuration | NRMSE median | NRMSE mean | δθx RMSE [deg] | Δpz RMSE [mm] |\n|---|---|---|---|---|---|\n";
    for (const auto& p : r.noise_sweep) {
      for (const auto& [c, m] : p.configs) {
        s << "| " << p.multiplier << " | " << c << " | " << f(m.nrmse_median) << " | " << f(m.nrmse_mean) << " | "
          << f(m.rmse_rot_deg.x()) << " | " << f(m.rmse_pos_mm.z()) << " |\n";
      }
    }
    s << "\n![noise sweep](plots/noise_sweep.png)\n";
  }
  return s.str();
}

bool python_has_matplotlib(const std::string& python) {
  if (!std::filesystem::exists(python)) return false;
  const std::string cmd = "'" + python + "' -c 'import matplotlib, numpy, PIL' >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

}  // namespace

void write_outputs(EvalResult& r, const EvalOptions& o) {
  nlohmann::json j;
  j["scene_depth_mean_m"] = num(r.scene_depth_mean_m);
  j["scene_depth_mean_rendered_m"] = num(r.scene_depth_mean_rendered_m);
  if (std::isfinite(r.true_pose_depth.coverage_mean)) {
    j["coverage_bands_m"] = r.coverage_bands_m;
    add_coverage_json(j["true_pose_depth"], r.true_pose_depth);
  }
  j["true_sigma"] = {{"rot_deg", vec(r.true_sigma.head<3>() * 180 / M_PI)}, {"pos_mm", vec(r.true_sigma.tail<3>() * 1e3)}};
  j["rig_imus"] = static_cast<int>(r.rig_imus);
  if (!r.wing_model.empty()) j["wing_model"] = r.wing_model;
  j["configs"] = nlohmann::json::object();
  for (const auto& [c, m] : r.configs) j["configs"][c] = config_json(m);
  j["triptych_t_ns"] = r.triptych_t_ns;
  if (!r.flown.source.empty()) {
    const FlownCounts& c = r.flown;
    j["flown"] = {{"source", c.source}, {"pairs", c.pairs}, {"depth_maps", c.depth_maps},
                  {"depth_summaries", c.depth_summaries}, {"vision_measurements", c.vision_measurements},
                  {"diagnostics", c.diagnostics}, {"diagnostics_not_ok", c.diagnostics_not_ok},
                  {"vision_status", c.vision_status},
                  {"offline_depth_frames_step", r.frames_step}};
  }
  j["preview_depth_range_m"] = {o.preview_min_depth_m, o.preview_max_depth_m};
  if (!r.noise_sweep.empty()) {
    j["noise_sweep"] = nlohmann::json::array();
    for (const auto& p : r.noise_sweep) {
      nlohmann::json cj = nlohmann::json::object();
      for (const auto& [c, m] : p.configs) cj[c] = config_json(m);
      j["noise_sweep"].push_back({{"multiplier", p.multiplier}, {"configs", cj}});
    }
  }
  std::string floors_md;
  j["floors"] = floors_json(r, floors_md);
  r.json = j;
  r.metrics_path = r.out_dir + "/metrics.json";
  r.report_path = r.out_dir + "/report.md";
  // Each written whole under a temporary name, then renamed: a report is there only if it is complete.
  auto write_whole = [](const std::string& path, const std::string& text) {
    const std::string tmp = path + ".tmp";
    {
      std::ofstream f(tmp);
      if (!(f << text)) throw std::runtime_error("eval: cannot write " + tmp);
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) throw std::runtime_error("eval: cannot write " + path + ": " + ec.message());
  };
  write_whole(r.metrics_path, j.dump(2) + "\n");
  write_whole(r.report_path, report_markdown(r, floors_md));
  run_plots(r.out_dir, o);
}

void run_plots(const std::string& out_dir, const EvalOptions& o) {
  if (!o.make_plots) return;
  std::string script = o.plot_script;
  if (script.empty()) {
    try {
      script = find_data("tools/plot_eval.py");
    } catch (const std::runtime_error& e) {
      spdlog::warn("eval: no PNG plots: {}", e.what());
      return;
    }
  }
  if (!std::filesystem::exists(script)) {
    spdlog::warn("eval: plot script {} not found: no PNG plots", script);
  } else if (!python_has_matplotlib(o.python)) {
    spdlog::warn("eval: {} with matplotlib/numpy/PIL not available: no PNG plots (data files are written)", o.python);
  } else {
    const std::string cmd = "'" + o.python + "' '" + script + "' '" + out_dir + "'";
    if (std::system(cmd.c_str()) != 0) spdlog::warn("eval: plotting failed: {}", cmd);
  }
}

}  // namespace flexstereo::eval
