# flexstereo_common: conventions shared by every stage (geometry, cameras, the wing prior, config access).
flexstereo_add_library(flexstereo_common
  SOURCES src/geometry.cpp src/config.cpp src/camera.cpp src/baseline_prior.cpp src/wing_terms.cpp src/data_dir.cpp src/stats.cpp src/measurements.cpp
    src/stamped_history.cpp
  DEPS Eigen3::Eigen yaml-cpp)
# The last place find_data() looks: the tree this binary was built from (build-tree runs and tests).
target_compile_definitions(flexstereo_common PRIVATE FLEXSTEREO_BUILD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
