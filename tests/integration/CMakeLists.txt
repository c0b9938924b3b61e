# End-to-end tests: the real `flexstereo` executable, real DDS between processes, a short simulated flight.
flexstereo_add_gtest(integration_tests
  SOURCES test_pipeline.cpp
  DEPS flexstereo_core flexstereo_dataset
  TIMEOUT 600
  LABELS integration)
target_compile_definitions(integration_tests PRIVATE FLEXSTEREO_BIN="$<TARGET_FILE:flexstereo>")
add_dependencies(integration_tests flexstereo)
