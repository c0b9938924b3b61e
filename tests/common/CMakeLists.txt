# Header-only helpers shared by test folders: node_package.hpp runs the Node.js reference clients,
# dds_participant.hpp gives a test process its participant on a domain of its own.
add_library(flexstereo_test_support INTERFACE)
target_include_directories(flexstereo_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

flexstereo_add_gtest(test_camera_distortion SOURCES test_camera_distortion.cpp DEPS flexstereo_core TIMEOUT 60
  LABELS common)
flexstereo_add_gtest(test_data_dir SOURCES test_data_dir.cpp DEPS flexstereo_common TIMEOUT 60 LABELS common)
flexstereo_add_gtest(test_stamped_history SOURCES test_stamped_history.cpp DEPS flexstereo_common TIMEOUT 60
  LABELS common)
flexstereo_add_gtest(test_status_codes SOURCES test_status_codes.cpp DEPS flexstereo_common TIMEOUT 60 LABELS common)
