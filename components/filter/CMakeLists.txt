# flexstereo_filter: the relative EKF (paper: "State Vector" ... "State Prediction"), see docs/filter.md.
flexstereo_add_library(flexstereo_filter
  SOURCES src/ekf_core.cpp src/frames.cpp src/options.cpp src/relative_ekf.cpp src/run.cpp
  DEPS flexstereo_common)
