# flexstereo_monitor: statistics with known inputs; `flexstereo monitor --json` against a live source.
flexstereo_add_gtest(test_monitor
  SOURCES test_monitor_stats.cpp
  DEPS flexstereo_monitor flexstereo_msgs nlohmann_json::nlohmann_json
  TIMEOUT 60)

if(TARGET flexstereo)
  flexstereo_add_gtest(test_monitor_cli
    SOURCES test_monitor_cli.cpp
    DEPS flexstereo_core flexstereo_test_support nlohmann_json::nlohmann_json
    TIMEOUT 60)
  target_compile_definitions(test_monitor_cli PRIVATE FLEXSTEREO_BIN="$<TARGET_FILE:flexstereo>")
  add_dependencies(test_monitor_cli flexstereo)
endif()
