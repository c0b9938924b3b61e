# Vision stage tests: unit checks, synthetic rendered scenes, Middlebury, simulator frames.
add_library(flexstereo_vision_testscene STATIC synthetic_scene.cpp)
target_link_libraries(flexstereo_vision_testscene PUBLIC flexstereo_common opencv_core opencv_imgproc)

flexstereo_add_gtest(test_vision
  SOURCES test_units.cpp test_day_prior.cpp test_synthetic.cpp test_middlebury.cpp test_distortion.cpp
  DEPS flexstereo_vision_app flexstereo_vision_testscene
  TIMEOUT 120 LABELS vision)

# Accuracy against the truth beside a textbook OpenCV pipeline (simulated flights, real rigs).
if(TARGET flexstereo_sim)
  add_library(flexstereo_vision_eval STATIC vision_eval.cpp real_pairs.cpp real_lidar.cpp)
  target_link_libraries(flexstereo_vision_eval PUBLIC flexstereo_vision flexstereo_sim flexstereo_calib flexstereo_depth yaml-cpp
                        opencv_features2d opencv_calib3d flexstereo_imageio)
  target_compile_definitions(flexstereo_vision_eval PRIVATE FLEXSTEREO_SHARED_DIR="${FLEXSTEREO_SHARED_DIR}")
  flexstereo_add_benchmark(bench_vision
    SOURCES bench_vision.cpp
    DEPS flexstereo_vision flexstereo_vision_testscene flexstereo_vision_eval)
endif()

# On the simulator's rendered frames and the real rigs (separate binary: only built when flexstereo_sim exists).
if(TARGET flexstereo_sim)
  flexstereo_add_gtest(test_vision_sim
    SOURCES test_sim_frames.cpp test_accuracy.cpp
    DEPS flexstereo_vision flexstereo_sim flexstereo_vision_eval
    TIMEOUT 300 LABELS vision)
endif()
