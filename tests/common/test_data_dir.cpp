// find_data: the shipped files are found where the binary was installed or built, or under
// FLEXSTEREO_DATA_DIR; a missing one is an error naming where it was looked for, never a silent default.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "flexstereo/common/data_dir.hpp"

namespace fs = std::filesystem;

TEST(DataDir, FindsTheBuildTreesBringupAndHonoursTheEnvironment) {
  unsetenv("FLEXSTEREO_DATA_DIR");
  EXPECT_TRUE(fs::exists(flexstereo::find_data("bringup/params/eval.yaml")));

  const fs::path root = fs::path(::testing::TempDir()) / "flexstereo_data_dir";
  fs::create_directories(root / "bringup/params");
  std::ofstream(root / "bringup/params/eval.yaml") << "frames_step: 3\n";
  setenv("FLEXSTEREO_DATA_DIR", root.c_str(), 1);
  EXPECT_EQ(flexstereo::find_data("bringup/params/eval.yaml"), (root / "bringup/params/eval.yaml").string());
  try {
    flexstereo::find_data("bringup/params/vision.yaml");  // only the given root is searched
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bringup/params/vision.yaml"), std::string::npos) << msg;
    EXPECT_NE(msg.find(root.string()), std::string::npos) << msg;
  }
  unsetenv("FLEXSTEREO_DATA_DIR");
}
