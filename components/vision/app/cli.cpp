#include "flexstereo/vision/cli.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "flexstereo/dataset/dataset.hpp"
#include "flexstereo/imageio/image_io.hpp"
#include "flexstereo/vision/vision.hpp"
#include <spdlog/spdlog.h>

namespace flexstereo::vision {
namespace {

struct CliArgs {
  std::string params, prior, dataset, left, right, sensor, out;
  int max_frames = 0;
};

double rotation_error_deg(const Quat& a, const Quat& b) { return log_so3(a.conjugate() * b).norm() * 180.0 / M_PI; }

nlohmann::json to_json(const VisionResult& r) {
  auto vec = [](const auto& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  nlohmann::json j;
  j["status"] = to_string(r.status);
  j["message"] = r.message;
  j["features"] = {r.num_features1, r.num_features2};
  j["matches"] = r.num_matches;
  j["band_rejected"] = r.num_band_rejected;
  j["inliers"] = r.num_inliers;
  j["timings_ms"] = {{"detect", r.timings.detect_ms}, {"match", r.timings.match_ms}, {"subpixel", r.timings.subpixel_ms},
                     {"ransac", r.timings.ransac_ms}, {"refine", r.timings.refine_ms}, {"total", r.timings.total_ms}};
  if (r.has_solution) {
    j["q_c1_c2_wxyz"] = {r.q_c1_c2.w(), r.q_c1_c2.x(), r.q_c1_c2.y(), r.q_c1_c2.z()};
    j["t_dir_c1_c2"] = vec(r.t_dir_c1_c2);
    j["delta_v"] = vec(r.delta_v);
    j["sigma_v_diag"] = vec(Vec6(r.Sigma_v.diagonal().cwiseSqrt()));
    j["rotation_only"] = r.rotation_only;
    if (r.rotation_only) j["direction_message"] = r.direction_message;
  }
  const Pose& T = r.measurement.T_i1_i2;
  j["measurement"] = {{"from_vision", r.measurement.from_vision},
                      {"p", vec(T.p)},
                      {"q_wxyz", {T.q.w(), T.q.x(), T.q.y(), T.q.z()}},
                      {"sigma_diag", vec(Vec6(r.measurement.covariance.diagonal().cwiseSqrt()))},
                      {"gate_ratio", vec(r.measurement.gate_ratio)}};
  return j;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double mean(const std::vector<double>& v) {
  if (v.empty()) return std::nan("");
  double sum = 0.0;
  for (double x : v) sum += x;
  return sum / v.size();
}

double rms(const std::vector<double>& v) {
  std::vector<double> sq;
  for (double x : v) sq.push_back(x * x);
  return std::sqrt(mean(sq));
}

void run_dataset(const CliArgs& a, const VisionOptions& opts) {
  const BaselinePrior stored = BaselinePrior::load(a.prior);  // the cheap input first: its errors come first
  const dataset::Dataset ds = dataset::Dataset::open(a.dataset);
  stored.validate_baseline(a.prior, ds.rig().imus);
  const BaselinePrior prior = stored.in_rig_frames(ds.rig());
  VisionRelativePose stage(opts, ds.rig(), prior);
  std::unique_ptr<std::ofstream> csv;
  if (!a.out.empty()) {
    csv = std::make_unique<std::ofstream>(a.out);
    if (!*csv) throw std::runtime_error("vision: cannot write --out '" + a.out + "'");
    *csv << "t_ns,status,features1,features2,matches,inliers,detect_ms,match_ms,ransac_ms,refine_ms,total_ms,"
            "rot_err_raw_deg,rot_err_fused_deg,rot_err_prior_deg,gate_max_ratio,gate_axis,prior_scale,message\n";
  }
  const size_t n = a.max_frames > 0 ? std::min<size_t>(a.max_frames, ds.frames().size()) : ds.frames().size();
  std::vector<double> err_raw, err_fused, err_prior, total_ms, nees, nees_roll, nees_fused;
  int accepted = 0;
  for (size_t i = 0; i < n; ++i) {
    const int64_t t = ds.frames()[i].t_ns;
    const VisionResult r = stage.process(ds.load_left(i), ds.load_right(i), t);
    accepted += r.status == VisionStatus::kAccepted;
    total_ms.push_back(r.timings.total_ms);
    double e_raw = std::nan(""), e_fused = std::nan(""), e_prior = std::nan("");
    if (const auto gt = ds.gt_T_i1_i2_at(t)) {
      const Pose gt_c = ds.rig().T_c1_c2(*gt);
      if (r.has_solution) e_raw = rotation_error_deg(gt_c.q, r.q_c1_c2);
      e_fused = rotation_error_deg(gt->q, r.measurement.T_i1_i2.q);
      e_prior = rotation_error_deg(gt->q, prior.T_mu.q);
      if (r.has_solution) {
        err_raw.push_back(e_raw);
        // Consistency of Sigma_v against the truth (6 DOF; the scale direction contributes ~0).
        const Vec6 e = r.delta_v - pose_error(prior.T_mu, *gt);
        nees.push_back(e.transpose() * r.Sigma_v.ldlt().solve(e));
        nees_roll.push_back(e(0) * e(0) / r.Sigma_v(0, 0));
      }
      err_fused.push_back(e_fused);
      err_prior.push_back(e_prior);
      // What the filter's visual_prior mode publishes, fused or fallen back, against its covariance.
      const Vec6 ef = pose_error(r.measurement.T_i1_i2, *gt);
      nees_fused.push_back(ef.transpose() * r.measurement.covariance.ldlt().solve(ef));
    }
    if (csv) {
      *csv << t << ',' << to_string(r.status) << ',' << r.num_features1 << ',' << r.num_features2 << ','
           << r.num_matches << ',' << r.num_inliers << ',' << r.timings.detect_ms << ',' << r.timings.match_ms
           << ',' << r.timings.ransac_ms << ',' << r.timings.refine_ms << ',' << r.timings.total_ms << ','
           << e_raw << ',' << e_fused << ',' << e_prior << ',';
      int axis = 0;
      const double g = r.measurement.gate_ratio.maxCoeff(&axis);
      static const char* kAxes[] = {"roll", "pitch", "yaw", "x", "y", "z"};
      *csv << g << ',' << kAxes[axis] << ',' << r.prior_scale << ",\"" << r.message << "\"\n";
    }
    if ((i + 1) % 10 == 0 || i + 1 == n) spdlog::info("vision: {}/{} frames", i + 1, n);
  }
  nlohmann::json s;
  s["frames"] = n;
  s["accepted"] = accepted;
  s["median_rotation_error_raw_deg"] = median(err_raw);
  s["median_rotation_error_fused_deg"] = median(err_fused);
  s["rms_rotation_error_fused_deg"] = rms(err_fused);
  s["max_rotation_error_fused_deg"] = err_fused.empty() ? std::nan("") : *std::max_element(err_fused.begin(), err_fused.end());
  s["mean_nees_fused"] = mean(nees_fused);  // chi^2_6 mean: 6
  s["prior_scale_at_end"] = stage.day_prior().scale();
  s["median_rotation_error_prior_deg"] = median(err_prior);
  s["median_total_ms"] = median(total_ms);
  s["median_nees_sigma_v"] = median(nees);  // chi^2_6 median: 5.35
  s["median_nees_roll"] = median(nees_roll);  // chi^2_1 median: 0.45
  s["nees_frames"] = nees.size();
  std::cout << s.dump(2) << std::endl;
}

void run(const CliArgs& a) {
  const VisionOptions opts = a.params.empty() ? VisionOptions{} : VisionOptions::load(a.params);
  std::cerr << opts.describe();
  if (a.prior.empty()) throw std::runtime_error("vision: --prior is required (YAML from `flexstereo calib`)");
  if (!a.dataset.empty()) {
    run_dataset(a, opts);
    return;
  }
  if (a.left.empty() || a.right.empty() || a.sensor.empty()) {
    throw std::runtime_error("vision: give --dataset DIR, or --left, --right and --sensor");
  }
  const StereoRig rig = StereoRig::load(a.sensor);  // distortion included: the stage undistorts points
  const BaselinePrior prior = BaselinePrior::load_for_rig(a.prior, rig);
  VisionRelativePose stage(opts, rig, prior);
  const auto read = [](const std::string& path, const char* option) {
    try {
      return imageio::read_image(path, imageio::ReadMode::kGrayscale);
    } catch (const imageio::ImageError& e) {
      throw std::runtime_error(std::string("vision: cannot read ") + option + " " + e.what());
    }
  };
  const cv::Mat l = read(a.left, "--left"), r = read(a.right, "--right");
  std::cout << to_json(stage.process(l, r)).dump(2) << std::endl;
}

}  // namespace

void add_vision_command(CLI::App& app) {
  auto args = std::make_shared<CliArgs>();
  CLI::App* cmd = app.add_subcommand(
      "vision", "Vision relative pose (5-point RANSAC + covariance) fused with the baseline prior, on one "
                "image pair (JSON to stdout) or a whole dataset (summary JSON, per-frame CSV).");
  cmd->add_option("--params", args->params, "vision YAML (bringup/params/vision.yaml); defaults if omitted");
  cmd->add_option("--prior", args->prior, "baseline prior YAML (written by `flexstereo calib`)")->required();
  cmd->add_option("--dataset", args->dataset, "dataset directory (sensor.yaml, mav0/...)");
  cmd->add_option("--max-frames", args->max_frames, "dataset mode: process at most N frames (0 = all)");
  cmd->add_option("--out", args->out, "dataset mode: per-frame CSV output");
  cmd->add_option("--left", args->left, "pair mode: left (camera 1) image");
  cmd->add_option("--right", args->right, "pair mode: right (camera 2) image");
  cmd->add_option("--sensor", args->sensor, "pair mode: sensor.yaml with the StereoRig");
  cmd->callback([args] { run(*args); });
}

}  // namespace flexstereo::vision
