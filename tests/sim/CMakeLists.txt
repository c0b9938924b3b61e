# Simulator tests (the dataset reader/writer has its own folder, tests/dataset).
flexstereo_add_gtest(test_sim_kinematics SOURCES test_kinematics.cpp DEPS flexstereo_sim TIMEOUT 120 LABELS sim)
flexstereo_add_gtest(test_sim_render SOURCES test_render.cpp
  DEPS flexstereo_sim opencv_features2d opencv_imgproc TIMEOUT 120 LABELS sim)
flexstereo_add_gtest(test_sim_io SOURCES test_sim_io.cpp DEPS flexstereo_sim flexstereo_dataset TIMEOUT 120 LABELS sim)
flexstereo_add_benchmark(bench_render SOURCES bench_render.cpp DEPS flexstereo_sim)
