# flexstereo_monitor: statistics and rendering of `flexstereo monitor`, the verdict of `flexstereo health` (no DDS). docs/monitor.md
flexstereo_add_library(flexstereo_monitor
  SOURCES src/stats.cpp src/render.cpp src/health.cpp
  DEPS flexstereo_common nlohmann_json::nlohmann_json)
