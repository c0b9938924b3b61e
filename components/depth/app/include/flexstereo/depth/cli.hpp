#pragma once
#include <CLI/CLI.hpp>

namespace flexstereo::depth {

/// `flexstereo depth-middlebury [--data DIR] [--params depth.yaml] [--disparity-range N]
/// [--window N] [--json FILE]`: bad-pixel rate and density on Middlebury teddy/cones, ours vs bare OpenCV.
void add_depth_middlebury_command(CLI::App& app);

/// `flexstereo realdata --out DIR [--data DIR] [--params depth.yaml] [--best-params depth_real.yaml]
/// [--figure-pair N]`: rectification residual, depth maps and depth vs Velodyne on real stereo (realdata.hpp).
void add_realdata_command(CLI::App& app);

}  // namespace flexstereo::depth
