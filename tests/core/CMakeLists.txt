flexstereo_add_gtest(core_tests
  SOURCES test_topic_names.cpp test_executor.cpp test_runtime.cpp test_launch.cpp test_service.cpp test_lockstep.cpp
  DEPS flexstereo_core flexstereo_test_support
  LABELS core)
flexstereo_add_benchmark(bench_transport SOURCES bench_transport.cpp DEPS flexstereo_core CLI11::CLI11)
