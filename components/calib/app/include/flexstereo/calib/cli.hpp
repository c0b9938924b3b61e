#pragma once
// `flexstereo calib --dataset DIR --out prior.yaml [--inflation 1.1] [--use-relative-gt]`
// `flexstereo calib import-kalibr camchain-imucam.yaml [--imu imu.yaml] --out DIR` (kalibr.hpp)
#include <CLI/CLI.hpp>

namespace flexstereo::calib {

void add_calib_command(CLI::App& app);

}  // namespace flexstereo::calib
