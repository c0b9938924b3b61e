# End-to-end tests: the real `flexstereo` executable, real DDS between processes, a short simulated flight.
flexstereo_add_gtest(integration_tests
  SOURCES test_pipeline.cpp
  DEPS flexstereo_core flexstereo_dataset flexstereo_test_support nlohmann_json::nlohmann_json
  TIMEOUT 600
  LABELS integration
  REALTIME "Pipeline.ComponentsOverDdsProduceDepthAndAccurateEstimates:Pipeline.EurocRecordingOfAOneImuRigRunsThroughTheComponents:LiveSim.*")
target_compile_definitions(integration_tests PRIVATE FLEXSTEREO_BIN="$<TARGET_FILE:flexstereo>")
add_dependencies(integration_tests flexstereo)

# The end-to-end latency tracer of scripts/bench-pipeline.sh and scripts/soak.sh (a tool, not a test).
add_executable(pipeline_trace pipeline_trace.cpp)
target_link_libraries(pipeline_trace PRIVATE flexstereo_core CLI11::CLI11)
target_compile_definitions(pipeline_trace PRIVATE FLEXSTEREO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
