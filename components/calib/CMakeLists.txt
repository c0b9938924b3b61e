# flexstereo_calib: the wing model (paper: "Establishing a Wing Model"), the Kalibr importer and the
# `flexstereo calib` command.
flexstereo_add_library(flexstereo_calib
  SOURCES src/wing_model.cpp src/kalibr.cpp
  DEPS flexstereo_common flexstereo_dataset)
add_subdirectory(app)
