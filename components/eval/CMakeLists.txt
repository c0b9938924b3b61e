# flexstereo_eval: the paper's evaluation (metrics, depth maps, report) and the offline runner. docs/evaluation.md
flexstereo_add_library(flexstereo_eval
  SOURCES src/metrics.cpp src/evaluate.cpp src/report.cpp src/runner.cpp src/summary.cpp
  DEPS flexstereo_common flexstereo_dataset flexstereo_depth flexstereo_sim flexstereo_vision flexstereo_filter
       flexstereo_calib nlohmann_json::nlohmann_json ${OpenCV_LIBS})
