# Vision stage tests: unit checks, synthetic rendered scenes, Middlebury, simulator frames.
add_library(flexstereo_vision_testscene STATIC synthetic_scene.cpp)
target_link_libraries(flexstereo_vision_testscene PUBLIC flexstereo_common opencv_core opencv_imgproc)

flexstereo_add_gtest(test_vision
  SOURCES test_units.cpp test_synthetic.cpp test_middlebury.cpp
  DEPS flexstereo_vision flexstereo_vision_testscene
  TIMEOUT 120 LABELS vision)

flexstereo_add_benchmark(bench_vision
  SOURCES bench_vision.cpp
  DEPS flexstereo_vision flexstereo_vision_testscene)

# On the simulator's rendered frames (separate binary: only built when flexstereo_sim exists).
if(TARGET flexstereo_sim)
  flexstereo_add_gtest(test_vision_sim
    SOURCES test_sim_frames.cpp
    DEPS flexstereo_vision flexstereo_sim
    TIMEOUT 300 LABELS vision)
endif()
