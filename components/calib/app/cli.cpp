#include "flexstereo/calib/cli.hpp"

#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "flexstereo/calib/kalibr.hpp"
#include "flexstereo/calib/wing_model.hpp"
#include "flexstereo/dataset/dataset.hpp"

namespace flexstereo::calib {
namespace {

using dataset::StampedPose;

// T_i1_i2 = T_w_i1^-1 T_w_i2 at equal stamps.
std::vector<StampedPose> compose_relative(const std::vector<StampedPose>& w1, const std::vector<StampedPose>& w2,
                                          const std::string& where) {
  if (w1.size() != w2.size()) {
    throw std::runtime_error(where + ": T_w_i1 and T_w_i2 have different lengths (use --use-relative-gt)");
  }
  std::vector<StampedPose> out;
  for (size_t i = 0; i < w1.size(); ++i) {
    if (w1[i].t_ns != w2[i].t_ns) {
      throw std::runtime_error(where + ": T_w_i1/T_w_i2 stamps differ at row " + std::to_string(i + 1) +
                               " (use --use-relative-gt)");
    }
    out.push_back({w1[i].t_ns, w1[i].T.inverse() * w2[i].T});
  }
  return out;
}

// A full dataset (DIR/sensor.yaml) is opened with the dataset reader; a bare calibration recording
// (only DIR/mav0/groundtruth/*.csv) is read with the same pose-CSV reader.
std::vector<StampedPose> read_relative_poses(const std::string& dir, bool use_relative_gt) {
  const std::string gt_dir = dir + "/mav0/groundtruth";
  if (std::filesystem::exists(dir + "/sensor.yaml")) {
    const dataset::Dataset ds = dataset::Dataset::open(dir);
    const auto& rel = ds.gt_T_i1_i2();
    if (use_relative_gt) {
      if (rel.empty()) throw std::runtime_error(dir + ": dataset has no relative ground truth T_i1_i2");
      return rel;
    }
    return compose_relative(ds.gt_T_w_i1(), ds.gt_T_w_i2(), dir);
  }
  if (!std::filesystem::is_directory(gt_dir)) throw std::runtime_error(dir + ": no mav0/groundtruth folder");
  if (use_relative_gt) return dataset::read_pose_csv(gt_dir + "/T_i1_i2.csv");
  return compose_relative(dataset::read_pose_csv(gt_dir + "/T_w_i1.csv"), dataset::read_pose_csv(gt_dir + "/T_w_i2.csv"),
                          gt_dir);
}

struct CalibArgs {
  std::string dataset, out, config, frames = "T_i1_i2";
  double inflation = -1.0;
  bool use_relative_gt = false;
};

void run_calib(const CalibArgs& a) {
  CalibOptions opt = a.config.empty() ? CalibOptions{} : CalibOptions::load(a.config);
  if (a.inflation > 0.0) opt.variance_inflation = a.inflation;
  std::cerr << opt.to_string() << "\n";
  const auto poses = read_relative_poses(a.dataset, a.use_relative_gt);
  if (poses.empty()) throw std::runtime_error(a.dataset + ": no ground-truth poses");
  std::vector<Pose> samples;
  const int64_t t_start = poses.front().t_ns + static_cast<int64_t>(opt.skip_initial_s * 1e9);
  for (const auto& sp : poses) if (sp.t_ns >= t_start) samples.push_back(sp.T);
  std::cerr << "calib: " << samples.size() << " of " << poses.size() << " poses used\n";
  const bool cameras = a.frames == "T_c1_c2";
  if (cameras) {
    // The model of the cameras' relative pose, for a rig whose cameras will share one IMU (or have
    // none): each T_i1_i2 sample seen through the recording rig's fixed extrinsics.
    if (!std::filesystem::exists(a.dataset + "/sensor.yaml")) {
      throw std::runtime_error(a.dataset + ": --frames T_c1_c2 needs the dataset's sensor.yaml (camera extrinsics)");
    }
    const StereoRig rig = StereoRig::load(a.dataset + "/sensor.yaml");
    for (Pose& T : samples) T = rig.T_c1_c2(T);
    // Only the two-IMU filter reads second-order terms; a T_c1_c2 model is for rigs without it.
    if (!opt.quadratic_axes.empty()) std::cerr << "calib: a model of T_c1_c2 has no second-order terms\n";
    opt.quadratic_axes.clear();
  }
  BaselinePrior prior = identify_prior(samples, opt);
  if (cameras) prior.frames = PriorFrames::kC1C2;
  prior.save(a.out);
  std::cout << format_prior_table(prior) << "written " << a.out << "\n";
}

struct ImportKalibrArgs {
  std::string camchain, imu, out;
  double prior_sigma_deg = 0.0, prior_sigma_mm = 0.0;
};

void add_import_kalibr_command(CLI::App& calib) {
  auto args = std::make_shared<ImportKalibrArgs>();
  CLI::App* cmd = calib.add_subcommand(
      "import-kalibr", "Convert a Kalibr camchain(-imucam).yaml (and imu.yaml) into sensor.yaml and a filter "
                       "IMU parameter overlay (filter_imu.yaml)");
  cmd->add_option("camchain", args->camchain, "Kalibr camchain-imucam.yaml or camchain.yaml")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--imu", args->imu, "Kalibr imu.yaml (noise densities, random walks, update_rate)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out, "output folder (sensor.yaml, filter_imu.yaml, prior.yaml)")->required();
  auto* deg = cmd->add_option("--prior-sigma-deg", args->prior_sigma_deg,
                              "also write prior.yaml, a model of T_c1_c2 centred on the calibration, with this "
                              "rotation sigma per axis [deg] (how far the cameras may move from it)")
                  ->check(CLI::Range(1e-6, 90.0));
  auto* mm = cmd->add_option("--prior-sigma-mm", args->prior_sigma_mm, "position sigma per axis of that model [mm]")
                 ->check(CLI::Range(1e-6, 10000.0));
  deg->needs(mm);
  mm->needs(deg);
  cmd->callback([args] {
    const KalibrCamchain chain = read_kalibr_camchain(args->camchain);
    for (const auto& n : chain.notes) std::cerr << "import-kalibr: " << n << "\n";
    const RigidPriorSigma sigma{args->prior_sigma_deg * M_PI / 180.0, args->prior_sigma_mm * 1e-3};
    for (const auto& p : import_kalibr(args->camchain, args->imu, args->out, sigma)) std::cout << "written " << p << "\n";
  });
}

}  // namespace

