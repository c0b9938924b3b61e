# Bad input over real DDS: the `flexstereo` executable runs the component, this test feeds it.
flexstereo_add_gtest(robustness_tests
  SOURCES test_bad_imu.cpp test_bad_pairs.cpp test_cli.cpp
  DEPS flexstereo_core flexstereo_test_support
  TIMEOUT 120
  LABELS robustness integration)
target_compile_definitions(robustness_tests PRIVATE FLEXSTEREO_BIN="$<TARGET_FILE:flexstereo>")
add_dependencies(robustness_tests flexstereo)
