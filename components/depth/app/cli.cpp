// `flexstereo depth-middlebury`: the depth stage on Middlebury teddy/cones next to bare OpenCV.
#include "flexstereo/depth/cli.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "flexstereo/depth/middlebury.hpp"
#include <spdlog/spdlog.h>

namespace flexstereo::depth {
namespace {

struct MiddleburyArgs {
  std::string data_dir = std::string(FLEXSTEREO_DEFAULT_SHARED_DIR) + "/data/middlebury";
  std::string params;
  int disparity_range = 0;
  int window = 0;
  double threshold_px = 1.0;
  std::string json_path;
};

nlohmann::json to_json(const DisparityScore& s) {
  return {{"n_gt", s.n_gt}, {"n_valid", s.n_valid}, {"bad_rate", s.bad_rate},
          {"bad_rate_all", s.bad_rate_all}, {"density", s.density}};
}

void run(const MiddleburyArgs& a) {
  DepthOptions o = middlebury_default_options();
  if (!a.params.empty()) {
    const ConfigNode c = ConfigNode::load_file(a.params);
    o = DepthOptions::from_config(c);
    c.check_all_used();
  }
  if (a.disparity_range > 0) o.matcher.num_disparities = a.disparity_range;
  if (a.window > 0) o.matcher.block_size = a.window;
  o.validate();
  spdlog::info("depth: options\n{}", o.summary());
  nlohmann::json out = nlohmann::json::object();
  char head[64];
  std::snprintf(head, sizeof head, "ours bad>%.1fpx / dense", a.threshold_px);
  std::printf("%-7s | %-22s | %-22s | depth<->disp\n", "scene", head, "bare OpenCV bad / dense");
  for (const char* scene : {"teddy", "cones"}) {
    const std::string dir = a.data_dir + "/" + scene;
    if (!std::filesystem::is_directory(dir)) throw std::runtime_error("depth-middlebury: no scene folder " + dir);
    const MiddleburyResult r = evaluate_middlebury_scene(dir, o, a.threshold_px);
    std::printf("%-7s | %6.2f %% / %6.2f %%     | %6.2f %% / %6.2f %%     | %.2e px\n", scene,
                100 * r.ours.bad_rate, 100 * r.ours.density, 100 * r.bare.bad_rate, 100 * r.bare.density,
                r.depth_disparity_consistency_px);
    out[scene] = {{"ours", to_json(r.ours)}, {"bare_opencv", to_json(r.bare)},
                  {"depth_disparity_consistency_px", r.depth_disparity_consistency_px}};
  }
  std::printf("bad = |d - d_gt| > %.1f px over pixels with ground truth where the estimate is valid;\n"
              "dense = valid estimates / pixels with ground truth (bad_rate_all in --json counts invalid as bad)\n",
              a.threshold_px);
  if (!a.json_path.empty()) {
    std::ofstream f(a.json_path);
    if (!f) throw std::runtime_error("depth-middlebury: cannot write " + a.json_path);
    f << out.dump(2) << "\n";
  }
}

}  // namespace

void add_depth_middlebury_command(CLI::App& app) {
  auto args = std::make_shared<MiddleburyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "depth-middlebury", "Depth stage on Middlebury teddy/cones: bad-pixel rate and density vs ground truth, "
                          "next to bare OpenCV with the same parameters");
  cmd->add_option("--data", args->data_dir, "folder holding teddy/ and cones/")->capture_default_str();
  cmd->add_option("--params", args->params, "depth.yaml (default: built-in defaults, disparity_range 64)");
  cmd->add_option("--disparity-range", args->disparity_range, "override disparity_range (multiple of 16)");
  cmd->add_option("--window", args->window, "override correlation_window_size (odd)");
  cmd->add_option("--threshold", args->threshold_px, "bad-pixel threshold [px]")->capture_default_str();
  cmd->add_option("--json", args->json_path, "also write the numbers as JSON");
  cmd->callback([args] { run(*args); });
}

}  // namespace flexstereo::depth
