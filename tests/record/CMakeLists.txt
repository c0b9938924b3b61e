# MCAP writer/reader: round trip per compression, truncation recovery, CRC errors, the streaming reader
# (overlapping chunks, summary-less files, messages outside chunks, bounded memory), rosbag2's metadata
# record, and @mcap/core (Node.js) reading our files. The JS test copies js/ to the build tree and runs npm install there at test time.
flexstereo_add_gtest(test_record
  SOURCES test_mcap.cpp test_mcap_stream.cpp test_mcap_js.cpp
  DEPS flexstereo_record_app flexstereo_test_support nlohmann_json::nlohmann_json
  TIMEOUT 240)
target_compile_definitions(test_record PRIVATE
  FLEXSTEREO_RECORD_JS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/js"
  FLEXSTEREO_RECORD_JS_WORK="${CMAKE_CURRENT_BINARY_DIR}/js")

# The DDS adapter (components/record/component), only when that folder is part of the build.
if(TARGET flexstereo_record_components)
  flexstereo_add_gtest(test_record_component
    SOURCES test_mcap_recorder.cpp test_mcap_player.cpp
    DEPS flexstereo_record_components flexstereo_test_support
    TIMEOUT 60)
endif()

# Streaming benchmark (scripts/bench-mcap.sh): writes a multi-GB recording, replays it, reports peak RSS.
if(TARGET flexstereo_core)
  flexstereo_add_benchmark(bench_mcap SOURCES bench_mcap.cpp DEPS flexstereo_record flexstereo_core opencv_imgproc CLI11::CLI11)
endif()
