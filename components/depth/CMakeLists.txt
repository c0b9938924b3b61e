# flexstereo_depth: depth of the left camera from a flexing stereo pair (OpenCV, no DDS). docs/depth.md
flexstereo_add_library(flexstereo_depth
  SOURCES src/options.cpp src/stereo_depth.cpp src/middlebury.cpp src/realdata.cpp src/lidar_disparity.cpp
    src/estimate_matcher.cpp
  DEPS flexstereo_common flexstereo_dataset flexstereo_imageio ${OpenCV_LIBS} opencv_video spdlog::spdlog)
target_link_libraries(flexstereo_depth PUBLIC nlohmann_json::nlohmann_json)
# post_filter wls needs OpenCV contrib's ximgproc (libopencv-contrib-dev); without it that mode is refused
# with a clear error and everything else builds (the container's build stage installs no contrib).
if(TARGET opencv_ximgproc)
  target_link_libraries(flexstereo_depth PRIVATE opencv_ximgproc)
  target_compile_definitions(flexstereo_depth PRIVATE FLEXSTEREO_HAVE_XIMGPROC=1)
else()
  message(STATUS "flexstereo_depth: OpenCV ximgproc not found, post_filter wls disabled")
endif()
add_subdirectory(app)
