#include "flexstereo/sim/cli.hpp"

#include <cstdio>
#include <memory>
#include <stdexcept>

#include "flexstereo/sim/run.hpp"
#include <spdlog/spdlog.h>

namespace flexstereo::sim {

namespace {
struct SimArgs {
  std::string out, config;
  std::vector<std::string> scenarios;
  double duration = -1, noise_scale = -1;
  long long seed = -1;
  bool no_images = false, verbose = false;
  int threads = 2;
};
}  // namespace

void add_sim_command(CLI::App& app) {
  auto args = std::make_shared<SimArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sim", "Simulate a flexible-wing flight and write a stereo/IMU dataset (EuRoC layout, docs/dataset.md)");
  cmd->add_option("--out", args->out, "output dataset directory (must not hold a dataset yet)")->required();
  cmd->add_option("--config", args->config, "simulator YAML (default: built-in = bringup/params/sim.yaml)");
  cmd->add_option("--scenario", args->scenarios,
                  "scenario overlay YAML applied on top of --config, e.g. bringup/scenarios/gusts_x2.yaml "
                  "(repeatable, applied in order; docs/simulator.md)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--duration", args->duration, "flight duration [s] (overrides duration_s)");
  cmd->add_option("--seed", args->seed, "random seed (overrides seed)");
  cmd->add_option("--imu-noise-scale", args->noise_scale,
                  "IMU noise multiplier, e.g. 1..32 (overrides imu.noise_scale)");
  cmd->add_flag("--no-images", args->no_images, "IMU and ground truth only");
  cmd->add_flag("--verbose", args->verbose, "print the whole configuration (the dataset's sim_config.yaml has it too)");
  cmd->add_option("--threads", args->threads, "rendering threads")->check(CLI::Range(1, 64));
  cmd->callback([args] {
    SimOptions o = args->config.empty() ? SimOptions() : SimOptions::load(args->config);
    for (const std::string& s : args->scenarios) o = o.overlay(s);
    if (args->duration >= 0) {
      if (!(args->duration >= 0.05 && args->duration <= 36000))
        throw std::runtime_error("--duration out of [0.05, 36000] s");
      o.duration_s = args->duration;
    }
    if (args->seed >= 0) o.seed = static_cast<uint64_t>(args->seed);
    if (args->noise_scale >= 0) {
      if (args->noise_scale > 1000) throw std::runtime_error("--imu-noise-scale out of [0, 1000]");
      o.imu.noise_scale = args->noise_scale;
    }
    if (args->no_images) o.camera.enabled = false;
    if (args->verbose) spdlog::info("flexstereo sim: configuration\n{}", o.to_yaml());
    spdlog::info("flexstereo sim: seed {}, {:.1f} s, IMU {:.0f} Hz{} -> {} (configuration in sim_config.yaml)", o.seed, o.duration_s,
                 o.imu.rate_hz, o.camera.enabled ? "" : ", no images", args->out);
    int last = -1;
    const RunSummary s = run_to_dataset(o, args->out, args->threads, [&last](int done, int total) {
      const int pct = 100 * done / std::max(total, 1);
      if (pct / 5 != last / 5 || done == total) {
        last = pct;
        spdlog::info("flexstereo sim: rendering {}/{} frames ({}%)", done, total, pct);
      }
    });
    std::printf("%s", format_table_gt(s.table_gt).c_str());
    std::printf("IMU samples per rig: %d at %.0f Hz; frames: %d at %.0f Hz\n", s.num_imu_samples, o.imu.rate_hz,
                s.num_frames, o.camera.rate_hz);
    if (s.num_frames > 0) {
      std::printf("mean scene depth (left camera, non-sky): %.1f m; sky fraction %.1f %%\n", s.mean_scene_depth_m,
                  100.0 * s.sky_fraction);
      std::printf("render + write: %.1f s (%.1f ms per stereo pair, %d threads)\n", s.render_seconds,
                  1e3 * s.render_seconds / s.num_frames, args->threads);
    }
    std::printf("total %.1f s; dataset written to %s\n", s.total_seconds, args->out.c_str());
  });
}

}  // namespace flexstereo::sim
