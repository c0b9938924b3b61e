#pragma once
// The offline evaluation runner behind `flexstereo eval`: dataset (or a fresh simulated flight) ->
// wing prior identified from the ground truth (paper: "Establishing a Wing Model", +10 % variance) ->
// vision once per frame (shared by visual_prior and full) -> the EKF per configuration ->
// evaluate_estimates(). Optionally the IMU-noise sweep (IMU re-simulated with noise_scale ×m).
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
  double sim_duration_s = 0.0;    // > 0 overrides the simulated duration
  bool noise_sweep = false;
  std::vector<double> noise_multipliers = {1, 2, 4, 8, 16, 32};  // on the noise densities (sim noise_scale)
  std::vector<std::string> sweep_configs = {"imu_prior", "full"};
  int threads = 2;                // simulator rendering and vision workers
};

/// Runs everything and writes OUT (see evaluate.hpp). Throws std::runtime_error naming what failed.
EvalResult run_offline_evaluation(const RunnerOptions& options, const EvalOptions& eval_options);

/// EvalOptions from a file ("" = default_params_file("eval") or built-in defaults); unknown keys fail.
EvalOptions load_eval_options(const std::string& path);

/// The default parameter file of a stage in the source tree ("" if it does not exist).
std::string default_params_file(const std::string& stage);

}  // namespace flexstereo::eval
