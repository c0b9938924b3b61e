cmake_minimum_required(VERSION 3.25)
project(flexstereo VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the estimator and the depth stage are benchmarked and flown in Release.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FLEXSTEREO_BUILD_TESTS "Build unit and integration tests" ON)
option(FLEXSTEREO_BUILD_BENCHMARKS "Build Google Benchmark programs" ON)
# Sanitizers for every target, e.g. -DFLEXSTEREO_SANITIZE=address,undefined (ON means that pair);
# FLEXSTEREO_FUZZ adds the libFuzzer targets of tests/fuzz (clang only) and implies ASan + UBSan.
set(FLEXSTEREO_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list (empty: none)")
option(FLEXSTEREO_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)
if(FLEXSTEREO_SANITIZE STREQUAL "ON" OR (FLEXSTEREO_FUZZ AND NOT FLEXSTEREO_SANITIZE))
  set(FLEXSTEREO_SANITIZE address,undefined)
endif()

# No -march=native / AVX anywhere: Debian's OpenGV is built without it and crashes when our Eigen objects
# use 32-byte alignment (the two builds then disagree on fixed-size Eigen layouts). SSE2 (x86-64 baseline) is what every target gets.
add_compile_options(-Wall -Wextra -Wpedantic -Wno-unused-parameter)
if(CMAKE_UNITY_BUILD AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # A unity source #includes each .cpp, so GCC takes a test fixture in an anonymous namespace for one
  # declared in a header and warns that the TEST_F class derived from it has internal linkage.
  add_compile_options(-Wno-subobject-linkage)
endif()
if(FLEXSTEREO_SANITIZE)
  # Any report aborts the process, so a test or a fuzz run fails on it instead of logging and going on.
  add_compile_options(-fsanitize=${FLEXSTEREO_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${FLEXSTEREO_SANITIZE})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d features2d)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(opengv REQUIRED)
find_package(Threads REQUIRED)

if(FLEXSTEREO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(FLEXSTEREO_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Where tests find shared data (../shared next to the checkout, as laid out for CI).
set(FLEXSTEREO_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared" CACHE PATH "shared/ folder with test data")

include(FlexstereoHelpers)

add_subdirectory(idl)
add_subdirectory(components)
if(FLEXSTEREO_FUZZ)
  # libFuzzer's coverage only where fuzzed input is read: the parsing libraries whole, the stages' option
  # loaders and the filter's input gating. On the renderer and the estimators it made every sanitized
  # test that renders 3x slower (a 0.5 s flight: 48 s CPU against 15 s) and guided no fuzzing.
  # Only the fuzz targets link libFuzzer's main (tests/fuzz).
  foreach(t flexstereo_common flexstereo_imageio flexstereo_dataset flexstereo_core flexstereo_record flexstereo_msgs)
    target_compile_options(${t} PRIVATE -fsanitize=fuzzer-no-link)
  endforeach()
  foreach(f depth/src/options.cpp sim/src/options.cpp vision/src/options.cpp filter/src/options.cpp
            filter/src/relative_ekf_gating.cpp)
    get_filename_component(dir_ components/${f} DIRECTORY)
    get_filename_component(dir_ ${dir_} DIRECTORY)
    set_source_files_properties(components/${f} DIRECTORY ${dir_} PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
  endforeach()
endif()
if(FLEXSTEREO_BUILD_TESTS)
  add_subdirectory(tests)
endif()
