// evaluate_estimates end to end on a tiny rendered dataset: files, stable JSON keys, and the paper's
// qualitative result (the fixed baseline loses most of the depth map under roll, the estimate does not).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "../depth/synthetic_scene.hpp"
#include "flexstereo/eval/evaluate.hpp"

namespace flexstereo::eval {
namespace {
namespace fs = std::filesystem;

Pose true_T_i1_i2(const StereoRig& rig, double t) {
  const double w = 2 * M_PI * 1.5;
  return Pose(rig.T_i1_i2_nominal.q * exp_so3(Vec3(0.035 * std::sin(w * t), 1e-4 * std::cos(w * t), 2e-4 * std::sin(3 * t))),
              rig.T_i1_i2_nominal.p + Vec3(3e-4 * std::cos(2 * t), 3e-3 * std::sin(4 * t), 0.05 * std::sin(w * t)));
}

std::string make_dataset(const std::string& dir, StereoRig& rig) {
  rig = StereoRig::paper_default();
  rig.cam1 = rig.cam2 = depth::test::small_camera(320, 240, 250.0);
  fs::remove_all(dir);
  const cv::Mat tex = depth::test::make_texture(2000, 1500);
  const double Z = 40.0;
  {
    dataset::DatasetWriter w(dir, rig);
    for (int k = 0; k <= 100; ++k) {  // ground truth at 100 Hz over 1 s
      const double t = k * 0.01;
      w.add_ground_truth(int64_t(std::llround(t * 1e9)), Pose(), true_T_i1_i2(rig, t));
    }
    for (int k = 0; k < 20; k += 1) {  // frames at 20 Hz
      const double t = k * 0.05;
      const Pose T_c1_c2 = rig.T_c1_c2(true_T_i1_i2(rig, t));
      w.add_frame(int64_t(std::llround(t * 1e9)), depth::test::render_plane(tex, 0.08, Z, rig.cam1, Pose()),
                  depth::test::render_plane(tex, 0.08, Z, rig.cam2, T_c1_c2),
                  cv::Mat(rig.cam1.height, rig.cam1.width, CV_32FC1, cv::Scalar(Z)));
    }
    w.close();
  }
  return dir;
}

TEST(Evaluate, WritesEverythingAndShowsTheFixedBaselineFailure) {
  const std::string root = (fs::temp_directory_path() / "flexstereo_test_eval").string();
  StereoRig rig;
  const dataset::Dataset ds = dataset::Dataset::open(make_dataset(root + "/data", rig));
  ASSERT_GE(ds.frames().size(), 20u);

  std::map<std::string, std::vector<StampedPose>> est;
  const Pose T_mu = mean_pose(ds.gt_T_i1_i2());
  for (int k = 0; k <= 100; ++k) {
    const double t = k * 0.01;
    const int64_t t_ns = int64_t(std::llround(t * 1e9));
    est["fixed"].push_back({t_ns, T_mu});
    // An estimate with a small roll error (0.05°) and 2 mm of z error.
    const Pose T = true_T_i1_i2(rig, t);
    est["full"].push_back({t_ns, Pose(T.q * exp_so3(Vec3(8.7e-4, 0, 0)), T.p + Vec3(0, 0, 0.002))});
  }
  EvalOptions o;
  o.frames_step = 2;
  o.depth.matcher.num_disparities = 64;
  o.depth.matcher.block_size = 11;
  o.make_plots = false;
  const std::string out = root + "/out";
  fs::remove_all(out);
  fs::create_directories(out);
  std::ofstream(out + "/report.md") << "an earlier run's report\n";
  const EvalResult r = evaluate_estimates(ds, est, o, out);
  // Written whole under temporary names, then renamed over whatever was there.
  EXPECT_FALSE(fs::exists(out + "/report.md.tmp"));
  EXPECT_FALSE(fs::exists(out + "/metrics.json.tmp"));
  std::stringstream report;
  report << std::ifstream(out + "/report.md").rdbuf();
  EXPECT_EQ(report.str().find("an earlier run"), std::string::npos);

  // Stable keys.
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(out + "/metrics.json"));
  ASSERT_TRUE(j.contains("scene_depth_mean_m"));
  for (const char* c : {"fixed", "full"}) {
    const auto& cj = j.at("configs").at(c);
    EXPECT_EQ(cj.at("rmse_rot_deg").size(), 3u);
    EXPECT_EQ(cj.at("rmse_pos_mm").size(), 3u);
    EXPECT_TRUE(cj.at("nrmse_median").is_number());
    for (const char* k : {"dz_mean_m", "dz_median_m", "incomplete_mean", "incomplete_median"}) {
      EXPECT_TRUE(cj.at("depth").at(k).is_number()) << c << "." << k;
    }
  }
  EXPECT_NEAR(j["scene_depth_mean_m"].get<double>(), 40.0, 2.0);
  EXPECT_NEAR(r.configs.at("full").rmse_rot_deg.x(), 0.05, 1e-3);
  EXPECT_NEAR(r.configs.at("full").rmse_pos_mm.z(), 2.0, 1e-3);
  EXPECT_NEAR(r.configs.at("fixed").rmse_rot_deg.x(), 2.0 / std::sqrt(2.0), 0.15);
  EXPECT_LT(r.configs.at("full").nrmse_median, 0.1);
  EXPECT_GT(r.configs.at("fixed").nrmse_median, 0.4);

