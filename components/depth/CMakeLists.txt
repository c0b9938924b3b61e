# flexstereo_depth: depth of the left camera from a flexing stereo pair (OpenCV, no DDS). docs/depth.md
flexstereo_add_library(flexstereo_depth
  SOURCES src/options.cpp src/stereo_depth.cpp src/middlebury.cpp src/realdata.cpp src/lidar_disparity.cpp
    src/estimate_matcher.cpp
  DEPS flexstereo_common flexstereo_dataset flexstereo_imageio ${OpenCV_LIBS} opencv_video opencv_ximgproc spdlog::spdlog)
target_link_libraries(flexstereo_depth PUBLIC nlohmann_json::nlohmann_json)
add_subdirectory(app)
