# flexstereo_common: conventions shared by every stage (geometry, cameras, the wing prior, config access).
flexstereo_add_library(flexstereo_common
  SOURCES src/geometry.cpp src/config.cpp src/camera.cpp src/baseline_prior.cpp
  DEPS Eigen3::Eigen yaml-cpp)
