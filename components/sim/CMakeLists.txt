# flexstereo_sim: flexible-wing flight, IMUs, procedural scene + CPU stereo renderer, dataset export, CLI.
flexstereo_add_library(flexstereo_sim
  SOURCES src/options.cpp src/flight.cpp src/scene.cpp src/renderer.cpp src/simulator.cpp src/run.cpp
  DEPS flexstereo_common flexstereo_dataset opencv_core opencv_imgproc opencv_calib3d spdlog::spdlog Threads::Threads)
add_subdirectory(app)
