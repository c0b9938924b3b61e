#pragma once
// What the `flexstereo` executable is assembled from: every stage's subcommand and every component.
#include <CLI/CLI.hpp>

namespace flexstereo::cli {

/// Thrown by a subcommand that finished with a specific exit code.
struct ExitCode {
  int code;
};

/// Registers the DDS component types of every stage with core::ComponentRegistry.
void register_all_components();
/// Adds the offline subcommands of every stage (sim, calib, eval, ...).
void add_stage_commands(CLI::App& app);

}  // namespace flexstereo::cli
