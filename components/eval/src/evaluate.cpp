// evaluate_estimates: pose and depth metrics of every configuration, and all files behind the report.
#include "flexstereo/eval/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "flexstereo/eval/metrics.hpp"
#include <spdlog/spdlog.h>

namespace flexstereo::eval {
namespace fs = std::filesystem;

const std::vector<std::string>& all_configs() {
  // The paper's four, then the IMUs alone (no prior, no vision): the mode the paper reports as diverging.
  static const std::vector<std::string> c = {"fixed", "visual_prior", "imu_prior", "full", "imu_only"};
  return c;
}

EvalOptions EvalOptions::from_config(const ConfigNode& c) {
  EvalOptions o;
  o.frames_step = c.get_int_in_range("frames_step", o.frames_step, 1, 1000000);
  o.max_depth_frames = c.get_int_in_range("max_depth_frames", o.max_depth_frames, 0, 1000000);
  if (c.has("depth_configs")) o.depth_configs = c.get<std::vector<std::string>>("depth_configs", {});
  o.write_depth_maps = c.get<bool>("write_depth_maps", o.write_depth_maps);
  o.triptych_frames = c.get_int_in_range("triptych_frames", o.triptych_frames, 0, 20);
  o.make_plots = c.get<bool>("make_plots", o.make_plots);
  o.python = c.get<std::string>("python", o.python);
  o.min_true_sigma_rot_rad = c.get_in_range("min_true_sigma_rot_rad", o.min_true_sigma_rot_rad, 1e-300, 1.0);
  o.min_true_sigma_pos_m = c.get_in_range("min_true_sigma_pos_m", o.min_true_sigma_pos_m, 1e-12, 1.0);
  o.plot_script = c.get<std::string>("plot_script", o.plot_script);
  if (!o.plot_script.empty()) o.plot_script = c.resolve_path(o.plot_script);
  const ConfigNode pv = c.child("preview");
  o.preview_min_depth_m = pv.get_in_range("min_depth_m", o.preview_min_depth_m, 1e-3, 1e6);
  o.preview_max_depth_m = pv.get_in_range("max_depth_m", o.preview_max_depth_m, 1e-3, 1e6);
  if (o.preview_max_depth_m <= o.preview_min_depth_m) throw c.error("preview", "max_depth_m must exceed min_depth_m");
  if (c.has("recording")) {
    const ConfigNode rec = c.child("recording");
    o.recorded_depth_topic = rec.get<std::string>("depth_image_topic", o.recorded_depth_topic);
    o.recorded_depth_config = rec.get<std::string>("depth_config", o.recorded_depth_config);
    if (std::find(all_configs().begin(), all_configs().end(), o.recorded_depth_config) == all_configs().end())
      throw rec.error("depth_config", "unknown configuration '" + o.recorded_depth_config + "'");
  }
  if (c.has("coverage")) {
    const ConfigNode cv = c.child("coverage");
    const std::vector<double> bands = cv.get_vector("bands_m", o.coverage_bands_m, 2);
    if (!(bands[0] > 0.0 && bands[1] > bands[0])) throw cv.error("bands_m", "need 0 < near < far");
    o.coverage_bands_m = bands;
    o.occlusion_tolerance = cv.get_in_range("occlusion_tolerance", o.occlusion_tolerance, 0.0, 1.0);
  }
  const std::string depth_params = c.get<std::string>("depth_params", "");
  if (!depth_params.empty()) {
    const ConfigNode d = ConfigNode::load_file(c.resolve_path(depth_params));
    o.depth = depth::DepthOptions::from_config(d);
    d.check_all_used();
  }
  for (const std::string& name : o.depth_configs) {
    if (std::find(all_configs().begin(), all_configs().end(), name) == all_configs().end()) {
      throw c.error("depth_configs", "unknown configuration '" + name + "' (fixed|visual_prior|imu_prior|full|imu_only)");
    }
  }
  return o;
}

std::string EvalOptions::summary() const {
  std::ostringstream s;
  s << "eval: frames_step=" << frames_step << " max_depth_frames=" << max_depth_frames << " depth_configs=[";
  for (size_t i = 0; i < depth_configs.size(); ++i) s << (i ? "," : "") << depth_configs[i];
  s << "] write_depth_maps=" << write_depth_maps << " triptych_frames=" << triptych_frames
    << " make_plots=" << make_plots << " python=" << python << "\n"
    << depth.summary();
  return s.str();
}

ConfigMetrics evaluate_pose(const std::vector<StampedPose>& truth, const std::vector<StampedPose>& estimates,
                            const Vec6& true_sigma) {
  ConfigMetrics m;
  const PoseErrorSeries e = pose_errors(truth, estimates);
  m.num_estimates = e.delta.size();
  if (e.delta.empty()) return m;
  const Vec6 rmse = rmse_per_axis(e.delta);
  m.rmse_rot_deg = rmse.head<3>() * 180.0 / M_PI;
  m.rmse_pos_mm = rmse.tail<3>() * 1e3;
  const std::vector<double> n = normalised_errors(e.delta, true_sigma);
  m.nrmse_median = median(n);
  m.nrmse_mean = mean(n);
  m.nrmse_p25 = percentile(n, 0.25);
  m.nrmse_p75 = percentile(n, 0.75);
  m.nrmse_axis = rmse.cwiseQuotient(true_sigma);
  return m;
}

namespace {

void write_errors_csv(const std::string& path, const PoseErrorSeries& e, const std::vector<double>& nrmse) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("eval: cannot write " + path);
  f << "# timestamp_ns, dtheta_x_deg, dtheta_y_deg, dtheta_z_deg, dp_x_mm, dp_y_mm, dp_z_mm, nrmse\n";
  char line[256];
  for (size_t i = 0; i < e.delta.size(); ++i) {
    const Vec6& d = e.delta[i];
    std::snprintf(line, sizeof line, "%lld,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", (long long)e.t_ns[i],
                  d[0] * 180 / M_PI, d[1] * 180 / M_PI, d[2] * 180 / M_PI, d[3] * 1e3, d[4] * 1e3, d[5] * 1e3,
                  nrmse[i]);
    f << line;
  }
}

// The published sigma of each estimate, in the errors' units (plots/consistency_<config>.png).
void write_sigma_csv(const std::string& path, const std::vector<StampedPose>& est, const std::vector<Mat6>& cov) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("eval: cannot write " + path);
  f << "# timestamp_ns, sigma_theta_x_deg, sigma_theta_y_deg, sigma_theta_z_deg, sigma_p_x_mm, sigma_p_y_mm, sigma_p_z_mm\n";
  char line[256];
  for (size_t i = 0; i < est.size() && i < cov.size(); ++i) {
    const Vec6 s = cov[i].diagonal().cwiseMax(0.0).cwiseSqrt();
    std::snprintf(line, sizeof line, "%lld,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", (long long)est[i].t_ns, s[0] * 180 / M_PI,
                  s[1] * 180 / M_PI, s[2] * 180 / M_PI, s[3] * 1e3, s[4] * 1e3, s[5] * 1e3);
    f << line;
  }
}

