// Lens distortion on PinholeCamera: sensor.yaml keys, CameraInfo conversion, and clear errors for bad input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "flexstereo/common/camera.hpp"
#include "flexstereo/core/convert.hpp"

namespace fs = std::filesystem;
using namespace flexstereo;

namespace {

ConfigNode camera_node(const std::string& extra) {
  const std::string text =
      "camera_model: pinhole\nresolution: [1392, 512]\nintrinsics: [984.2439, 980.8141, 690.0, 233.1966]\n" + extra;
  return ConfigNode::load_string(text, "cam.yaml");
}

template <typename E, typename F>
std::string error_of(F f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "";
}

PinholeCamera kitti_cam0() {
  PinholeCamera c;
  c.width = 1392;
  c.height = 512;
  c.fx = 984.2439;
  c.fy = 980.8141;
  c.cx = 690.0;
  c.cy = 233.1966;
  c.distortion_model = DistortionModel::kRadTan;
  c.distortion = {-0.3728755, 0.2037299, 0.002219027, 0.001383707, -0.07233722};
  return c;
}

}  // namespace

TEST(DistortionModel, NamesRoundTripAndAliases) {
  for (auto m : {DistortionModel::kNone, DistortionModel::kRadTan, DistortionModel::kEquidistant}) {
    EXPECT_EQ(distortion_model_from_string(to_string(m)), m);
  }
  EXPECT_EQ(distortion_model_from_string("plumb_bob"), DistortionModel::kRadTan);
  EXPECT_EQ(distortion_model_from_string("radial-tangential"), DistortionModel::kRadTan);
  EXPECT_EQ(distortion_model_from_string("fisheye"), DistortionModel::kEquidistant);
  EXPECT_EQ(distortion_model_from_string(""), DistortionModel::kNone);
  const std::string e = error_of<ConfigError>([] { distortion_model_from_string("rational_polynomial"); });
  EXPECT_NE(e.find("rational_polynomial"), std::string::npos) << e;
}

TEST(PinholeCameraDistortion, ReadsRadtanFiveAndFour) {
  const auto c5 = PinholeCamera::from_config(
      camera_node("distortion_model: plumb_bob\ndistortion_coefficients: [-0.37, 0.20, 0.0022, 0.0014, -0.072]\n"));
  EXPECT_EQ(c5.distortion_model, DistortionModel::kRadTan);
  ASSERT_EQ(c5.distortion.size(), 5u);
  EXPECT_DOUBLE_EQ(c5.distortion[4], -0.072);
  EXPECT_TRUE(c5.has_distortion());
  const auto c4 =
      PinholeCamera::from_config(camera_node("distortion_model: radtan\ndistortion_coefficients: [-0.3, 0.1, 0, 0]\n"));
  EXPECT_EQ(c4.distortion.size(), 4u);
  // No model key but coefficients given: radtan (the EuRoC/older flexstereo layout).
  const auto c_nokey = PinholeCamera::from_config(camera_node("distortion_coefficients: [-0.3, 0.1, 0, 0]\n"));
  EXPECT_EQ(c_nokey.distortion_model, DistortionModel::kRadTan);
}

TEST(PinholeCameraDistortion, ReadsEquidistantAndNone) {
  const auto ce = PinholeCamera::from_config(
      camera_node("distortion_model: equidistant\ndistortion_coefficients: [0.01, -0.002, 0.0003, -0.00004]\n"));
  EXPECT_EQ(ce.distortion_model, DistortionModel::kEquidistant);
  EXPECT_TRUE(ce.has_distortion());
  // All-zero coefficients as the simulator writes them: no distortion.
  const auto cz = PinholeCamera::from_config(camera_node("distortion_coefficients: [0, 0, 0, 0]\n"));
  EXPECT_EQ(cz.distortion_model, DistortionModel::kNone);
  EXPECT_FALSE(cz.has_distortion());
  const auto cn = PinholeCamera::from_config(camera_node(""));
  EXPECT_FALSE(cn.has_distortion());
}

