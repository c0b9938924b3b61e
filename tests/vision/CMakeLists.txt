# Vision stage tests: unit checks, synthetic rendered scenes, Middlebury, simulator frames.
add_library(flexstereo_vision_testscene STATIC synthetic_scene.cpp)
target_link_libraries(flexstereo_vision_testscene PUBLIC flexstereo_common opencv_core opencv_imgproc)

flexstereo_add_gtest(test_vision
  SOURCES test_units.cpp test_synthetic.cpp
  DEPS flexstereo_vision flexstereo_vision_testscene
  TIMEOUT 120 LABELS vision)
