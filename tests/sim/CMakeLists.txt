# Simulator tests. tests/CMakeLists.txt has no 'dataset' entry: the dataset tests are added from here.
if(NOT TARGET test_dataset)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../dataset ${CMAKE_CURRENT_BINARY_DIR}/../dataset)
endif()

flexstereo_add_gtest(test_sim_kinematics SOURCES test_kinematics.cpp DEPS flexstereo_sim TIMEOUT 120 LABELS sim)
flexstereo_add_gtest(test_sim_render SOURCES test_render.cpp
  DEPS flexstereo_sim opencv_features2d opencv_imgproc TIMEOUT 120 LABELS sim)
flexstereo_add_gtest(test_sim_io SOURCES test_sim_io.cpp DEPS flexstereo_sim flexstereo_dataset TIMEOUT 120 LABELS sim)
flexstereo_add_benchmark(bench_render SOURCES bench_render.cpp DEPS flexstereo_sim)

# Stand-alone `sim` subcommand for benchmarking this stage without the product CLI.
add_executable(sim_cli_driver sim_cli_driver.cpp)
target_link_libraries(sim_cli_driver PRIVATE flexstereo_sim)
