# flexstereo_dataset: EuRoC/ASL-layout dataset reader and writer (docs/dataset.md).
flexstereo_add_library(flexstereo_dataset
  SOURCES src/dataset.cpp src/csv.cpp
  DEPS flexstereo_common opencv_core opencv_imgcodecs spdlog::spdlog)
