#pragma once
// Several evaluations of one protocol (held-out flights, each an OUT/metrics.json of evaluate_estimates)
// in one table: per configuration the mean and the spread (min-max) of every headline metric, beside the
// paper's numbers and the product's floors. `flexstereo eval --summarize DIR... --out OUT`.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace flexstereo::eval {

struct Summary {
  nlohmann::json json;  // what OUT/summary.json holds
  std::string markdown, markdown_path, json_path;
};

/// Reads DIR/metrics.json of every directory (throws naming a missing or malformed one), writes
/// OUT/summary.md and OUT/summary.json.
Summary summarize_evaluations(const std::vector<std::string>& eval_dirs, const std::string& out_dir);

/// One row per labelled evaluation (a scenario and its DIR/metrics.json): full's headline metrics beside
/// the fixed baseline's, and how many depth maps the path that flies published. Writes OUT/scenarios.md
/// and OUT/scenarios.json. `flexstereo eval --compare NAME=DIR... --out OUT`.
Summary compare_evaluations(const std::vector<std::pair<std::string, std::string>>& labelled_dirs,
                            const std::string& out_dir);

/// The IMU-noise sweep (the paper's Fig. "noise") from evaluations of recorded flights: each run is
/// (noise variance multiple, DIR/metrics.json), several flights per multiple are averaged (min-max kept).
/// Writes OUT/noise_sweep.md and OUT/metrics.json (`noise_sweep`, what tools/plot_eval.py plots), and
/// checks what the sweep must show: full below fixed on roll and z at every multiple, and full at x8
/// within 2x of x1. `flexstereo eval --sweep M=DIR... --out OUT`.
Summary sweep_evaluations(const std::vector<std::pair<double, std::string>>& runs, const std::string& out_dir);

}  // namespace flexstereo::eval