  const DepthStats& fixed = r.configs.at("fixed").depth, &full = r.configs.at("full").depth;
  EXPECT_EQ(full.frames, 10u);
  EXPECT_LT(full.incomplete_mean, 0.1);
  EXPECT_GT(fixed.incomplete_mean, full.incomplete_mean + 0.2);
  EXPECT_LT(full.dz_mean_m, 0.03 * r.scene_depth_mean_m);

  for (const char* f : {"/report.md", "/estimates/full_T_i1_i2.csv", "/estimates/fixed_T_c1_c2.csv",
                        "/errors/full.csv", "/depth_errors.csv"}) {
    EXPECT_TRUE(fs::exists(out + f)) << f;
  }
  // Estimates CSV round-trips through the dataset reader (same format as the ground truth).
  EXPECT_EQ(dataset::read_pose_csv(out + "/estimates/full_T_i1_i2.csv").size(), est["full"].size());
  ASSERT_FALSE(r.triptych_t_ns.empty());
  const cv::Mat D = dataset::read_depth_tiff(out + "/depth/full/" + std::to_string(r.triptych_t_ns[0]) + ".tiff");
  EXPECT_EQ(D.size(), cv::Size(320, 240));
}

// With a recording of the path that flies: every recorded map is scored as the depth component's (not
// recomputed), the other configurations on every frames_step-th of those frames, and NEES comes from the
// recorded covariance.
TEST(Evaluate, ScoresEveryFlownDepthMapAndTheRecordedCovariance) {
  const std::string root = (fs::temp_directory_path() / "flexstereo_test_eval_flown").string();
  StereoRig rig;
  const dataset::Dataset ds = dataset::Dataset::open(make_dataset(root + "/data", rig));
  std::map<std::string, std::vector<StampedPose>> est;
  FlownRecord flown;
  flown.counts.source = "test.mcap";
  const Pose T_mu = mean_pose(ds.gt_T_i1_i2());
  const Vec6 err = (Vec6() << 8.7e-4, 0, 0, 0, 0, 0.002).finished();
  // σ equal to the error on the two perturbed axes: NEES = 1 + 1 (the other axes contribute nothing).
  const Mat6 cov = (Vec6() << 8.7e-4, 1, 1, 1, 1, 0.002).finished().cwiseAbs2().asDiagonal();
  for (int k = 0; k <= 100; ++k) {
    const int64_t t_ns = int64_t(std::llround(k * 0.01 * 1e9));
    const Pose T = true_T_i1_i2(rig, k * 0.01);
    est["fixed"].push_back({t_ns, T_mu});
    est["full"].push_back({t_ns, Pose(T.q * exp_so3(err.head<3>()), T.p + err.tail<3>())});
    flown.cov_theta_p["full"].push_back(cov);
  }
  flown.status_counts["full"] = {{"ok", 99}, {"degraded", 2}};
  EvalOptions o;
  o.frames_step = 2;
  o.depth.matcher.num_disparities = 64;
  o.depth.matcher.block_size = 11;
  o.make_plots = false;
  // The "published" maps are the fixed baseline's: if they were recomputed from full's estimate instead,
  // full's row would not show the fixed baseline's incompleteness.
  depth::DepthOptions dopt = o.depth;
  depth::StereoDepth stage(ds.rig(), dopt);
  std::map<int64_t, cv::Mat> maps;
  for (size_t i = 0; i < ds.frames().size(); ++i) {
    if (i % 3 == 1) continue;  // pairs the depth component dropped
    const int64_t t = ds.frames()[i].t_ns;
    maps[t] = stage.process(ds.load_left(i), ds.load_right(i), ds.rig().T_c1_c2(T_mu)).depth_m;
    flown.depth_stamps.push_back(t);
  }
  int loads = 0;
  flown.load_depth = [&](int64_t t) {
    ++loads;
    return maps.at(t);
  };
  const std::string out = root + "/out";
  fs::remove_all(out);
  const EvalResult r = evaluate_estimates(ds, est, o, out, &flown);

  const DepthStats& full = r.configs.at("full").depth, &fixed = r.configs.at("fixed").depth;
  EXPECT_TRUE(full.published);
  EXPECT_FALSE(fixed.published);
  EXPECT_EQ(full.frames, flown.depth_stamps.size());
  EXPECT_EQ(fixed.frames, (flown.depth_stamps.size() + 1) / 2);
  EXPECT_GE(loads, int(flown.depth_stamps.size()));
  EXPECT_GT(full.incomplete_mean, 0.2) << "full's row must be the recorded (fixed-pose) maps";
  EXPECT_NEAR(full.incomplete_mean, fixed.incomplete_mean, 0.1);
  EXPECT_NEAR(r.configs.at("full").nees_mean, 2.0, 0.05);
  EXPECT_TRUE(std::isnan(r.configs.at("fixed").nees_mean));  // no covariance recorded for it
  EXPECT_EQ(r.configs.at("full").status_counts.at("degraded"), 2u);
  EXPECT_EQ(r.flown.depth_maps, flown.depth_stamps.size());
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(out + "/metrics.json"));
  EXPECT_TRUE(j.at("configs").at("full").at("depth").at("published").get<bool>());
  EXPECT_EQ(j.at("flown").at("pairs").get<size_t>(), ds.frames().size());
  std::ifstream report(out + "/report.md");
  const std::string text((std::istreambuf_iterator<char>(report)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("The path that flies"), std::string::npos);
  EXPECT_NE(text.find("full (published)"), std::string::npos);
}

TEST(Evaluate, RejectsDatasetsWithoutGroundTruthAndBadSeries) {
  const std::string root = (fs::temp_directory_path() / "flexstereo_test_eval2").string();
  StereoRig rig;
  const dataset::Dataset ds = dataset::Dataset::open(make_dataset(root + "/data", rig));
  EvalOptions o;
  o.make_plots = false;
  std::map<std::string, std::vector<StampedPose>> est{{"full", {{10, Pose()}, {5, Pose()}}}};
  EXPECT_THROW(evaluate_estimates(ds, est, o, root + "/out"), std::runtime_error);
  EXPECT_THROW(evaluate_estimates(ds, {}, o, root + "/out"), std::runtime_error);
}

}  // namespace
}  // namespace flexstereo::eval
