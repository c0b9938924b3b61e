# flexstereo_dataset: EuRoC/ASL-layout dataset reader and writer, real stereo readers (KITTI raw, BoofCV)
# (docs/dataset.md, docs/real-data.md).
flexstereo_add_library(flexstereo_dataset
  SOURCES src/dataset.cpp src/csv.cpp src/real_stereo.cpp
  DEPS flexstereo_common flexstereo_imageio opencv_core spdlog::spdlog)
