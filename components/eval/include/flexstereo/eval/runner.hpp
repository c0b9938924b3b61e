#pragma once
// What `flexstereo eval` runs offline. prepare_flight(): the dataset (or a fresh simulated flight, with
// scenario overlays) and the wing prior from a prior file or a SEPARATE calibration flight (never the
// evaluated flight's ground truth). The components then run on it in one process, in lockstep
// (eval_cli.cpp). run_offline_evaluation() is the study engine over the same libraries without DDS:
// vision once per frame (shared by visual_prior and full), the EKF per configuration,
// evaluate_estimates(); optionally the IMU-noise sweep (IMU re-simulated with the noise variances ×m,
// the filter told the true densities), which re-runs only the filters.
#include <string>
#include <vector>

#include "flexstereo/eval/evaluate.hpp"

namespace flexstereo::eval {

struct RunnerOptions {
  std::string dataset_dir;        // "" = simulate a flight into OUT/dataset
  std::string out_dir;            // required
  std::vector<std::string> configs = all_configs();
  // Parameter files; "" = <source>/bringup/params/<stage>.yaml if it exists, else built-in defaults.
  std::string sim_params, vision_params, filter_params, calib_params;
  std::vector<std::string> filter_overlays;  // on top of filter_params, in order (as the component's ekf_overlays)
  double sim_duration_s = 0.0;    // > 0 overrides the simulated duration
  long long sim_seed = -1;        // >= 0 overrides the simulated flight's seed
  std::vector<std::string> scenarios;  // overlays (a file, or NAME = <source>/bringup/scenarios/NAME.yaml)
  std::string prior_file;         // the wing prior; "" = identify it from a calibration flight:
  long long calib_seed = 7;       //   seed of that flight (simulated IMU + truth only, no scenario)
  double calib_duration_s = 120.0;
  bool noise_sweep = false;
  std::vector<double> noise_multipliers = {1, 2, 4, 8, 16, 32};  // on the noise VARIANCES (paper's axis)
  std::vector<std::string> sweep_configs = {"imu_prior", "full"};
  int threads = 2;                // simulator rendering workers (vision runs in time order)
};

struct PreparedFlight {
  std::string dataset_dir;
  std::string prior_file;  // as given, or OUT/prior.yaml identified from the calibration flight
  BaselinePrior prior;
};

/// The dataset and the prior of an offline evaluation (simulating what is missing). Throws naming it.
PreparedFlight prepare_flight(const RunnerOptions& options);

/// The study engine: runs everything over the libraries and writes OUT (see evaluate.hpp). Throws
/// std::runtime_error naming what failed.
EvalResult run_offline_evaluation(const RunnerOptions& options, const EvalOptions& eval_options);

/// EvalOptions from a file ("" = default_params_file("eval")); unknown keys fail.
EvalOptions load_eval_options(const std::string& path);

/// The shipped parameter file of a stage, bringup/params/STAGE.yaml under find_data()'s roots; throws
/// naming the roots searched when it is missing (never a silent fall-back to built-in defaults).
std::string default_params_file(const std::string& stage);
/// A scenario overlay: an existing file, or NAME of bringup/scenarios/NAME.yaml (find_data); throws naming it.
std::string scenario_file(const std::string& name_or_path);

}  // namespace flexstereo::eval
