#include "flexstereo/calib/cli.hpp"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "flexstereo/calib/wing_model.hpp"

namespace flexstereo::calib {
namespace {

struct StampedPose {
  int64_t t_ns;
  Pose T;
};

// Pose CSV "timestamp_ns, px, py, pz, qw, qx, qy, qz". Kept local until flexstereo_dataset is a
// component library (then: dataset::read_pose_csv / Dataset::open(dir).gt_T_i1_i2()).
std::vector<StampedPose> read_pose_csv(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot open");
  std::vector<StampedPose> out;
  std::string line;
  int line_no = 0;
  while (std::getline(f, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    for (char& ch : line) if (ch == ',') ch = ' ';
    std::istringstream is(line);
    long long t = 0;
    double v[7];
    if (!(is >> t >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5] >> v[6])) {
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": expected 8 numbers");
    }
    const Quat q(v[3], v[4], v[5], v[6]);
    if (!(std::abs(q.norm() - 1.0) < 1e-3)) {
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": quaternion is not unit length");
    }
    if (!out.empty() && t <= out.back().t_ns) {
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": timestamps not increasing");
    }
    out.push_back({t, Pose(q, Vec3(v[0], v[1], v[2]))});
  }
  if (out.empty()) throw std::runtime_error(path + ": no poses");
  return out;
}

std::vector<StampedPose> relative_from_world(const std::string& gt_dir) {
  const auto w1 = read_pose_csv(gt_dir + "/T_w_i1.csv");
  const auto w2 = read_pose_csv(gt_dir + "/T_w_i2.csv");
  if (w1.size() != w2.size()) {
    throw std::runtime_error(gt_dir + ": T_w_i1.csv and T_w_i2.csv have different lengths (use --use-relative-gt)");
  }
  std::vector<StampedPose> out;
  for (size_t i = 0; i < w1.size(); ++i) {
    if (w1[i].t_ns != w2[i].t_ns) {
      throw std::runtime_error(gt_dir + ": T_w_i1/T_w_i2 stamps differ at row " + std::to_string(i + 1) +
                               " (use --use-relative-gt)");
    }
    out.push_back({w1[i].t_ns, w1[i].T.inverse() * w2[i].T});
  }
  return out;
}

struct CalibArgs {
  std::string dataset, out, config;
  double inflation = -1.0;
  bool use_relative_gt = false;
};

void run_calib(const CalibArgs& a) {
  CalibOptions opt = a.config.empty() ? CalibOptions{} : CalibOptions::load(a.config);
  if (a.inflation > 0.0) opt.variance_inflation = a.inflation;
  std::cerr << opt.to_string() << "\n";
  const std::string gt_dir = a.dataset + "/mav0/groundtruth";
  if (!std::filesystem::is_directory(gt_dir)) throw std::runtime_error(a.dataset + ": no mav0/groundtruth folder");
  const auto poses = a.use_relative_gt ? read_pose_csv(gt_dir + "/T_i1_i2.csv") : relative_from_world(gt_dir);
  std::vector<Pose> samples;
  const int64_t t_start = poses.front().t_ns + static_cast<int64_t>(opt.skip_initial_s * 1e9);
  for (const auto& sp : poses) if (sp.t_ns >= t_start) samples.push_back(sp.T);
  std::cerr << "calib: " << samples.size() << " of " << poses.size() << " poses used\n";
  const BaselinePrior prior = identify_prior(samples, opt);
  prior.save(a.out);
  std::cout << format_prior_table(prior) << "written " << a.out << "\n";
}

}  // namespace

void add_calib_command(CLI::App& app) {
  auto args = std::make_shared<CalibArgs>();
  CLI::App* cmd = app.add_subcommand(
      "calib", "Identify the wing model (baseline prior T_mu, per-axis sigma of [dtheta, dp]) from a dataset's "
               "ground truth and write it as YAML");
  cmd->add_option("--dataset", args->dataset, "dataset directory (mav0/groundtruth/*.csv)")->required();
  cmd->add_option("--out", args->out, "output prior YAML")->required();
  cmd->add_option("--inflation", args->inflation, "variance inflation factor (default from config, 1.1)")
      ->check(CLI::Range(1.0, 100.0));
  cmd->add_flag("--use-relative-gt", args->use_relative_gt,
                "read groundtruth/T_i1_i2.csv instead of composing T_w_i1^-1 T_w_i2");
  cmd->add_option("--config", args->config, "calib options YAML (bringup/params/calib.yaml)");
  cmd->callback([args]() { run_calib(*args); });
}

}  // namespace flexstereo::calib
