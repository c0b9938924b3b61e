# flexstereo_add_library(NAME SOURCES ... DEPS ...): a stage library with include/ as public headers.
function(flexstereo_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
endfunction()

# flexstereo_add_gtest(NAME SOURCES ... DEPS ... [LABELS ...] [REALTIME gtest-filter]): one GoogleTest
# executable registered with ctest. Tests run from the build tree; FLEXSTEREO_SHARED_DIR and
# FLEXSTEREO_SOURCE_DIR are compiled in. The tests REALTIME matches (e.g. "Pipeline.Live*:Sim.*") also get
# the label `realtime`: they assert that stages keep up with a real-time stream, which a sanitized build
# (2-5x slower) cannot, so the sanitize suite leaves them out.
function(flexstereo_add_gtest name)
  cmake_parse_arguments(ARG "" "TIMEOUT;REALTIME" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    FLEXSTEREO_SHARED_DIR="${FLEXSTEREO_SHARED_DIR}"
    FLEXSTEREO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  # PROPERTIES reach set_tests_properties() as a flat list, so a label list would keep only its first
  # label (escaping the ';' does not survive GoogleTest's script). Several labels become ONE label
  # "depth:realdata:slow"; ctest's -L / -LE take regular expressions, so -L slow still matches it.
  string(REPLACE ";" ":" labels "${ARG_LABELS}")
  if(ARG_REALTIME)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "${ARG_REALTIME}"
      PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${labels}:realtime")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${ARG_REALTIME}"
      PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${labels}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
      PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${labels}")
  endif()
endfunction()

# flexstereo_add_benchmark(NAME SOURCES ... DEPS ...): a Google Benchmark program (not a test).
function(flexstereo_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  if(FLEXSTEREO_BUILD_BENCHMARKS)
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark)
    target_compile_definitions(${name} PRIVATE
      FLEXSTEREO_SHARED_DIR="${FLEXSTEREO_SHARED_DIR}" FLEXSTEREO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endfunction()
