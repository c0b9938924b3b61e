flexstereo_add_gtest(test_filter_core SOURCES test_ekf_core.cpp test_frames.cpp DEPS flexstereo_filter TIMEOUT 60 LABELS filter)
flexstereo_add_gtest(test_relative_ekf SOURCES test_relative_ekf.cpp DEPS flexstereo_filter flexstereo_calib
  TIMEOUT 120 LABELS filter)
flexstereo_add_benchmark(bench_ekf SOURCES bench_ekf.cpp DEPS flexstereo_filter)
# The filter on simulated flights (no rendering), once flexstereo_sim exists: test_filter_sim and the
# filter_study tool (parameter studies on tuning seeds, docs/filter.md).
if(TARGET flexstereo_sim)
  add_library(flexstereo_filter_study STATIC sim_study.cpp)
  target_link_libraries(flexstereo_filter_study PUBLIC flexstereo_filter flexstereo_calib flexstereo_sim)
  flexstereo_add_gtest(test_filter_sim SOURCES test_filter_sim.cpp DEPS flexstereo_filter_study
    TIMEOUT 120 LABELS filter)
  add_executable(filter_study filter_study.cpp)
  target_link_libraries(filter_study PRIVATE flexstereo_filter_study CLI11::CLI11)
endif()