void add_calib_command(CLI::App& app) {
  auto args = std::make_shared<CalibArgs>();
  CLI::App* cmd = app.add_subcommand(
      "calib", "Identify the wing model (baseline prior T_mu, per-axis sigma of [dtheta, dp]) from a dataset's "
               "ground truth and write it as YAML");
  // Not ->required(): `calib import-kalibr` runs without them (checked in the callback instead).
  cmd->add_option("--dataset", args->dataset, "dataset directory (mav0/groundtruth/*.csv)");
  cmd->add_option("--out", args->out, "output prior YAML");
  cmd->add_option("--inflation", args->inflation, "variance inflation factor (default from config, 1.1)")
      ->check(CLI::Range(1.0, 100.0));
  cmd->add_flag("--use-relative-gt", args->use_relative_gt,
                "read groundtruth/T_i1_i2.csv instead of composing T_w_i1^-1 T_w_i2");
  cmd->add_option("--config", args->config, "calib options YAML (bringup/params/calib.yaml)");
  cmd->add_option("--frames", args->frames,
                  "the relative pose to model: T_i1_i2 (two IMU rigs, default) or T_c1_c2 (the cameras', for a rig "
                  "whose cameras share one IMU or have none)")
      ->check(CLI::IsMember({"T_i1_i2", "T_c1_c2"}));
  add_import_kalibr_command(*cmd);
  cmd->callback([args, cmd]() {
    if (!cmd->get_subcommands().empty()) return;  // import-kalibr ran
    if (args->dataset.empty()) throw CLI::RequiredError("--dataset");
    if (args->out.empty()) throw CLI::RequiredError("--out");
    run_calib(*args);
  });
}

}  // namespace flexstereo::calib
