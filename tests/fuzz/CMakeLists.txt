# libFuzzer targets (scripts/test-fuzz.sh): -DFLEXSTEREO_FUZZ=ON with clang builds the tree with ASan +
# UBSan, the code that reads fuzzed input with coverage (top-level CMakeLists.txt), and these targets
# with libFuzzer's main.
if(NOT FLEXSTEREO_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FLEXSTEREO_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
endif()

function(flexstereo_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

flexstereo_add_fuzzer(fuzz_config DEPS flexstereo_filter flexstereo_vision flexstereo_depth flexstereo_sim flexstereo_core)
flexstereo_add_fuzzer(fuzz_dataset DEPS flexstereo_dataset)
flexstereo_add_fuzzer(fuzz_cdr DEPS flexstereo_core flexstereo_filter)
flexstereo_add_fuzzer(fuzz_qos DEPS flexstereo_core)
flexstereo_add_fuzzer(fuzz_mcap DEPS flexstereo_record)

# Regenerates the committed seed corpus: fuzz_seeds <source dir> <source dir>/tests/fuzz/corpus
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE flexstereo_core flexstereo_dataset flexstereo_record flexstereo_imageio)
