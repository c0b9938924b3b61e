#pragma once
#include <CLI/CLI.hpp>

namespace flexstereo::eval {

/// `flexstereo eval [--dataset DIR | --simulate] --out DIR [--frames-step N] [--noise-sweep]
/// [--configs fixed,full,...] [--duration S] [--*-params FILE]`: the paper's evaluation, end to end.
void add_eval_command(CLI::App& app);

}  // namespace flexstereo::eval
