#pragma once
#include <CLI/CLI.hpp>

namespace flexstereo::sim {

/// Registers `flexstereo sim --out DIR [--config FILE] [--duration S] [--seed N] [--imu-noise-scale X]
/// [--no-images] [--threads N]`: simulates a flight, writes the dataset, prints Table gt.
void add_sim_command(CLI::App& app);

}  // namespace flexstereo::sim
