flexstereo_add_gtest(test_depth SOURCES test_stereo_depth.cpp test_middlebury.cpp DEPS flexstereo_depth
  TIMEOUT 120 LABELS depth)
flexstereo_add_benchmark(bench_depth SOURCES bench_depth.cpp DEPS flexstereo_depth)
