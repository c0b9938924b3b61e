flexstereo_add_gtest(test_depth SOURCES test_stereo_depth.cpp test_middlebury.cpp test_distorted_depth.cpp DEPS flexstereo_depth
  TIMEOUT 120 LABELS depth)
flexstereo_add_benchmark(bench_depth SOURCES bench_depth.cpp DEPS flexstereo_depth)
flexstereo_add_gtest(test_realdata SOURCES test_realdata.cpp DEPS flexstereo_depth TIMEOUT 300 LABELS "depth;realdata;slow")
flexstereo_add_benchmark(bench_realdata SOURCES bench_realdata.cpp DEPS flexstereo_depth_app)
flexstereo_add_gtest(test_estimate_matcher SOURCES test_estimate_matcher.cpp DEPS flexstereo_depth TIMEOUT 60 LABELS depth)
