// `flexstereo eval`: the paper's evaluation end to end, progress on stderr, report path at the end. Lives
// beside the components because it runs them (the offline run: bringup/eval_pipeline.yaml in this
// process, the player in lockstep, on an intra-process-only participant) and decodes what they recorded.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "flexstereo/common/data_dir.hpp"
#include "flexstereo/core/launch.hpp"
#include "flexstereo/eval/runner.hpp"
#include "flexstereo/eval/components.hpp"
#include "flexstereo/eval/summary.hpp"
#include "flown_recording.hpp"
#include <spdlog/spdlog.h>

namespace flexstereo::eval {
namespace {

namespace fs = std::filesystem;

struct EvalArgs {
  RunnerOptions runner;
  bool simulate = false;
  std::string eval_params, depth_params, configs, mcap, engine = "components";
  std::vector<std::string> summarize, compare, sweep;
  int frames_step = 0, max_depth_frames = -1;
  bool no_plots = false;
};

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

/// What the DDS components published, recorded to MCAP (bringup/eval_pipeline.yaml), on the replayed flight.
EvalResult evaluate_recorded(const EvalArgs& a, const EvalOptions& eo) {
  if (a.runner.dataset_dir.empty()) throw std::runtime_error("eval: --mcap needs --dataset (the replayed flight)");
  const dataset::Dataset ds = dataset::Dataset::open(a.runner.dataset_dir);
  FlownRecording flown = read_flown_recording(a.mcap, eo);
  std::map<std::string, std::vector<StampedPose>> estimates;
  for (const std::string& c : a.runner.configs) {
    auto it = flown.estimates.find(c);
    if (it == flown.estimates.end()) {
      if (a.configs.empty()) continue;  // all by default: evaluate the ones the recording has
      throw std::runtime_error("eval: " + a.mcap + " has no estimates of '" + c + "'");
    }
    estimates[c] = std::move(it->second);
    spdlog::info("eval: {} recorded estimates for {}", estimates[c].size(), c);
  }
  if (estimates.empty()) throw std::runtime_error("eval: " + a.mcap + " has none of the requested configurations");
  EvalOptions o = eo;
  if (!a.runner.prior_file.empty()) o.wing_model = BaselinePrior::load(a.runner.prior_file).describe();
  if (flown.dropped_out_of_order)
    spdlog::warn("eval: {} recorded estimates were not after their predecessor (left out)", flown.dropped_out_of_order);
  spdlog::info("eval: {} recorded depth maps of {} pairs", flown.record.depth_stamps.size(), ds.frames().size());
  o.depth_configs.erase(std::remove_if(o.depth_configs.begin(), o.depth_configs.end(),
                                       [&](const std::string& c) { return !estimates.count(c); }),
                        o.depth_configs.end());
  return evaluate_estimates(ds, estimates, o, a.runner.out_dir, &flown.record);
}

/// The offline run: the shipped pipeline's components on the flight, every one in this process, the
/// player publishing each sample once the components are done with the last (core/lockstep.hpp), all
/// on the flight's /clock; what they publish is recorded to OUT/flight.mcap and scored as --mcap is.
EvalResult run_components_offline(EvalArgs a, const EvalOptions& eo) {
  if (a.runner.noise_sweep)
    throw std::runtime_error("eval: --noise-sweep re-runs the filters alone: use --engine libraries, or "
                             "scripts/run-noise-sweep.sh for the sweep through the components");
  if (a.runner.filter_overlays.size() > 1)
    throw std::runtime_error("eval: --engine components takes one --filter-overlay (the launch file's filter_overlay)");
  const PreparedFlight flight = prepare_flight(a.runner);
  const std::string mcap = a.runner.out_dir + "/flight.mcap";
  std::map<std::string, std::string> args = {{"dataset", fs::absolute(flight.dataset_dir).string()},
                                             {"prior", fs::absolute(flight.prior_file).string()},
                                             {"out", fs::absolute(mcap).string()},
                                             {"lockstep", "true"},
                                             {"participant_profile", "flexstereo_participant_isolated"}};
  const auto file_arg = [&](const char* name, const std::string& path) {
    if (path.empty()) return;
    if (!fs::exists(path)) throw std::runtime_error("eval: parameter file not found: " + path);
    args[name] = fs::absolute(path).string();
  };
  file_arg("vision_file", a.runner.vision_params);
  file_arg("ekf_file", a.runner.filter_params);
  file_arg("depth_file", a.depth_params);
  if (!a.runner.filter_overlays.empty()) file_arg("filter_overlay", a.runner.filter_overlays.front());
  const core::LaunchSpec spec = core::LaunchSpec::load(find_data("bringup/eval_pipeline.yaml"), args);
  spdlog::info("eval: the components on {} in one process, in lockstep -> {}", flight.dataset_dir, mcap);
  fs::remove(mcap);
  const int rc = core::launch(spec, /*single_process=*/true, /*self_exe=*/"");
  if (rc != 0) throw std::runtime_error("eval: the offline run of the components failed (exit " + std::to_string(rc) + ")");
  a.mcap = mcap;
  a.runner.dataset_dir = flight.dataset_dir;
  a.runner.prior_file = flight.prior_file;
  EvalResult r = evaluate_recorded(a, eo);
  // In lockstep every pair reaches vision; fewer means the run was stopped (a signal) before the end.
  if (r.flown.vision_measurements < r.flown.pairs)
    throw std::runtime_error("eval: the offline run stopped early: " + std::to_string(r.flown.vision_measurements) +
                             " of " + std::to_string(r.flown.pairs) + " pairs reached vision (report left as partial)");
  return r;
}

/// "LABEL=DIR" -> (LABEL, DIR); throws naming the option and the expected form.
std::pair<std::string, std::string> labelled_dir(const std::string& item, const std::string& option,
                                                 const std::string& form) {
  const size_t eq = item.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == item.size())
    throw std::runtime_error("eval " + option + ": '" + item + "' is not " + form);
  return {item.substr(0, eq), item.substr(eq + 1)};
}

void run(EvalArgs a) {
  if (!a.compare.empty()) {
    std::vector<std::pair<std::string, std::string>> runs;
    for (const std::string& item : a.compare) runs.push_back(labelled_dir(item, "--compare", "NAME=DIR"));
    const Summary s = compare_evaluations(runs, a.runner.out_dir);
    std::printf("%s\nscenarios: %s\n", s.markdown.c_str(), s.markdown_path.c_str());
    return;
  }
  if (!a.sweep.empty()) {
    std::vector<std::pair<double, std::string>> runs;
    const std::string form = "MULTIPLE=DIR (e.g. 8=out/x8/eval)";
    for (const std::string& item : a.sweep) {
      const auto [label, dir] = labelled_dir(item, "--sweep", form);
      double m = NAN;
      try {
        m = std::stod(label);
      } catch (const std::exception&) {
      }
      if (!std::isfinite(m)) throw std::runtime_error("eval --sweep: '" + item + "' is not " + form);
      runs.emplace_back(m, dir);
    }
    const Summary s = sweep_evaluations(runs, a.runner.out_dir);
    EvalOptions eo = load_eval_options(a.eval_params);
    if (a.no_plots) eo.make_plots = false;
    run_plots(a.runner.out_dir, eo);
    std::printf("%s\nnoise sweep: %s\n", s.markdown.c_str(), s.markdown_path.c_str());
    return;
  }
  if (!a.summarize.empty()) {
    const Summary s = summarize_evaluations(a.summarize, a.runner.out_dir);
    std::printf("%s\nsummary: %s\n", s.markdown.c_str(), s.markdown_path.c_str());
    return;
  }
  if (a.simulate && !a.runner.dataset_dir.empty()) throw std::runtime_error("eval: give --dataset DIR or --simulate, not both");
  if (!a.configs.empty()) a.runner.configs = split_list(a.configs);
  for (const std::string& c : a.runner.configs) {
    if (std::find(all_configs().begin(), all_configs().end(), c) == all_configs().end()) {
      throw std::runtime_error("eval: unknown configuration '" + c + "' in --configs (fixed|visual_prior|imu_prior|full|imu_only)");
    }
  }
  EvalOptions eo = load_eval_options(a.eval_params);
  if (a.frames_step > 0) eo.frames_step = a.frames_step;
  if (a.max_depth_frames >= 0) eo.max_depth_frames = a.max_depth_frames;
  if (a.no_plots) eo.make_plots = false;
  if (!a.depth_params.empty()) {  // the depth stage of every recomputed map (and of the offline run's component)
    const ConfigNode d = ConfigNode::load_file(a.depth_params);
    eo.depth = depth::DepthOptions::from_config(d);
    d.check_all_used();
  }
  spdlog::info("eval: options\n{}", eo.summary());
  if (a.engine != "components" && a.engine != "libraries")
    throw std::runtime_error("eval: --engine must be components or libraries, not '" + a.engine + "'");
  const EvalResult r = !a.mcap.empty()               ? evaluate_recorded(a, eo)
                       : a.engine == "components" ? run_components_offline(a, eo)
                                                  : run_offline_evaluation(a.runner, eo);
  std::printf("scene depth mean %.1f m\n", r.scene_depth_mean_m);
  for (const auto& [c, m] : r.configs) {
    std::printf("%-12s nrmse median %.3f  rmse roll %.3f deg  z %.1f mm", c.c_str(), m.nrmse_median, m.rmse_rot_deg.x(),
                m.rmse_pos_mm.z());
    if (m.depth.present) {
      std::printf("  dz mean %.2f m  incomplete mean %.1f %%", m.depth.dz_mean_m, 100 * m.depth.incomplete_mean);
    }
    std::printf("\n");
  }
  std::printf("report: %s\nmetrics: %s\n", r.report_path.c_str(), r.metrics_path.c_str());
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "The paper's evaluation: fixed / visual_prior / imu_prior / full on a dataset (default: a freshly "
              "simulated flight); writes metrics.json, report.md, plots, estimates and depth maps");
  cmd->add_option("--dataset", a->runner.dataset_dir, "evaluate this dataset instead of simulating one");
  cmd->add_option("--mcap", a->mcap,
                  "evaluate what the DDS components published, recorded to this MCAP (bringup/eval_pipeline.yaml), "
                  "on --dataset: estimates, covariances, health and the published depth maps")
      ->check(CLI::ExistingFile);
  cmd->add_option("--summarize", a->summarize,
                  "summarize earlier evaluations (DIR/metrics.json each): mean and spread per configuration, the "
                  "floors; writes OUT/summary.md and summary.json")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--compare", a->compare,
                  "one table of labelled evaluations, NAME=DIR each (DIR/metrics.json): full's headline metrics per "
                  "scenario beside the fixed baseline's; writes OUT/scenarios.md and scenarios.json");
  cmd->add_option("--sweep", a->sweep,
                  "the IMU-noise sweep from evaluations of recorded flights, MULTIPLE=DIR each (noise variance "
                  "multiple; several flights per multiple are averaged); writes OUT/noise_sweep.md, .json and the plot "
                  "(scripts/run-noise-sweep.sh)");
  cmd->add_flag("--simulate", a->simulate, "simulate a fresh flight into OUT/dataset (the default)");
  cmd->add_option("--engine", a->engine,
                  "without --mcap: `components` runs bringup/eval_pipeline.yaml's components in this process in "
                  "lockstep (deterministic, every pair; OUT/flight.mcap), `libraries` the same stage libraries "
                  "without DDS (a study engine: no latency, faster; needed for --noise-sweep)")
      ->capture_default_str();
  cmd->add_option("--out", a->runner.out_dir, "output folder")->required();
  cmd->add_option("--frames-step", a->frames_step,
                  "offline depth maps on every Nth frame (default from eval.yaml: 10; with --mcap every recorded map is "
                  "scored and the other configurations' maps are recomputed on every Nth of them)");
  cmd->add_option("--max-depth-frames", a->max_depth_frames, "cap on depth-evaluated frames (0 = all)");
  cmd->add_option("--configs", a->configs, "comma list of fixed,visual_prior,imu_prior,full,imu_only (default all)");
  cmd->add_flag("--noise-sweep", a->runner.noise_sweep,
                "also the IMU-noise sweep: variances x1..x32 (IMU re-simulated, the filter told the densities)");
  cmd->add_option("--scenario", a->runner.scenarios,
                  "scenario overlay of the simulated flight: NAME (bringup/scenarios/NAME.yaml) or FILE; repeatable");
  cmd->add_option("--seed", a->runner.sim_seed, "seed of the simulated flight (overrides sim.yaml)");
  cmd->add_option("--prior", a->runner.prior_file, "wing prior YAML (default: identified from a calibration flight); with --mcap, the flight's prior, named in the report");
  cmd->add_option("--calib-seed", a->runner.calib_seed, "seed of the calibration flight the prior comes from")
      ->capture_default_str();
  cmd->add_option("--duration", a->runner.sim_duration_s, "simulated duration [s] (default: sim.yaml)");
  cmd->add_option("--sim-params", a->runner.sim_params, "sim.yaml");
  cmd->add_option("--vision-params", a->runner.vision_params, "vision.yaml");
  cmd->add_option("--filter-params", a->runner.filter_params, "filter.yaml");
  cmd->add_option("--filter-overlay", a->runner.filter_overlays,
                  "filter parameters on top of --filter-params (repeatable; as the component's ekf_overlays)");
  cmd->add_option("--calib-params", a->runner.calib_params, "calib.yaml");
  cmd->add_option("--eval-params", a->eval_params, "eval.yaml (names the depth.yaml it uses)");
  cmd->add_option("--depth-params", a->depth_params,
                  "depth parameters instead of eval.yaml's (e.g. bringup/params/depth_quality.yaml): the depth "
                  "component of the offline run and every recomputed map")
      ->check(CLI::ExistingFile);
  cmd->add_option("--threads", a->runner.threads, "simulator rendering threads (vision runs in time order, one pair after the other)")->capture_default_str();
  cmd->add_flag("--no-plots", a->no_plots, "skip tools/plot_eval.py");
  cmd->callback([a] { run(*a); });
}

}  // namespace flexstereo::eval
