// Configuration errors name the key; same seed gives a byte-identical dataset; the dataset reads back.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "flexstereo/dataset/dataset.hpp"
#include "flexstereo/sim/run.hpp"

namespace fs = std::filesystem;
using namespace flexstereo;
using namespace flexstereo::sim;

namespace {

std::string tmp(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("flexstereo_sim_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p.string();
}

std::string config_error(const std::string& yaml) {
  const std::string path = tmp("cfg") + ".yaml";
  std::ofstream(path) << yaml;
  try {
    SimOptions::load(path);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

SimOptions tiny() {
  SimOptions o;
  o.duration_s = 0.2;  // 5 frames
  o.camera.width = 360;
  o.camera.height = 240;
  o.camera.focal_px = 250;
  return o;
}

}  // namespace

TEST(SimConfig, MalformedConfigNamesTheKey) {
  EXPECT_NE(config_error("wing:\n  roll_stiffnes_nm_rad: 3\n").find("wing.roll_stiffnes_nm_rad"), std::string::npos);
  EXPECT_NE(config_error("imu:\n  rate_hz: fast\n").find("imu.rate_hz"), std::string::npos);
  EXPECT_NE(config_error("imu:\n  rate_hz: 300\n").find("imu.rate_hz"), std::string::npos);  // does not divide 1000
  EXPECT_NE(config_error("trajectory:\n  speed_mps: -4\n").find("trajectory.speed_mps"), std::string::npos);
  EXPECT_NE(config_error("trajectory:\n  legs: [{duration_s: 3, turn: 2}]\n").find("trajectory.legs[0].turn"),
            std::string::npos);
  EXPECT_NE(config_error("camera:\n  baseline_m: 2.0\n").find("camera.baseline_m"), std::string::npos);
  EXPECT_NE(config_error("seed: -3\n").find("seed"), std::string::npos);
  EXPECT_EQ(config_error("seed: 3\nimu:\n  noise_scale: 8\n"), "");
}

TEST(SimConfig, YamlRoundTripIsExact) {
  SimOptions o;
  o.seed = 42;
  o.imu.noise_scale = 8;
  o.trajectory.legs = {{12.5, 0.0}, {7.0, -3.0}};
  const std::string y = o.to_yaml();
  const SimOptions back = SimOptions::from_config(ConfigNode::from_node(YAML::Load(y), "test"));
  EXPECT_EQ(back.to_yaml(), y);
  const std::string path = tmp("default") + ".yaml";
  std::ofstream(path) << SimOptions().to_yaml();
  EXPECT_EQ(SimOptions::load(path).to_yaml(), SimOptions().to_yaml());
}

TEST(SimConfig, BringupDefaultsEqualBuiltInDefaults) {
  const SimOptions o = SimOptions::load(std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/sim.yaml");
  EXPECT_EQ(o.to_yaml(), SimOptions().to_yaml());
}

// Every overlay users are pointed at loads on top of the default flight (rates that divide the physics
// rate, known keys), and changes something.
TEST(SimConfig, EveryShippedScenarioOverlaysTheDefaults) {
  const SimOptions base = SimOptions::load(std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/sim.yaml");
  int n = 0;
  for (const auto& e : fs::directory_iterator(std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/scenarios")) {
    if (e.path().extension() != ".yaml") continue;
    SCOPED_TRACE(e.path().string());
    SimOptions o;
    ASSERT_NO_THROW(o = base.overlay(e.path().string()));
    EXPECT_NE(o.to_yaml(), base.to_yaml());
    ++n;
  }
  EXPECT_GE(n, 10);
}

TEST(SimRun, SameSeedGivesByteIdenticalDataset) {
  const std::string a = tmp("a"), b = tmp("b");
  const RunSummary sa = run_to_dataset(tiny(), a, 2);
  run_to_dataset(tiny(), b, 1);  // thread count must not matter either
  EXPECT_EQ(sa.num_frames, 5);
  size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    ASSERT_TRUE(fs::exists(fs::path(b) / rel)) << rel;
    EXPECT_EQ(slurp(e.path()), slurp(fs::path(b) / rel)) << rel;
    ++files;
  }
  EXPECT_EQ(files, 2u + 3u * 5u + 3u + 2u + 4u);  // yamls, images+depth, image lists, imu, gt

  SimOptions other = tiny();
  other.seed = 2;
  const std::string c = tmp("c");
  run_to_dataset(other, c, 2);
  EXPECT_NE(slurp(fs::path(a) / "mav0/imu0/data.csv"), slurp(fs::path(c) / "mav0/imu0/data.csv"));
}

TEST(SimRun, DatasetReadsBackConsistently) {
  const std::string a = tmp("read");
  const SimOptions o = tiny();
  run_to_dataset(o, a, 2);
  const dataset::Dataset ds = dataset::Dataset::open(a);
  EXPECT_EQ(ds.frames().size(), 5u);
  EXPECT_EQ(ds.imu1().size(), 41u);
  EXPECT_EQ(ds.imu2().size(), 41u);
  EXPECT_EQ(ds.load_left(2).size(), cv::Size(360, 240));
  EXPECT_EQ(ds.load_depth(2).type(), CV_32FC1);
  const Pose T = *ds.gt_T_i1_i2_at(ds.frames()[3].t_ns);
  EXPECT_NEAR(T.p.y(), -3.0, 0.02);
  EXPECT_LT(pose_error(ds.rig().T_c1_c2(T), *ds.gt_T_c1_c2_at(ds.frames()[3].t_ns)).norm(), 1e-9);
  EXPECT_EQ(ds.sim_config_text(), o.to_yaml());
}