std::vector<StampedPose> to_c1_c2(const StereoRig& rig, const std::vector<StampedPose>& T_i1_i2) {
  std::vector<StampedPose> out;
  out.reserve(T_i1_i2.size());
  for (const StampedPose& s : T_i1_i2) out.push_back({s.t_ns, rig.T_c1_c2(s.T)});
  return out;
}

void check_series(const std::string& name, const std::vector<StampedPose>& s) {
  if (s.empty()) throw std::runtime_error("eval: configuration '" + name + "' has no estimates");
  for (size_t i = 1; i < s.size(); ++i) {
    if (s[i].t_ns <= s[i - 1].t_ns) {
      throw std::runtime_error("eval: estimates of '" + name + "' are not strictly increasing in time at index " +
                               std::to_string(i));
    }
  }
}

struct FrameDepthRow {
  int64_t t_ns;
  std::string config;
  DepthComparison vs_true, vs_rendered;
  DepthCoverage coverage;
};

/// Mean of δᵀ Σ⁻¹ δ over the estimates inside the truth range (Σ from the recording, [δθ, p] order;
/// δ is quadratic there, so the filter's error side and sign do not matter). NaN without covariances.
double mean_nees(const std::vector<StampedPose>& truth, const std::vector<StampedPose>& est,
                 const std::vector<Mat6>& cov) {
  if (cov.size() != est.size()) return NAN;
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    const auto T_true = dataset::interpolate_pose(truth, est[i].t_ns);
    if (!T_true || !cov[i].allFinite()) continue;
    const Eigen::LDLT<Mat6> ldlt(cov[i]);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0).all()) continue;
    const Vec6 d = pose_error(*T_true, est[i].T);
    sum += d.dot(ldlt.solve(d));
    ++n;
  }
  return n ? sum / double(n) : NAN;
}

