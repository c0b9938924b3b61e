// summarize_evaluations: mean and spread over flights, the floors' verdicts, and clear errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "flexstereo/eval/summary.hpp"

namespace flexstereo::eval {
namespace {
namespace fs = std::filesystem;

std::string write_run(const std::string& dir, double roll_deg, double z_mm, double dz_m, double incomplete) {
  fs::create_directories(dir);
  nlohmann::json j = {{"scene_depth_mean_m", 100.0}, {"configs", nlohmann::json::object()}};
  j["configs"]["full"] = {{"rmse_rot_deg", {roll_deg, 0.01, 0.01}}, {"rmse_pos_mm", {0.1, 1.0, z_mm}},
                          {"nrmse_median", 0.2}, {"nees_mean", 6.0},
                          {"depth", {{"dz_mean_m", dz_m}, {"incomplete_mean", incomplete}, {"coverage_mean", 0.7},
                                     {"coverage_band_mean", {0.4, 0.8, 0.6}}}}};
  j["configs"]["imu_only"] = {{"rmse_rot_deg", {0.5, 0.4, 0.1}}, {"rmse_pos_mm", {5e4, 5e4, 1e4}}, {"nrmse_median", nullptr}};
  std::ofstream(dir + "/metrics.json") << j.dump();
  return dir;
}

TEST(Summary, MeanAndSpreadOverFlightsAndTheFloors) {
  const std::string root = (fs::temp_directory_path() / "flexstereo_test_summary").string();
  fs::remove_all(root);
  const std::vector<std::string> runs = {write_run(root + "/a", 0.03, 2.0, 1.0, 0.05),
                                         write_run(root + "/b", 0.05, 4.0, 1.4, 0.07),
                                         write_run(root + "/c", 0.04, 3.0, 1.2, 0.18)};
  const Summary s = summarize_evaluations(runs, root + "/out");
  const auto& roll = s.json.at("configs").at("full").at("roll_rmse_deg");
  EXPECT_NEAR(roll.at("mean").get<double>(), 0.04, 1e-12);
  EXPECT_NEAR(roll.at("min").get<double>(), 0.03, 1e-12);
  EXPECT_NEAR(roll.at("max").get<double>(), 0.05, 1e-12);
  EXPECT_EQ(roll.at("flights").get<int>(), 3);
  EXPECT_NEAR(s.json.at("configs").at("full").at("dz_fraction").at("mean").get<double>(), 1.2, 1e-9);  // % of 100 m
  // A null metric is left out, not read as zero.
  EXPECT_FALSE(s.json.at("configs").at("imu_only").contains("nrmse_median"));
  const auto& floors = s.json.at("floors");
  EXPECT_TRUE(floors.at("full roll RMSE").at("pass").get<bool>());
  EXPECT_TRUE(floors.at("full Δz mean").at("pass").get<bool>());       // 1.2 % ≤ 1.5 %
  EXPECT_FALSE(floors.at("full Δ# mean").at("pass").get<bool>());      // 10 % > 9 %
  EXPECT_TRUE(fs::exists(root + "/out/summary.md"));
  EXPECT_NE(s.markdown.find("What to read first"), std::string::npos);
}

TEST(Summary, ScenarioTableHasOneRowPerLabelledRun) {
  const std::string root = (fs::temp_directory_path() / "flexstereo_test_scenarios").string();
  fs::remove_all(root);
  const std::string calm = write_run(root + "/calm", 0.04, 1.4, 1.2, 0.08);
  const std::string gusts = write_run(root + "/gusts", 0.05, 2.5, 2.0, 0.12);
  const Summary s = compare_evaluations({{"none", calm}, {"gusts_x2", gusts}}, root + "/out");
  EXPECT_NEAR(s.json.at("gusts_x2").at("full").at("z_rmse_mm").get<double>(), 2.5, 1e-12);
  EXPECT_NEAR(s.json.at("none").at("full").at("dz_fraction").get<double>(), 1.2, 1e-9);
  EXPECT_TRUE(s.json.at("none").at("fixed").at("roll_rmse_deg").is_null());  // no fixed configuration in these runs
  EXPECT_NEAR(s.json.at("none").at("full").at("coverage_mean").get<double>(), 70.0, 1e-9);
  EXPECT_NEAR(s.json.at("none").at("full").at("coverage_near").get<double>(), 40.0, 1e-9);  // the nearest band
  EXPECT_TRUE(fs::exists(root + "/out/scenarios.md"));
  EXPECT_LT(s.markdown.find("| [none]"), s.markdown.find("| [gusts_x2]")) << "rows keep the order given";
  EXPECT_THROW(compare_evaluations({{"x", root + "/missing"}}, root + "/out"), std::runtime_error);
}

TEST(Summary, RefusesMissingOrMalformedMetrics) {
  const std::string root = (fs::temp_directory_path() / "flexstereo_test_summary_bad").string();
  fs::remove_all(root);
  fs::create_directories(root + "/empty");
  EXPECT_THROW(summarize_evaluations({root + "/empty"}, root + "/out"), std::runtime_error);
  fs::create_directories(root + "/bad");
  std::ofstream(root + "/bad/metrics.json") << "{\"configs\": 3}";
  try {
    summarize_evaluations({root + "/bad"}, root + "/out");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(root + "/bad/metrics.json"), std::string::npos) << e.what();
  }
  EXPECT_THROW(summarize_evaluations({}, root + "/out"), std::runtime_error);
}

TEST(Summary, NoiseSweepAveragesTheFlightsOfEachMultipleAndChecksTheShape) {
  const std::string root = (fs::temp_directory_path() / "flexstereo_test_sweep").string();
  fs::remove_all(root);
  auto run = [&](const std::string& name, double full_roll, double full_z) {
    const std::string dir = write_run(root + "/" + name, full_roll, full_z, 1.0, 0.05);
    nlohmann::json j = nlohmann::json::parse(std::ifstream(dir + "/metrics.json"));
    j["configs"]["fixed"] = {{"rmse_rot_deg", {2.0, 0.01, 0.01}}, {"rmse_pos_mm", {0.1, 1.0, 50.0}}, {"nrmse_median", 0.24}};
    std::ofstream(dir + "/metrics.json") << j.dump();
    return dir;
  };
  const Summary s = sweep_evaluations({{1, run("a1", 0.03, 1.0)}, {1, run("b1", 0.05, 2.0)},
                                       {8, run("a8", 0.06, 2.0)}, {8, run("b8", 0.08, 4.0)}},
                                      root + "/out");
  const auto& sweep = s.json.at("noise_sweep");
  ASSERT_EQ(sweep.size(), 2u);
  EXPECT_EQ(sweep.at(0).at("multiplier").get<double>(), 1.0);
  EXPECT_EQ(sweep.at(0).at("flights").get<int>(), 2);
  const auto& full1 = sweep.at(0).at("configs").at("full");
  EXPECT_NEAR(full1.at("rmse_rot_deg").at(0).get<double>(), 0.04, 1e-12);
  EXPECT_NEAR(full1.at("rmse_pos_mm").at(2).get<double>(), 1.5, 1e-12);
  EXPECT_NEAR(full1.at("spread").at("roll_rmse_deg").at("max").get<double>(), 0.05, 1e-12);
  EXPECT_TRUE(s.json.at("checks").at("full_beats_fixed_everywhere").get<bool>());
  EXPECT_NEAR(s.json.at("checks").at("full_x8_over_x1").at("z").get<double>(), 2.0, 1e-12);  // 3 mm / 1.5 mm
  EXPECT_TRUE(s.json.at("checks").at("full_x8_over_x1").at("pass").get<bool>());  // roll 1.75x, z 2x: at the bound
  EXPECT_TRUE(fs::exists(root + "/out/noise_sweep.md"));
  EXPECT_TRUE(fs::exists(root + "/out/metrics.json"));  // what the plot script reads
  EXPECT_THROW(sweep_evaluations({{0, root + "/a1"}}, root + "/out"), std::runtime_error);
  EXPECT_THROW(sweep_evaluations({}, root + "/out"), std::runtime_error);
}

}  // namespace
}  // namespace flexstereo::eval
