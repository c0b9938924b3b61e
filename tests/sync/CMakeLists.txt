flexstereo_add_gtest(test_sync SOURCES test_pairing.cpp test_encoding.cpp DEPS flexstereo_sync
  TIMEOUT 60 LABELS sync)

# Real ROS 2 camera traffic: a Cyclone DDS camera driver (idlc types of tests/interop) into
# `flexstereo launch bringup/ros_camera.yaml`, down to depth.
if(TARGET interop_cyclone_types)
  find_package(CycloneDDS REQUIRED)  # imported targets are directory-scoped: find it here too
  add_executable(sync_cyclone_camera cyclone_camera.c)
  target_link_libraries(sync_cyclone_camera PRIVATE interop_cyclone_types CycloneDDS::ddsc)
  target_compile_options(sync_cyclone_camera PRIVATE -Wno-pedantic)  # idlc output is not ours
  add_executable(test_sync_ros_camera test_sync_ros_camera.cpp)
  target_link_libraries(test_sync_ros_camera PRIVATE flexstereo_core flexstereo_dataset flexstereo_depth
                        flexstereo_test_support msgs_test_support GTest::gtest GTest::gtest_main)
  target_include_directories(test_sync_ros_camera PRIVATE ${PROJECT_SOURCE_DIR}/tests/msgs)
  target_compile_definitions(test_sync_ros_camera PRIVATE FLEXSTEREO_BIN="$<TARGET_FILE:flexstereo>"
    FLEXSTEREO_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CYCLONE_CAMERA_PATH="$<TARGET_FILE:sync_cyclone_camera>"
    SYNC_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(test_sync_ros_camera flexstereo sync_cyclone_camera)
  add_test(NAME sync_ros_camera COMMAND test_sync_ros_camera)
  set_tests_properties(sync_ros_camera PROPERTIES TIMEOUT 120 LABELS "sync;dds;interop;realtime")
endif()
