# flexstereo_depth: depth of the left camera from a flexing stereo pair (OpenCV, no DDS). docs/depth.md
flexstereo_add_library(flexstereo_depth
  SOURCES src/options.cpp src/stereo_depth.cpp src/middlebury.cpp src/realdata.cpp src/lidar_disparity.cpp
    src/estimate_matcher.cpp src/wls_loader.cpp src/warm_up.cpp src/rectify_map.cpp
  DEPS flexstereo_common flexstereo_dataset flexstereo_imageio ${OpenCV_LIBS} opencv_video spdlog::spdlog)
target_link_libraries(flexstereo_depth PUBLIC nlohmann_json::nlohmann_json)
target_link_libraries(flexstereo_depth PRIVATE ${CMAKE_DL_LIBS})
# Per-pixel float loops (the depth lookup rebuilt with every map) vectorise only when GCC may assume no
# floating-point traps; nothing here reads FP exception flags (clang's default already).
target_compile_options(flexstereo_depth PRIVATE $<$<CXX_COMPILER_ID:GNU>:-fno-trapping-math>)
# post_filter wls runs OpenCV contrib's ximgproc in a plugin loaded on first use (src/wls_plugin.hpp):
# linked into the binary, ximgproc's imgcodecs would pull GDAL & co into every install and image.
# Installed to lib/flexstereo beside bin/; without contrib the mode is refused with the reason.
if(TARGET opencv_ximgproc)
  add_library(flexstereo_depth_wls MODULE src/wls_plugin.cpp)
  target_link_libraries(flexstereo_depth_wls PRIVATE opencv_ximgproc opencv_calib3d opencv_core)
  set_target_properties(flexstereo_depth_wls PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/flexstereo)
  target_compile_definitions(flexstereo_depth PRIVATE
    FLEXSTEREO_WLS_PLUGIN_BUILD_PATH="$<TARGET_FILE:flexstereo_depth_wls>")
  add_dependencies(flexstereo_depth flexstereo_depth_wls)
  install(TARGETS flexstereo_depth_wls LIBRARY DESTINATION lib/flexstereo)
else()
  message(STATUS "flexstereo_depth: OpenCV ximgproc not found, post_filter wls unavailable")
endif()
add_subdirectory(app)
