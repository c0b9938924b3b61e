#pragma once
// Runs a whole flight into a dataset (docs/dataset.md): what `flexstereo sim` does.
#include <functional>
#include <string>

#include "flexstereo/sim/options.hpp"
#include "flexstereo/sim/simulator.hpp"

namespace flexstereo::sim {

struct RunSummary {
  BaselineStats table_gt;   // over T_i1_i2 at the IMU rate
  int num_imu_samples = 0;  // per IMU
  int num_frames = 0;
  double mean_scene_depth_m = 0;  // over all non-sky left-camera pixels of all frames
  double sky_fraction = 0;
  double render_seconds = 0;  // wall time of rendering + image writing
  double total_seconds = 0;
};

/// Simulates options.duration_s and writes DIR. `threads` frames render concurrently (images are
/// byte-identical for any thread count). progress(done, total) is called from the rendering threads.
RunSummary run_to_dataset(const SimOptions& options, const std::string& dir, int threads = 2,
                          const std::function<void(int, int)>& progress = {});

}  // namespace flexstereo::sim
