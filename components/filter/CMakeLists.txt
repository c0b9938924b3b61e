# flexstereo_filter: the relative EKF (paper: "State Vector" ... "State Prediction"), see docs/filter.md.
flexstereo_add_library(flexstereo_filter
  SOURCES src/ekf_core.cpp src/frames.cpp src/options.cpp src/run.cpp
          src/relative_ekf.cpp src/relative_ekf_gating.cpp src/relative_ekf_updates.cpp
          src/relative_ekf_replay.cpp src/relative_ekf_health.cpp
  DEPS flexstereo_common)
