#pragma once
// `flexstereo vision`: runs the vision relative-pose stage on one image pair or on a dataset.
#include <CLI/CLI.hpp>

namespace flexstereo::vision {

void add_vision_command(CLI::App& app);

}  // namespace flexstereo::vision
