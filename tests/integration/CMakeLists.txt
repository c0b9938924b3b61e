# End-to-end tests: the real `flexstereo` executable, real DDS between processes, a short simulated flight.
flexstereo_add_gtest(integration_tests
  SOURCES test_pipeline.cpp
  DEPS flexstereo_core flexstereo_dataset flexstereo_test_support nlohmann_json::nlohmann_json
  TIMEOUT 600
  LABELS integration
  REALTIME "Pipeline.ComponentsOverDdsProduceDepthAndAccurateEstimates:Pipeline.EurocRecordingOfAOneImuRigRunsThroughTheComponents:LiveSim.*")
target_compile_definitions(integration_tests PRIVATE FLEXSTEREO_BIN="$<TARGET_FILE:flexstereo>")
add_dependencies(integration_tests flexstereo)

# Live parameters of the real depth and vision components over DDS (in-process, seconds).
flexstereo_add_gtest(live_parameters_tests
  SOURCES test_live_parameters.cpp
  DEPS flexstereo_depth_components flexstereo_vision_components flexstereo_core flexstereo_test_support
  TIMEOUT 60
  LABELS integration)
target_compile_definitions(live_parameters_tests PRIVATE FLEXSTEREO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The end-to-end latency tracer of scripts/bench-pipeline.sh and scripts/soak.sh (a tool, not a test).
add_executable(pipeline_trace pipeline_trace.cpp)
target_link_libraries(pipeline_trace PRIVATE flexstereo_core CLI11::CLI11)
target_compile_definitions(pipeline_trace PRIVATE FLEXSTEREO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
