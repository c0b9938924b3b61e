// Real images: Middlebury 2003 teddy/cones (quarter size, rectified: R = I, t along +x). Intrinsics are
// unknown; f = 0.8 width and a centred principal point are assumed, so only checks that hold for any
// rectified pair are made (rotation ~ identity, direction ~ +x).
#include <gtest/gtest.h>

#include <filesystem>

#include <cstdio>

#include "flexstereo/imageio/image_io.hpp"
#include "test_helpers.hpp"

namespace flexstereo::vision::test {
namespace {

class Middlebury : public testing::TestWithParam<const char*> {};

TEST_P(Middlebury, RectifiedPairGivesIdentityRotationAndHorizontalDirection) {
  const std::string dir = std::string(FLEXSTEREO_SHARED_DIR) + "/data/middlebury/" + GetParam();
  if (!std::filesystem::exists(dir + "/im2.png")) GTEST_SKIP() << "no Middlebury data at " << dir;
  const cv::Mat left = imageio::read_image(dir + "/im2.png", imageio::ReadMode::kGrayscale);
  const cv::Mat right = imageio::read_image(dir + "/im6.png", imageio::ReadMode::kGrayscale);
  StereoRig rig;  // camera frames = rig frames
  for (PinholeCamera* c : {&rig.cam1, &rig.cam2}) {
    c->width = left.cols;
    c->height = left.rows;
    c->fx = c->fy = 0.8 * left.cols;
    c->cx = 0.5 * (left.cols - 1);
    c->cy = 0.5 * (left.rows - 1);
  }
  rig.T_i1_i2_nominal = Pose(Quat::Identity(), Vec3(1.0, 0.0, 0.0));
  BaselinePrior prior;
  prior.T_mu = rig.T_i1_i2_nominal;
  prior.sigma << Vec3::Constant(1.0 * M_PI / 180.0), Vec3::Constant(0.05);
  for (SolverType solver : {SolverType::kOpenGv, SolverType::kOpenCv}) {
    const VisionResult r = VisionRelativePose(seeded_options(solver), rig, prior).process(left, right);
    ASSERT_TRUE(r.has_solution) << r.message;
    const double rot_deg = rad2deg(rotation_error_rad(Quat::Identity(), r.q_c1_c2));
    std::printf("%s [%s]: %s, matches %d inliers %d, rotation %.3f deg, t_dir (%.3f %.3f %.3f), sigma_rot %.3f deg\n",
                GetParam(), to_string(solver), to_string(r.status), r.num_matches, r.num_inliers, rot_deg,
                r.t_dir_c1_c2.x(), r.t_dir_c1_c2.y(), r.t_dir_c1_c2.z(),
                rad2deg(std::sqrt(r.Sigma_cam.topLeftCorner<3, 3>().trace())));
    EXPECT_EQ(r.status, VisionStatus::kAccepted) << r.message;
    EXPECT_LT(rot_deg, 0.5);
    EXPECT_GT(r.t_dir_c1_c2.x(), 0.99);
  }
}

INSTANTIATE_TEST_SUITE_P(Pairs, Middlebury, testing::Values("teddy", "cones"));

}  // namespace
}  // namespace flexstereo::vision::test

#include <fstream>

#include "flexstereo/vision/cli.hpp"

namespace flexstereo::vision::test {
namespace {

TEST(VisionCli, PairModeRunsAndBadInputNamesTheFile) {
  const std::string dir = std::string(FLEXSTEREO_SHARED_DIR) + "/data/middlebury/teddy";
  if (!std::filesystem::exists(dir + "/im2.png")) GTEST_SKIP() << "no Middlebury data at " << dir;
  const std::string tmp = testing::TempDir();
  StereoRig rig;
  for (PinholeCamera* c : {&rig.cam1, &rig.cam2}) {
    c->width = 450;
    c->height = 375;
    c->fx = c->fy = 360.0;
    c->cx = 224.5;
    c->cy = 187.0;
  }
  rig.T_i1_i2_nominal = Pose(Quat::Identity(), Vec3(1.0, 0.0, 0.0));
  rig.save(tmp + "/mb_sensor.yaml");
  BaselinePrior prior;
  prior.T_mu = rig.T_i1_i2_nominal;
  prior.sigma << Vec3::Constant(0.02), Vec3::Constant(0.05);
  prior.save(tmp + "/mb_prior.yaml");
  auto run = [&](std::vector<std::string> args) {
    CLI::App app("flexstereo");
    add_vision_command(app);
    args.insert(args.begin(), "flexstereo");
    std::vector<const char*> argv;
    for (const auto& a : args) argv.push_back(a.c_str());
    app.parse(static_cast<int>(argv.size()), argv.data());
  };
  const std::string params = std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/params/vision.yaml";
  EXPECT_NO_THROW(run({"vision", "--params", params, "--prior", tmp + "/mb_prior.yaml", "--sensor",
                       tmp + "/mb_sensor.yaml", "--left", dir + "/im2.png", "--right", dir + "/im6.png"}));
  try {
    run({"vision", "--prior", tmp + "/mb_prior.yaml", "--sensor", tmp + "/mb_sensor.yaml", "--left",
         dir + "/missing.png", "--right", dir + "/im6.png"});
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.png"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace flexstereo::vision::test