TEST(PinholeCameraDistortion, BadInputNamesTheProblem) {
  auto err = [](const std::string& extra) {
    return error_of<ConfigError>([&] { PinholeCamera::from_config(camera_node(extra)); });
  };
  std::string e = err("distortion_model: radtan\ndistortion_coefficients: [0.1, 0.2, 0.3]\n");
  EXPECT_NE(e.find("radtan"), std::string::npos) << e;
  EXPECT_NE(e.find("got 3"), std::string::npos) << e;
  EXPECT_NE(e.find("cam.yaml"), std::string::npos) << e;
  e = err("distortion_model: equidistant\ndistortion_coefficients: [0.1, 0.2, 0.3, 0.4, 0.5]\n");
  EXPECT_NE(e.find("equidistant"), std::string::npos) << e;
  EXPECT_NE(e.find("got 5"), std::string::npos) << e;
  e = err("distortion_model: omni\ndistortion_coefficients: [0.1, 0.2, 0.3, 0.4]\n");
  EXPECT_NE(e.find("'omni'"), std::string::npos) << e;
  e = err("distortion_model: none\ndistortion_coefficients: [0.1, 0, 0, 0]\n");
  EXPECT_NE(e.find("none"), std::string::npos) << e;
  e = err("distortion_model: radtan\ndistortion_coefficients: [.nan, 0, 0, 0]\n");
  EXPECT_NE(e.find("finite"), std::string::npos) << e;
}

TEST(PinholeCameraDistortion, SensorYamlRoundTrip) {
  StereoRig rig = StereoRig::paper_default();
  rig.cam1 = kitti_cam0();
  rig.cam2.distortion_model = DistortionModel::kEquidistant;
  rig.cam2.distortion = {0.01, -0.002, 0.0003, -0.00004};
  const fs::path p = fs::temp_directory_path() / ("flexstereo_distortion_" + std::to_string(::getpid()) + ".yaml");
  rig.save(p.string());
  const StereoRig back = StereoRig::load(p.string());
  fs::remove(p);
  EXPECT_EQ(back.cam1.distortion_model, DistortionModel::kRadTan);
  EXPECT_EQ(back.cam1.distortion, rig.cam1.distortion);
  EXPECT_EQ(back.cam2.distortion_model, DistortionModel::kEquidistant);
  EXPECT_EQ(back.cam2.distortion, rig.cam2.distortion);
}

TEST(CameraInfoDistortion, RoundTripsBothModels) {
  const PinholeCamera rad = kitti_cam0();
  auto m = core::to_camera_info_msg(rad, 5, "c1");
  EXPECT_EQ(m.distortion_model(), "plumb_bob");
  auto back = core::from_camera_info_msg(m);
  EXPECT_EQ(back.distortion_model, DistortionModel::kRadTan);
  EXPECT_EQ(back.distortion, rad.distortion);
  EXPECT_DOUBLE_EQ(back.fx, rad.fx);

  PinholeCamera fish = rad;
  fish.distortion_model = DistortionModel::kEquidistant;
  fish.distortion = {0.01, -0.002, 0.0003, -0.00004};
  m = core::to_camera_info_msg(fish, 5, "c1");
  EXPECT_EQ(m.distortion_model(), "equidistant");
  back = core::from_camera_info_msg(m);
  EXPECT_EQ(back.distortion_model, DistortionModel::kEquidistant);
  EXPECT_EQ(back.distortion, fish.distortion);

  // Four plumb_bob coefficients are accepted; an undistorted camera goes out as plumb_bob zeros and
  // comes back as no distortion.
  m.distortion_model("plumb_bob");
  m.d({-0.3, 0.1, 0.001, 0.002});
  EXPECT_EQ(core::from_camera_info_msg(m).distortion.size(), 4u);
  m = core::to_camera_info_msg(PinholeCamera{}, 5, "c1");
  EXPECT_EQ(m.d().size(), 5u);
  EXPECT_FALSE(core::from_camera_info_msg(m).has_distortion());
  m.distortion_model("");
  EXPECT_FALSE(core::from_camera_info_msg(m).has_distortion());
}

TEST(CameraInfoDistortion, BadInputNamesTheProblem) {
  auto m = core::to_camera_info_msg(kitti_cam0(), 5, "c1");
  auto err = [&] { return error_of<std::invalid_argument>([&] { core::from_camera_info_msg(m); }); };
  m.distortion_model("rational_polynomial");
  m.d({0.1, 0.2, 0, 0, 0.1, 0.2, 0.3, 0.4});
  EXPECT_NE(err().find("rational_polynomial"), std::string::npos) << err();
  m.distortion_model("plumb_bob");
  m.d({0.1, 0.2, 0.0});
  EXPECT_NE(err().find("got 3"), std::string::npos) << err();
  m.distortion_model("equidistant");
  m.d({0.1, 0.2, 0.0, 0.1, 0.3});
  EXPECT_NE(err().find("equidistant"), std::string::npos) << err();
  m.distortion_model("none");
  m.d({0.1, 0, 0, 0, 0});
  EXPECT_NE(err().find("none"), std::string::npos) << err();
}
