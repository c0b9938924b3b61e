# flexstereo_vision: stereo-pair relative pose (features, 5-point RANSAC, refinement, covariance) fused
# with the baseline prior (docs/vision.md).
flexstereo_add_library(flexstereo_vision
  SOURCES src/options.cpp src/features.cpp src/relative_pose.cpp src/fusion.cpp src/guided_matching.cpp src/undistort.cpp
          src/day_prior.cpp src/vision.cpp src/derotation.cpp
  DEPS flexstereo_common flexstereo_dataset opengv opencv_core opencv_imgproc opencv_features2d opencv_calib3d opencv_video
       opencv_flann flexstereo_imageio spdlog::spdlog nlohmann_json::nlohmann_json)
add_subdirectory(app)
