// run_offline_evaluation end to end on a tiny simulated flight (small images, 1.5 s): every stage
// library wired, all outputs written, noise sweep adds its section.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "flexstereo/eval/runner.hpp"

namespace flexstereo::eval {
namespace {
namespace fs = std::filesystem;

TEST(Runner, SimulatesRunsEveryConfigurationAndWritesTheReport) {
  const std::string out = (fs::temp_directory_path() / "flexstereo_test_runner").string();
  fs::remove_all(out);
  fs::create_directories(out);
  {
    std::ofstream f(out + "/sim.yaml");
    f << "duration_s: 1.5\ncamera: {width: 360, height: 240, focal_px: 250, rate_hz: 10}\n";
  }
  RunnerOptions ro;
  ro.out_dir = out;
  ro.sim_params = out + "/sim.yaml";
  ro.noise_sweep = true;
  ro.noise_multipliers = {1, 8};
  EvalOptions eo;
  eo.frames_step = 3;
  eo.make_plots = false;
  eo.depth.matcher.num_disparities = 64;
  const EvalResult r = run_offline_evaluation(ro, eo);
  for (const std::string& c : all_configs()) {
    ASSERT_TRUE(r.configs.count(c)) << c;
    EXPECT_GT(r.configs.at(c).num_estimates, 0u) << c;
    EXPECT_TRUE(std::isfinite(r.configs.at(c).nrmse_median)) << c;
    EXPECT_EQ(r.configs.at(c).depth.present, c != "imu_only") << c;
    EXPECT_TRUE(fs::exists(out + "/estimates/" + c + "_T_i1_i2.csv")) << c;
  }
  // The IMU modes explain most of the roll the fixed baseline misses.
  EXPECT_LT(r.configs.at("imu_prior").rmse_rot_deg.x(), 0.5 * r.configs.at("fixed").rmse_rot_deg.x());
  EXPECT_TRUE(std::isfinite(r.scene_depth_mean_m));
  ASSERT_EQ(r.noise_sweep.size(), 2u);
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(out + "/metrics.json"));
  EXPECT_EQ(j.at("noise_sweep").size(), 2u);
  EXPECT_TRUE(fs::exists(out + "/report.md"));
  // The report says which wing model the filters ran on.
  EXPECT_NE(r.wing_model.find("Gaussian"), std::string::npos) << r.wing_model;
  EXPECT_EQ(j.at("wing_model").get<std::string>(), r.wing_model);
  std::stringstream report;
  report << std::ifstream(out + "/report.md").rdbuf();
  EXPECT_NE(report.str().find("Wing prior: " + r.wing_model), std::string::npos);
}

TEST(Runner, UnknownConfigurationFailsBeforeAnyWork) {
  RunnerOptions ro;
  ro.out_dir = (fs::temp_directory_path() / "flexstereo_test_runner_bad").string();
  ro.configs = {"fixed", "stereo_magic"};
  // A named object: GCC 12 warns (maybe-uninitialized) about a temporary built inside EXPECT_THROW.
  const EvalOptions eo;
  EXPECT_THROW(run_offline_evaluation(ro, eo), std::exception);
}

}  // namespace
}  // namespace flexstereo::eval