/// Dataset frames to score: every Nth with truth, or every recorded depth map's frame (all of them).
std::vector<size_t> depth_frames(const dataset::Dataset& ds, const EvalOptions& o, const FlownRecord* flown) {
  std::vector<size_t> frames;
  if (flown && !flown->depth_stamps.empty()) {
    size_t i = 0;
    for (const int64_t t : flown->depth_stamps) {
      while (i < ds.frames().size() && ds.frames()[i].t_ns < t) ++i;
      if (i == ds.frames().size()) break;
      if (ds.frames()[i].t_ns == t && ds.gt_T_c1_c2_at(t)) frames.push_back(i);
    }
  } else {
    for (size_t i = 0; i < ds.frames().size(); i += size_t(o.frames_step)) {
      if (ds.gt_T_c1_c2_at(ds.frames()[i].t_ns)) frames.push_back(i);
    }
  }
  if (o.max_depth_frames > 0 && frames.size() > size_t(o.max_depth_frames)) frames.resize(size_t(o.max_depth_frames));
  return frames;
}

}  // namespace

EvalResult evaluate_estimates(const dataset::Dataset& ds,
                              const std::map<std::string, std::vector<StampedPose>>& estimates_by_config,
                              const EvalOptions& o, const std::string& out_dir, const FlownRecord* flown) {
  const std::vector<StampedPose>& truth = ds.gt_T_i1_i2();
  if (truth.size() < 2) throw std::runtime_error("eval: dataset " + ds.dir() + " has no relative ground truth (T_i1_i2)");
  if (estimates_by_config.empty()) throw std::runtime_error("eval: no estimates given");
  for (const auto& [name, s] : estimates_by_config) check_series(name, s);
  for (const char* dir : {"", "/estimates", "/errors", "/depth", "/plots"}) {
    std::error_code ec;
    fs::create_directories(out_dir + dir, ec);
    if (ec) throw std::runtime_error("eval: cannot create " + out_dir + dir + ": " + ec.message());
  }
  // An earlier run's report would look like this one's if this run stops before writing its own.
  for (const char* stale : {"/report.md", "/metrics.json"}) {
    std::error_code ec;
    fs::remove(out_dir + stale, ec);
  }

  EvalResult r;
  r.out_dir = out_dir;
  r.true_sigma = deviation_sigma(truth, mean_pose(truth));
  r.rig_imus = ds.rig().imus;
  r.wing_model = o.wing_model;
  const Vec6 sigma_floor = (Vec6() << Vec3::Constant(o.min_true_sigma_rot_rad), Vec3::Constant(o.min_true_sigma_pos_m)).finished();
  const Vec6 sigma = r.true_sigma.cwiseMax(sigma_floor);
  r.sigma_floor_rot_rad = o.min_true_sigma_rot_rad;
  r.sigma_floor_pos_m = o.min_true_sigma_pos_m;

  // ---- Pose metrics and per-estimate files. ----
  for (const auto& [name, est] : estimates_by_config) {
    ConfigMetrics m = evaluate_pose(truth, est, sigma);
    m.nrmse_median_raw = evaluate_pose(truth, est, r.true_sigma.cwiseMax(1e-300)).nrmse_median;
    const PoseErrorSeries e = pose_errors(truth, est);
    if (e.delta.empty()) throw std::runtime_error("eval: no estimate of '" + name + "' lies inside the ground-truth time range");
    write_errors_csv(out_dir + "/errors/" + name + ".csv", e, normalised_errors(e.delta, sigma));
    dataset::write_pose_csv(out_dir + "/estimates/" + name + "_T_i1_i2.csv", est);
    dataset::write_pose_csv(out_dir + "/estimates/" + name + "_T_c1_c2.csv", to_c1_c2(ds.rig(), est));
    if (flown) {
      const auto cov = flown->cov_theta_p.find(name);
      if (cov != flown->cov_theta_p.end()) {
        m.nees_mean = mean_nees(truth, est, cov->second);
        write_sigma_csv(out_dir + "/errors/" + name + "_sigma.csv", est, cov->second);
      }
      const auto st = flown->status_counts.find(name);
      if (st != flown->status_counts.end()) m.status_counts = st->second;
    }
    r.configs[name] = m;
    spdlog::info("eval: {:<12} {} estimates, nrmse median {:.3f}", name, m.num_estimates, m.nrmse_median);
  }

  // ---- Depth: D(T) from the true pose, D(T̂) per configuration, on every Nth frame. ----
  std::vector<std::string> depth_configs;
  for (const std::string& c : o.depth_configs) {
    if (estimates_by_config.count(c)) depth_configs.push_back(c);
  }
  depth::DepthOptions dopt = o.depth;
  dopt.output_disparity = dopt.output_point_cloud = dopt.output_preview = dopt.output_obstacle = false;
  depth::StereoDepth stage_true(ds.rig(), dopt);
  std::map<std::string, depth::StereoDepth> stages;
  for (const std::string& c : depth_configs) stages.emplace(c, depth::StereoDepth(ds.rig(), dopt));

  const std::vector<size_t> frames = depth_frames(ds, o, flown);
  // No recorded maps (a recording without the depth topic): every configuration's maps are offline ones.
  const bool flown_depth = flown && !flown->depth_stamps.empty();
  const std::string published = flown_depth ? flown->depth_config : "";
  if (flown) {
    if (!published.empty() && !estimates_by_config.count(published))
      throw std::runtime_error("eval: the recorded depth maps are '" + published + "''s, which has no estimates");
    if (!published.empty() && std::find(depth_configs.begin(), depth_configs.end(), published) == depth_configs.end())
      depth_configs.push_back(published);
    r.flown = flown->counts;
    r.flown.pairs = ds.frames().size();
    r.flown.depth_maps = flown->depth_stamps.size();
  }
  r.frames_step = flown_depth ? o.frames_step : 1;
  std::vector<FrameDepthRow> rows;
  double depth_sum = 0, rendered_sum = 0;
  size_t depth_n = 0, rendered_n = 0;
  if (!depth_configs.empty() && !frames.empty()) {
    for (const std::string& d : std::vector<std::string>{"true"}) fs::create_directories(out_dir + "/depth/" + d);
    for (const std::string& c : depth_configs) fs::create_directories(out_dir + "/depth/" + c);
  }
  const StereoVisibility visibility(ds.rig().cam1, ds.rig().cam2);
  for (size_t k = 0; k < frames.size() && !depth_configs.empty(); ++k) {
    const size_t i = frames[k];
    const int64_t t = ds.frames()[i].t_ns;
    const cv::Mat left = ds.load_left(i), right = ds.load_right(i), rendered = ds.load_depth(i);
    const depth::DepthFrame f_true = stage_true.process(left, right, *ds.gt_T_c1_c2_at(t));
    if (!f_true.ok()) throw std::runtime_error("eval: depth with the true pose failed at t=" + std::to_string(t) + ": " + f_true.message);
    size_t n = 0;
    const double m = mean_valid_depth(f_true.depth_m, &n);
    if (n) {
      depth_sum += m * double(n);
      depth_n += n;
    }
    if (!rendered.empty()) {
      const double mr = mean_valid_depth(rendered, &n);
      if (n) {
        rendered_sum += mr * double(n);
        rendered_n += n;
      }
    }
    std::map<std::string, cv::Mat> maps{{"true", f_true.depth_m}};
    const cv::Mat visible = rendered.empty() ? cv::Mat() : visibility.mask(rendered, *ds.gt_T_c1_c2_at(t), o.occlusion_tolerance);
    auto coverage_of = [&](const cv::Mat& D) {
      return rendered.empty() ? DepthCoverage{} : depth_coverage(rendered, visible, D, o.coverage_bands_m);
    };
    for (const std::string& c : depth_configs) {
      cv::Mat D_hat;
      if (c == published) {
        D_hat = flown->load_depth(t);
        if (D_hat.size() != f_true.depth_m.size() || D_hat.type() != CV_32FC1)
          throw std::runtime_error("eval: the recorded depth map at t=" + std::to_string(t) + " is not a " +
                                   std::to_string(f_true.depth_m.cols) + "x" + std::to_string(f_true.depth_m.rows) +
                                   " 32FC1 image of this dataset's camera");
      } else {
        // Offline maps of the other configurations: every frames_step-th recorded frame (each costs a
        // depth computation; the flown maps are all scored).
        if (flown_depth && k % size_t(o.frames_step) != 0) continue;
        const auto T_hat = dataset::interpolate_pose(estimates_by_config.at(c), t);
        if (!T_hat) continue;
        const depth::DepthFrame f = stages.at(c).process(left, right, ds.rig().T_c1_c2(*T_hat));
        if (!f.ok()) throw std::runtime_error("eval: depth of '" + c + "' failed at t=" + std::to_string(t) + ": " + f.message);
        D_hat = f.depth_m;
      }
      FrameDepthRow row{t, c, compare_depth(f_true.depth_m, D_hat), {}, coverage_of(D_hat)};
      if (!rendered.empty()) row.vs_rendered = compare_depth(rendered, D_hat);
      rows.push_back(row);
      maps[c] = D_hat;
    }
    if (!rendered.empty()) {
      rows.push_back({t, "true", compare_depth(rendered, f_true.depth_m), compare_depth(rendered, f_true.depth_m),
                      coverage_of(f_true.depth_m)});
    }
    if (o.write_depth_maps) {
      for (const auto& [name, D] : maps) dataset::write_depth_tiff(out_dir + "/depth/" + name + "/" + std::to_string(t) + ".tiff", D);
    }
    if ((k + 1) % std::max<size_t>(1, frames.size() / 10) == 0 || k + 1 == frames.size()) {
      spdlog::info("eval: depth {}/{} frames", k + 1, frames.size());
    }
  }
  r.coverage_bands_m = o.coverage_bands_m;
  r.scene_depth_mean_m = depth_n ? depth_sum / double(depth_n) : NAN;
  r.scene_depth_mean_rendered_m = rendered_n ? rendered_sum / double(rendered_n) : NAN;

  // Per-configuration depth statistics over frames.
  {
    std::ofstream f(out_dir + "/depth_errors.csv");
    if (!f) throw std::runtime_error("eval: cannot write " + out_dir + "/depth_errors.csv");
    f << "# timestamp_ns, config, dz_rms_m, incomplete, n_ref_valid, dz_rms_vs_rendered_m, incomplete_vs_rendered, "
         "coverage, coverage per band (nearest first, coverage.bands_m), dz_rms_covered_m, dz_abs_mean_covered_m, "
         "dz_rel_mean_covered\n";
    for (const FrameDepthRow& row : rows) {
      char line[256];
      std::snprintf(line, sizeof line, "%lld,%s,%.6g,%.6g,%zu,%.6g,%.6g,%.6g", (long long)row.t_ns, row.config.c_str(),
                    row.vs_true.dz_rms_m, row.vs_true.incomplete, row.vs_true.n_ref_valid, row.vs_rendered.dz_rms_m,
                    row.vs_rendered.incomplete, row.coverage.coverage());
      f << line;
      for (size_t b = 0; b <= o.coverage_bands_m.size(); ++b) {
        std::snprintf(line, sizeof line, ",%.6g", b < row.coverage.can.size() ? row.coverage.coverage(b) : NAN);
        f << line;
      }
      std::snprintf(line, sizeof line, ",%.6g,%.6g,%.6g\n", row.coverage.dz_rms_m, row.coverage.dz_abs_mean_m,
                    row.coverage.dz_rel_mean);
      f << line;
    }
  }
  std::vector<std::string> with_true = depth_configs;
  if (!depth_configs.empty()) with_true.push_back("true");
  for (const std::string& c : with_true) {
    std::vector<double> dz, inc, dz_r, inc_r, cov, dz_cov, dz_abs, dz_rel;
    std::vector<std::vector<double>> cov_band(o.coverage_bands_m.size() + 1);
    for (const FrameDepthRow& row : rows) {
      if (row.config != c || !std::isfinite(row.vs_true.incomplete)) continue;
      dz.push_back(row.vs_true.dz_rms_m);
      inc.push_back(row.vs_true.incomplete);
      dz_r.push_back(row.vs_rendered.dz_rms_m);
      inc_r.push_back(row.vs_rendered.incomplete);
      cov.push_back(row.coverage.coverage());
      dz_cov.push_back(row.coverage.dz_rms_m);
      dz_abs.push_back(row.coverage.dz_abs_mean_m);
      dz_rel.push_back(row.coverage.dz_rel_mean);
      for (size_t b = 0; b < row.coverage.can.size() && b < cov_band.size(); ++b) cov_band[b].push_back(row.coverage.coverage(b));
    }
    DepthStats& s = c == "true" ? r.true_pose_depth : r.configs[c].depth;
    s.coverage_mean = mean(cov);
    s.dz_covered_mean_m = mean(dz_cov);
    s.dz_covered_abs_mean_m = mean(dz_abs);
    s.dz_covered_rel_mean = mean(dz_rel);
    s.coverage_band_mean.clear();
    for (const auto& b : cov_band) s.coverage_band_mean.push_back(mean(b));
    s.present = !inc.empty();
    s.published = c == published;
    s.frames = inc.size();
    s.dz_mean_m = mean(dz);
    s.dz_median_m = median(dz);
    s.incomplete_mean = mean(inc);
    s.incomplete_median = median(inc);
    s.dz_mean_vs_rendered_m = mean(dz_r);
    s.incomplete_mean_vs_rendered = mean(inc_r);
  }

  // Triptych frames: worst, median and best completeness of the fixed baseline (else the first config).
  const std::string ref = stages.count("fixed") ? "fixed" : (depth_configs.empty() ? "" : depth_configs.front());
  std::vector<std::pair<double, int64_t>> by_inc;
  for (const FrameDepthRow& row : rows) {
    if (row.config == ref && std::isfinite(row.vs_true.incomplete)) by_inc.emplace_back(row.vs_true.incomplete, row.t_ns);
  }
  std::sort(by_inc.begin(), by_inc.end());
  if (!by_inc.empty() && o.triptych_frames > 0) {
    const int n = std::min<int>(o.triptych_frames, int(by_inc.size()));
    for (int j = 0; j < n; ++j) {
      const size_t idx = n == 1 ? by_inc.size() - 1 : size_t(std::lround(double(by_inc.size() - 1) * (n - 1 - j) / (n - 1)));
      if (std::find(r.triptych_t_ns.begin(), r.triptych_t_ns.end(), by_inc[idx].second) == r.triptych_t_ns.end()) {
        r.triptych_t_ns.push_back(by_inc[idx].second);
      }
    }
  }
  if (!o.write_depth_maps) {  // recompute just the triptych frames (cheap) instead of holding every map
    for (int64_t t : r.triptych_t_ns) {
      size_t i = 0;
      while (ds.frames()[i].t_ns != t) ++i;
      const cv::Mat left = ds.load_left(i), right = ds.load_right(i);
      dataset::write_depth_tiff(out_dir + "/depth/true/" + std::to_string(t) + ".tiff",
                                stage_true.process(left, right, *ds.gt_T_c1_c2_at(t)).depth_m);
      for (const std::string& c : depth_configs) {
        const std::string path = out_dir + "/depth/" + c + "/" + std::to_string(t) + ".tiff";
        if (c == published) {
          dataset::write_depth_tiff(path, flown->load_depth(t));
          continue;
        }
        const auto T_hat = dataset::interpolate_pose(estimates_by_config.at(c), t);
        if (!T_hat) continue;
        dataset::write_depth_tiff(path, stages.at(c).process(left, right, ds.rig().T_c1_c2(*T_hat)).depth_m);
      }
    }
  }
  write_outputs(r, o);
  return r;
}

}  // namespace flexstereo::eval
