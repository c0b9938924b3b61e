flexstereo_add_gtest(test_filter_core SOURCES test_ekf_core.cpp DEPS flexstereo_filter TIMEOUT 60 LABELS filter)
flexstereo_add_gtest(test_relative_ekf SOURCES test_relative_ekf.cpp DEPS flexstereo_filter flexstereo_calib
  TIMEOUT 120 LABELS filter)
flexstereo_add_benchmark(bench_ekf SOURCES bench_ekf.cpp DEPS flexstereo_filter)
# On the simulator's flight, once flexstereo_sim exists.
if(TARGET flexstereo_sim)
  flexstereo_add_gtest(test_filter_sim SOURCES test_filter_sim.cpp DEPS flexstereo_filter flexstereo_calib flexstereo_sim
    TIMEOUT 120 LABELS filter)
endif()
